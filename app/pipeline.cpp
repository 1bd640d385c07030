#include "app/pipeline.h"

#include <fmt/format.h>

#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

namespace facewarp {

Expected<ScenePipeline> run_pipeline(const std::filesystem::path& scene_path, Stage last,
                                     const BindOptions& bind_options) {
  ScenePipeline pipeline;
  auto text = read_file(scene_path);
  if (!text) return text.error();
  pipeline.warnings = scene_warnings(*text, scene_path);
  auto scene = parse_scene(*text, scene_path);
  if (!scene) return scene.error();
  pipeline.scene = std::move(*scene);
  auto mesh = load_mesh(pipeline.scene.resolve(pipeline.scene.mesh));
  if (!mesh) return Error{fmt::format("{}: mesh: {}", scene_path.string(), mesh.error().message)};
  pipeline.mesh = std::move(*mesh);
  pipeline.bvh = std::make_unique<TriangleBvh>(pipeline.mesh);

  auto topology = build_scene_topology(pipeline.scene, pipeline.mesh, *pipeline.bvh);
  if (!topology) return topology.error();
  pipeline.topology = std::move(*topology);
  for (const auto& warning : pipeline.topology.warnings) pipeline.warnings.push_back(warning);
  if (last == Stage::topology) return pipeline;

  auto surface = build_scene_surface(pipeline.scene, pipeline.topology);
  if (!surface) return surface.error();
  pipeline.surface.emplace(std::move(*surface));
  if (last == Stage::surface) return pipeline;

  auto binding = build_scene_binding(pipeline.scene, pipeline.mesh, pipeline.topology, *pipeline.surface, bind_options);
  if (!binding) return binding.error();
  pipeline.binding.emplace(std::move(*binding));
  const auto& counts = pipeline.binding->binding.counts;
  // Markers that leave much of the region uncovered: most of it then only follows the fallback.
  int in_region = 0, uncovered = 0;
  std::vector<bool> region = region_mask(pipeline.scene, pipeline.mesh.positions.size());
  for (size_t v = 0; v < pipeline.mesh.positions.size(); ++v) {
    if (!region[v]) continue;
    ++in_region;
    const auto& b = pipeline.binding->binding.vertices[v];
    uncovered += b.status == BindStatus::rigid || (b.status == BindStatus::outside && b.weight < 1.0);
  }
  if (in_region > 0 && uncovered > in_region / 2)
    pipeline.warnings.push_back(
        fmt::format("the markers' mask covers only {:.0f}% of the bound region ({} of {} "
                    "vertices are beyond it or unreachable from every marker)",
                    100.0 * (in_region - uncovered) / in_region, uncovered, in_region));
  if (counts[static_cast<int>(BindStatus::singular)] > 0)
    pipeline.warnings.push_back(
        fmt::format("{} vertices are singular (two nearly equally close feet, or in a folded "
                    "triangle); `facewarp bind --report` lists them",
                    counts[static_cast<int>(BindStatus::singular)]));
  return pipeline;
}

}  // namespace facewarp
