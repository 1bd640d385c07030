// The deformer a scene names (its "deformer" key, or a command's --deformer), made from the scene's
// stages: BIDS from the control surface and the binding, the thin shell from the markers' places on the
// mesh and the region, RBF from the markers and the vertices. Every command and the studio make theirs
// here, so that they all play the same one.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "app/pipeline.h"
#include "app/scene_examples.h"
#include "geometry/example_shapes.h"
#include "geometry/mesh_deformer.h"
#include "geometry/piece_motions.h"
#include "geometry/region_fade.h"

namespace facewarp {

std::optional<DeformerKind> parse_deformer_kind(std::string_view name);  // to_string's names
// "bids, shell or rbf" (with `separator` "|": "bids|shell|rbf").
std::string deformer_names(const char* separator = nullptr);

// The parts of a scene a deformer is made from. `mesh` may be another mesh than the pipeline's (a
// subdivided one for benchmarks, with `markers_on` the mesh the topology's markers were placed on): the
// markers are then placed on it by closest point; `binding` is its own.
struct DeformerSource {
  const Scene& scene;
  const Mesh& mesh;
  const SceneTopology& topology;
  const SceneSurface* surface = nullptr;  // BIDS only: its control surface and binding
  const Binding* binding = nullptr;
  const Mesh* markers_on = nullptr;  // null: `mesh`
  // The scene's example shapes, read (null: none); used when the spec says so and the markers are the
  // mesh's own.
  const ExampleMeshes* examples = nullptr;
};

// The deformer, with the scene's pieces moving by their motions (geometry/piece_motions.h) when it names
// any, and its result corrected by the example shapes (geometry/example_shapes.h) when the spec asks for
// them and the source has them; its base() is the deformer alone.
Expected<std::unique_ptr<MeshDeformer>> make_deformer(const DeformerSpec& spec, const DeformerSource& source,
                                                      int threads = 0);
// The deformer alone over the region (the pieces left as it places them): for the skin strain's field.
Expected<std::unique_ptr<MeshDeformer>> make_region_deformer(const DeformerSpec& spec, const DeformerSource& source,
                                                             int threads = 0);
// The scene's motions and pieces resolved on `mesh` (the markers at rest on it): an empty PieceMotions when
// the scene names no pieces. Errors name the scene, the piece or the motion.
// `deformed`: per vertex, whether the region's deformer places it (deformed_region's `covered`); null or
// empty: the scene's region.
Expected<PieceMotions> make_scene_piece_motions(const Scene& scene, const Mesh& mesh,
                                                std::span<const glm::dvec3> rest_markers,
                                                const std::vector<bool>* deformed = nullptr);
// The vertices the region's deformer places: the scene's region, widened for the shell by its fade
// (DeformerSpec::fade, a share of the markers' bounding diagonal) with the share of the field each vertex
// keeps (geometry/region_fade.h); `covered` empty for every vertex. `markers`: their places on `mesh`.
RegionFade deformed_region(const DeformerSpec& spec, const Scene& scene, const Mesh& mesh,
                           std::span<const SurfacePoint> markers);
// The pieces' motions of a deformer made by make_deformer; null when the scene has none.
const PieceMotions* piece_motions(const MeshDeformer& deformer);
// Its example shapes and their coefficients for the last deform(); null without examples.
const ExampleShapes* example_shapes(const MeshDeformer& deformer);
const ExampleFrame* example_frame(const MeshDeformer& deformer);
// With the pipeline's own mesh, and for BIDS its binding (run to the binding stage); the shell and the RBF
// map need only the topology stage (and the example meshes, when the spec asks for them).
Expected<std::unique_ptr<MeshDeformer>> make_scene_deformer(const ScenePipeline& pipeline, const DeformerSpec& spec,
                                                            int threads = 0);
inline Expected<std::unique_ptr<MeshDeformer>> make_scene_deformer(const ScenePipeline& pipeline, int threads = 0) {
  return make_scene_deformer(pipeline, pipeline.scene.deformer, threads);
}

// What the deformer covers, one line each, for reports: which vertices follow it and which move rigidly
// (by mesh piece), and its set-up time.
std::vector<std::string> describe_deformer(const MeshDeformer& deformer, const ScenePipeline& pipeline);

}  // namespace facewarp
