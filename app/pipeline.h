// A scene taken through its stages in order (topology → surface → binding), each stage's result kept,
// for the commands that need several of them.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include "app/scene_binding.h"
#include "app/scene_surface.h"
#include "app/scene_topology.h"
#include "geometry/bvh.h"

namespace facewarp {

enum class Stage { topology, surface, binding };

struct ScenePipeline {
  Scene scene;
  Mesh mesh;
  std::unique_ptr<TriangleBvh> bvh;  // over `mesh`; a pointer so that the pipeline can move
  SceneTopology topology;
  std::optional<SceneSurface> surface;
  std::optional<SceneBinding> binding;
  std::vector<std::string> warnings;  // from the scene file and every stage run
};

// Reads the scene (and its mesh) and runs the stages up to and including `last`.
Expected<ScenePipeline> run_pipeline(const std::filesystem::path& scene_path, Stage last,
                                     const BindOptions& bind_options = {});

}  // namespace facewarp
