#include "app/studio_session.h"

#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

namespace facewarp {
namespace {

using json = nlohmann::json;

// The part of the scene's JSON that a stage depends on, as text to compare.
std::string key_of(const json& document, std::initializer_list<const char*> keys) {
  json part = json::object();
  for (const char* key : keys)
    if (document.contains(key)) part[key] = document[key];
  return part.dump();
}

}  // namespace

Expected<std::unique_ptr<StudioSession>> StudioSession::open(const std::filesystem::path& scene_path) {
  auto text = read_file(scene_path);
  if (!text) return text.error();
  auto scene = parse_scene(*text, scene_path);
  if (!scene) return scene.error();
  std::unique_ptr<StudioSession> session(new StudioSession(*scene));
  session->pipeline_.warnings = scene_warnings(*text, scene_path);
  session->pipeline_.scene = *scene;
  auto mesh = load_mesh(scene->resolve(scene->mesh));
  if (!mesh) return Error{fmt::format("{}: mesh: {}", scene_path.string(), mesh.error().message)};
  session->pipeline_.mesh = std::move(*mesh);
  session->pipeline_.bvh = std::make_unique<TriangleBvh>(session->pipeline_.mesh);
  return session;
}

void StudioSession::update(bool with_binding) {
  // Nothing changed since the last update (the usual case: one call per drawn frame).
  if (updated_revision_ == stack_.revision() && (!with_binding || keep_bound_)) return;
  updated_revision_ = stack_.revision();
  const Scene& scene = stack_.scene();
  json document = json::parse(scene_json(scene));
  std::string topology_key = key_of(document, {"units", "markers", "boundaries", "mirror", "projection", "topology"});
  std::string surface_key = topology_key + key_of(document, {"edge_offsets"});
  std::string binding_key = surface_key + key_of(document, {"region"});
  keep_bound_ = keep_bound_ || with_binding;
  pipeline_.scene = scene;
  stage_error_.reset();

  // The last binding and its surface, kept for reuse where the edit leaves the surface as it was.
  bool changed = topology_key_ != topology_key || surface_key_ != surface_key || binding_key_ != binding_key;
  if (changed && pipeline_.binding && pipeline_.surface) {
    reuse_binding_ = std::move(pipeline_.binding->binding);
    reuse_surface_.emplace(std::move(pipeline_.surface->surface));
    pipeline_.binding.reset();
    pipeline_.surface.reset();
    surface_key_.reset();
    binding_key_.reset();
  }
  if (topology_key_ != topology_key) {
    surface_key_.reset();
    binding_key_.reset();
    pipeline_.surface.reset();
    pipeline_.binding.reset();
    auto topology = build_scene_topology(scene, pipeline_.mesh, *pipeline_.bvh);
    if (!topology) {
      topology_key_.reset();
      stage_error_ = topology.error();
      return;
    }
    pipeline_.topology = std::move(*topology);
    topology_key_ = topology_key;
  }
  if (surface_key_ != surface_key) {
    binding_key_.reset();
    pipeline_.binding.reset();
    auto surface = build_scene_surface(scene, pipeline_.topology);
    if (!surface) {
      surface_key_.reset();
      pipeline_.surface.reset();
      stage_error_ = surface.error();
      return;
    }
    pipeline_.surface.emplace(std::move(*surface));
    surface_key_ = surface_key;
  }
  if (binding_key_ != binding_key && keep_bound_) {
    bool reuse = reuse_binding_ && reuse_surface_;
    bind_progress_ = 0;
    BindOptions options;
    options.progress = &bind_progress_;
    auto binding = build_scene_binding(scene, pipeline_.mesh, pipeline_.topology, *pipeline_.surface, options,
                                       reuse ? &*reuse_binding_ : nullptr, reuse ? &*reuse_surface_ : nullptr);
    if (!binding) {
      pipeline_.binding.reset();
      stage_error_ = binding.error();
      return;
    }
    bind_progress_ = static_cast<int>(pipeline_.mesh.positions.size());
    last_bind_seconds_ = binding->seconds;
    pipeline_.binding.emplace(std::move(*binding));
    binding_key_ = binding_key;
    ++binding_revision_;
  }
}

double StudioSession::bind_progress() const {
  double total = static_cast<double>(std::max<size_t>(pipeline_.mesh.positions.size(), 1));
  return std::min(1.0, bind_progress_.load(std::memory_order_relaxed) / total);
}

Expected<bool> StudioSession::load_animation() {
  const Scene& scene = stack_.scene();
  std::string key = scene.animation_format + ":" + scene.animation + ":" +
                    key_of(json::parse(scene_json(scene)), {"units", "markers"});
  if (animation_ && animation_key_ == key) return true;
  animation_.reset();
  if (scene.animation.empty()) return Error{"the scene has no animation"};
  update();
  auto animation =
      has_topology() ? load_scene_animation(scene, pipeline_.topology.markers.positions) : load_scene_animation(scene);
  if (!animation) return animation.error();
  animation_ = std::move(*animation);
  animation_key_ = key;
  frame_ = std::clamp(frame_, 0, animation_->frame_count() - 1);
  return true;
}

void StudioSession::set_frame(int frame) {
  frame_ = animation_ ? std::clamp(frame, 0, animation_->frame_count() - 1) : 0;
}

std::vector<glm::dvec3> StudioSession::frame_markers() const {
  if (animation_ && animation_->take.frames.size() > static_cast<size_t>(frame_) &&
      animation_->take.frames[frame_].size() == pipeline_.topology.markers.size())
    return animation_->take.frames[frame_];
  return pipeline_.topology.markers.positions;
}

Expected<Mesh> StudioSession::deformed_mesh() {
  update(true);
  if (stage_error_) return *stage_error_;
  if (!deformer_ || deformer_revision_ != binding_revision_) {
    deformer_ = std::make_unique<Deformer>(pipeline_.surface->surface, pipeline_.binding->binding, pipeline_.mesh,
                                           pipeline_.surface->offsets);
    deformer_revision_ = binding_revision_;
  }
  deformer_->deform(frame_markers());
  Mesh mesh = pipeline_.mesh;
  mesh.positions = deformer_->positions();
  return mesh;
}

Expected<bool> StudioSession::save(const std::filesystem::path& path) {
  Scene scene = stack_.scene();
  std::filesystem::path target = path.empty() ? scene.path : path;
  if (target.empty()) return Error{"the scene has no file yet: save it under a name"};
  // Paths inside the scene are relative to its file: keep them pointing at the same files.
  if (!scene.path.empty() &&
      std::filesystem::absolute(target).parent_path() != std::filesystem::absolute(scene.path).parent_path()) {
    auto relocate = [&](std::string& relative) {
      if (relative.empty()) return;
      relative = std::filesystem::relative(std::filesystem::absolute(scene.resolve(relative)),
                                           std::filesystem::absolute(target).parent_path())
                     .string();
    };
    relocate(scene.mesh);
    relocate(scene.animation);
    relocate(scene.diffuse_texture);
    relocate(scene.normal_texture);
    relocate(scene.wrinkle_model);
  }
  if (auto saved = save_scene(scene, target); !saved) return saved.error();
  std::error_code ignored;
  std::filesystem::remove(autosave_path(), ignored);
  scene.path = target;
  if (scene.path != stack_.scene().path || scene.mesh != stack_.scene().mesh) {
    // The scene now lives elsewhere: the history keeps working on the relocated scene.
    stack_.reset(scene);
  }
  saved_revision_ = stack_.revision();
  return true;
}

std::filesystem::path StudioSession::autosave_path() const {
  std::filesystem::path path = stack_.scene().path;
  if (path.empty()) return "untitled.autosave.json";
  return path.parent_path() / (path.stem().string() + ".autosave.json");
}

Expected<bool> StudioSession::autosave() {
  if (!dirty()) return true;
  return save_scene(stack_.scene(), autosave_path());
}

Expected<std::string> StudioSession::run(const Command& command, const Host& host) {
  if (is_scene_command(command.name)) {
    if (auto ran = stack_.run(command); !ran) return ran.error();
    return command.describe();
  }
  json arguments;
  try {
    arguments = json::parse(command.arguments.empty() ? "{}" : command.arguments);
  } catch (const json::exception&) {
    return Error{command.name + ": the arguments are not JSON"};
  }
  auto path_argument = [&]() -> std::string {
    return arguments.contains("path") && arguments["path"].is_string() ? arguments["path"].get<std::string>() : "";
  };
  if (command.name == "undo") return std::string(stack_.undo() ? "undone" : "nothing to undo");
  if (command.name == "redo") return std::string(stack_.redo() ? "redone" : "nothing to redo");
  if (command.name == "rebuild_topology" || command.name == "bind") {
    update(command.name == "bind");
    if (stage_error_) return *stage_error_;
    const auto& t = pipeline_.topology.topology;
    if (command.name == "rebuild_topology")
      return fmt::format("topology: {} markers, {} inserted points, {} triangles", t.marker_count, t.steiner.size(),
                         t.triangles.size());
    const auto& counts = pipeline_.binding->binding.counts;
    return fmt::format("bound in {:.0f} ms: {} bound, {} outside, {} singular, {} rigid", 1000.0 * last_bind_seconds_,
                       counts[0], counts[1], counts[2], counts[3]);
  }
  if (command.name == "load_animation") {
    if (auto loaded = load_animation(); !loaded) return loaded.error();
    return fmt::format("take: {} frames at {} Hz", animation_->frame_count(), animation_->take.rate);
  }
  if (command.name == "set_frame") {
    if (!arguments.contains("frame") || !arguments["frame"].is_number_integer())
      return Error{"set_frame: needs {\"frame\": n}"};
    if (auto loaded = load_animation(); !loaded) return loaded.error();
    set_frame(arguments["frame"].get<int>());
    return fmt::format("frame {}", frame_);
  }
  if (command.name == "save") {
    if (auto saved = save(path_argument()); !saved) return saved.error();
    return std::string("saved ") + stack_.scene().path.string();
  }
  if (command.name == "export_obj") {
    if (path_argument().empty()) return Error{"export_obj: needs {\"path\": file}"};
    auto mesh = deformed_mesh();
    if (!mesh) return mesh.error();
    if (auto saved = save_obj(path_argument(), *mesh); !saved) return saved.error();
    return std::string("exported ") + path_argument();
  }
  if (host) return host(command);
  return Error{fmt::format("unknown command '{}'", command.name)};
}

Expected<int> StudioSession::run_script(const std::filesystem::path& script, const Host& host) {
  auto text = read_file(script);
  if (!text) return text.error();
  std::istringstream lines(*text);
  std::string line;
  int number = 0, ran = 0;
  while (std::getline(lines, line)) {
    ++number;
    size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    size_t end = line.find_last_not_of(" \t\r");
    std::string content = line.substr(start, end - start + 1);
    size_t space = content.find_first_of(" \t");
    Command command{content.substr(0, space), space == std::string::npos ? "{}" : content.substr(space + 1)};
    auto result = run(command, host);
    if (!result) return Error{fmt::format("{}:{}: {}", script.string(), number, result.error().message)};
    ++ran;
  }
  return ran;
}

}  // namespace facewarp
