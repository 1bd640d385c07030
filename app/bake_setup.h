// A bake as the commands set it up: the scene run to its binding, its take (or another take of its marker
// set, with the scene's name table or another) cleaned up and retargeted, the deformer made, and the
// options, manifest origin and take report. `facewarp bake` and a farm's chunk tasks and collection
// (app/farm.h) share it, so that a take baked in chunks and assembled is the bake a single run writes.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "geometry/example_shapes.h"
#include "geometry/mesh_deformer.h"

namespace facewarp {

struct BakeRequest {
  std::filesystem::path scene;
  std::filesystem::path take;   // another take of the scene's marker set; empty: the scene's own
  std::filesystem::path names;  // a name table file (app/name_table.h) instead of the scene's; empty: the scene's
  BakeFormat format = BakeFormat::obj;
  bool binary = false;              // PLY in binary
  std::string up, units;            // the written convention; empty: the scene's (units: m for glb)
  std::optional<double> tolerance;  // glb, in the written units; default 0.05 mm
  int max_targets = GltfOptions{}.max_targets;
  std::optional<DeformerKind> deformer;  // instead of the scene's (its parameters kept)
  std::optional<bool> examples;          // whether the scene's example shapes correct it
  std::string frames;                    // "A:B" (take frame numbers, inclusive); empty: every frame
  int threads = 0;                       // the deformer's; 0: all
  // False: the caller has the deformed frames (a farm's assembly); no deformer is made unless the example
  // shapes need one for their weights.
  bool deform = true;
};

struct BakeSetup {
  ScenePipeline pipeline;
  SceneAnimation animation;
  DeformerSpec deformer_spec;
  std::unique_ptr<MeshDeformer> deformer;  // null when not asked for (BakeRequest::deform)
  BakeOptions options;                     // the take report among its extra files
  std::string about;                       // the manifest's origin: the scene, the deformer, the take
  std::string take_report;                 // what the take's clean-up did (take_report.json)
  const ExampleShapes* examples = nullptr;
  std::vector<ExampleFrame> example_weights;  // of the frames baked
  int first_frame = 0;                        // the take's frame number of the first frame baked
  int last_frame = 0;
  // What the set-up found, one line each for the command's log (warnings start with "warning: ").
  std::vector<std::string> notes;
  // The deformed mesh of the take's frame index f, in the scene's convention.
  const std::vector<glm::dvec3>& deform(int f);
};

// Fails, naming the file, for a scene, take or name table that cannot be read or does not fit.
Expected<BakeSetup> set_up_bake(const BakeRequest& request);
// The options for the request's format (its convention, the glb's basis and examples, the take report),
// the frames and the rest of the set-up kept: one set-up bakes several formats.
Expected<bool> choose_bake_format(BakeSetup& setup, const BakeRequest& request);

}  // namespace facewarp
