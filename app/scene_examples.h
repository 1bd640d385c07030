// The scene's example shapes ("examples", docs/scene-format.md): sculpted expressions of its mesh, read
// and checked, then, for a deformer made from the same scene, each one's markers and what the deformer
// gets wrong on them (geometry/example_shapes.h).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "app/scene.h"
#include "geometry/example_shapes.h"
#include "geometry/mesh.h"
#include "geometry/mesh_deformer.h"

namespace facewarp {

struct ExampleMeshes {
  std::vector<std::string> names;  // the file names without their mesh extensions
  std::vector<std::filesystem::path> files;
  std::vector<std::vector<glm::dvec3>> positions;  // the scene mesh's vertices, in its order
};

// The files the scene's "examples" name (a folder: its mesh files, by name), read and checked against
// `mesh`: the same vertex count, finite, no two of one name. Errors name the file. `progress(done, of)`
// after each file.
Expected<ExampleMeshes> load_example_meshes(const Scene& scene, const Mesh& mesh,
                                            const std::function<void(int, int)>& progress = {});

// The example shapes for `deformer` (made from the same scene and mesh, without examples): each example's
// markers (`points` evaluated on it), and its residual against the deformer's result for them, in
// positions and in normals (the examples' normals welded across UV seams as the deformers' are). The head's
// motion is the scene's "head" motion, or every marker's. Errors name the example's file.
Expected<ExampleShapes> make_scene_example_shapes(const Scene& scene, const Mesh& mesh, const ExampleMeshes& examples,
                                                  std::span<const SurfacePoint> points, MeshDeformer& deformer);

// The coefficients of each frame (one per scene marker each), as the deformer works them out.
std::vector<ExampleFrame> example_weights(const ExampleShapes& examples,
                                          std::span<const std::vector<glm::dvec3>> frames);
// "frame,gate,explained,NAME,..." and one row per frame (numbered from `first_frame`): the weights c.
std::string example_weights_csv(const ExampleShapes& examples, std::span<const ExampleFrame> weights, int first_frame);
// How the examples met a take: the frames whose gates opened, and how much of the markers' motion the
// examples explain (median and largest over the frames).
struct ExampleTakeSummary {
  int frames = 0, gate_open = 0, inside_gate_open = 0;
  double explained_median = 0.0, explained_max = 0.0;
};
ExampleTakeSummary summarise_example_weights(std::span<const ExampleFrame> weights);
// One line for the user: the summary, and what to do where the gates never opened.
std::string describe_example_take(const ExampleShapes& examples, const ExampleTakeSummary& summary);
// A take report (JSON text) with an "examples" object added: the names, the chosen ridge and gates, each
// example's leave-one-out figures, the take's summary (of `weights`), and per frame its gates and weights.
std::string with_example_weights(const std::string& report, const ExampleShapes& examples,
                                 std::span<const ExampleFrame> weights, const ExampleTakeSummary& summary,
                                 int first_frame);

}  // namespace facewarp
