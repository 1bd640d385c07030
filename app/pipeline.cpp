#include "app/pipeline.h"

#include <algorithm>

#include <fmt/format.h>

#include "app/scene_examples.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

namespace facewarp {

namespace {

// The sizes and modification times of files and of the files in folders (one level), as text: equal
// while nothing on disk changed.
std::string file_stamp(const std::vector<std::string>& paths) {
  std::string stamp;
  auto add = [&](const std::filesystem::path& path) {
    std::error_code error;
    const auto time = std::filesystem::last_write_time(path, error);
    const auto size = std::filesystem::is_regular_file(path, error) ? std::filesystem::file_size(path, error) : 0;
    stamp += fmt::format("{}|{}|{};", path.string(), error ? -1 : time.time_since_epoch().count(), size);
  };
  for (const auto& path : paths) {
    add(path);
    std::error_code error;
    if (!std::filesystem::is_directory(path, error)) continue;
    std::vector<std::filesystem::path> inside;
    for (const auto& entry : std::filesystem::directory_iterator(path, error)) inside.push_back(entry.path());
    std::sort(inside.begin(), inside.end());
    for (const auto& file : inside) add(file);
  }
  return stamp;
}

}  // namespace

Expected<bool> StageCache::load_mesh(const Scene& scene) {
  std::filesystem::path path = scene.resolve(scene.mesh);
  if (pipeline_.bvh && path == mesh_path_) return true;
  auto mesh = facewarp::load_mesh(path);
  if (!mesh) return Error{fmt::format("{}: mesh: {}", scene.path.string(), mesh.error().message)};
  clear();
  reuse_binding_.reset();
  reuse_surface_.reset();
  pipeline_.mesh = std::move(*mesh);
  pipeline_.bvh = std::make_unique<TriangleBvh>(pipeline_.mesh);
  mesh_path_ = path;
  example_files_.reset();
  example_error_.reset();
  pipeline_.examples.reset();
  ++mesh_revision_;
  return true;
}

void StageCache::clear() {
  topology_inputs_.reset();
  surface_inputs_.reset();
  binding_inputs_.reset();
  pipeline_.surface.reset();
  pipeline_.binding.reset();
}

std::optional<Error> StageCache::update(const Scene& scene, Stage last, const BindOptions& options) {
  if (auto loaded = load_mesh(scene); !loaded) return loaded.error();
  if (auto refused = region_error(scene, pipeline_.mesh.positions.size())) return refused;
  pipeline_.scene = scene;
  TopologyInputs topology{scene.units,        scene.markers,    scene.boundaries,   scene.mirror,
                          scene.mirror_pairs, scene.projection, scene.topology_mode};
  SurfaceInputs surface{topology, scene.edge_offsets};
  BindingInputs binding{surface, scene.region};

  // The last binding and its surface, kept for reuse where the edit leaves the surface as it was.
  bool changed = topology_inputs_ != topology || surface_inputs_ != surface || binding_inputs_ != binding;
  if (changed && pipeline_.binding && pipeline_.surface) {
    reuse_binding_ = std::move(pipeline_.binding->binding);
    reuse_surface_.emplace(std::move(pipeline_.surface->surface));
    pipeline_.binding.reset();
    pipeline_.surface.reset();
    surface_inputs_.reset();
    binding_inputs_.reset();
  }
  if (topology_inputs_ != topology) {
    clear();
    auto built = build_scene_topology(scene, pipeline_.mesh, *pipeline_.bvh);
    if (!built) return built.error();
    pipeline_.topology = std::move(*built);
    topology_inputs_ = topology;
  }
  if (last == Stage::topology) return std::nullopt;
  if (surface_inputs_ != surface) {
    binding_inputs_.reset();
    pipeline_.binding.reset();
    auto built = build_scene_surface(scene, pipeline_.topology);
    if (!built) {
      pipeline_.surface.reset();
      return built.error();
    }
    pipeline_.surface.emplace(std::move(*built));
    surface_inputs_ = surface;
  }
  if (last == Stage::surface) return std::nullopt;
  std::vector<std::string> example_files;
  for (const auto& file : scene.examples.meshes) example_files.push_back(scene.resolve(file).string());
  // Read once per list of files; after a failure, again once the files change on disk.
  if (example_files_ != example_files || (example_error_ && example_stamp_ != file_stamp(example_files))) {
    pipeline_.examples.reset();
    example_error_.reset();
    if (!scene.examples.meshes.empty()) {
      auto loaded = load_example_meshes(scene, pipeline_.mesh);
      if (loaded) {
        pipeline_.examples = std::make_shared<const ExampleMeshes>(std::move(*loaded));
      } else {
        example_error_ = loaded.error();
        example_stamp_ = file_stamp(example_files);
      }
    }
    example_files_ = std::move(example_files);
  }
  if (example_error_) return *example_error_;
  if (binding_inputs_ == binding) return std::nullopt;
  bool reuse = reuse_binding_ && reuse_surface_;
  auto built = build_scene_binding(scene, pipeline_.mesh, pipeline_.topology, *pipeline_.surface, options,
                                   reuse ? &*reuse_binding_ : nullptr, reuse ? &*reuse_surface_ : nullptr);
  if (!built) {
    pipeline_.binding.reset();
    return built.error();
  }
  pipeline_.binding.emplace(std::move(*built));
  binding_inputs_ = binding;
  ++binding_revision_;
  return std::nullopt;
}

Expected<ScenePipeline> run_pipeline(const std::filesystem::path& scene_path, Stage last,
                                     const BindOptions& bind_options, bool examples) {
  auto text = read_file(scene_path);
  if (!text) return text.error();
  auto scene = parse_scene(*text, scene_path);
  if (!scene) return scene.error();
  if (!examples) scene->examples = {};
  StageCache stages;
  if (auto failed = stages.update(*scene, last, bind_options)) return *failed;
  ScenePipeline pipeline = std::move(stages.pipeline());
  pipeline.warnings = scene_warnings(*text, scene_path);
  for (const auto& warning : pipeline.topology.warnings) pipeline.warnings.push_back(warning);
  if (last != Stage::binding) return pipeline;
  const auto& counts =
      pipeline.binding->binding
          .counts;  // Markers that leave much of the region uncovered: most of it then only follows the fallback.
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
