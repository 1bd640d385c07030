#include "ui/studio.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_support.h"
#include "app/mesh_picture.h"
#include "app/scene_binding.h"
#include "app/scene_wrinkles.h"
#include "app/studio_session.h"
#include "geometry/file_io.h"
#include "geometry/medial_surface.h"
#include "gpu/gpu_timer.h"
#include "ui/render_command.h"

namespace facewarp {
namespace {

using json = nlohmann::json;

const char* const panel_names[] = {"Markers", "Boundaries", "Topology", "Surface", "Binding", "Animation"};
enum Panel { markers_panel, boundaries_panel, topology_panel, surface_panel, binding_panel, animation_panel };

const char* const shading_names[] = {"skin", "flat", "normals", "binding", "compression"};

std::filesystem::path recent_files_path() {
  const char* home = std::getenv("HOME");
  return std::filesystem::path(home ? home : ".") / ".config/facewarp/recent.txt";
}

std::vector<std::string> read_recent_files() {
  std::vector<std::string> files;
  std::ifstream in(recent_files_path());
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) files.push_back(line);
  return files;
}

void remember_recent_file(const std::filesystem::path& path) {
  auto files = read_recent_files();
  std::string absolute = std::filesystem::absolute(path).string();
  std::erase(files, absolute);
  files.insert(files.begin(), absolute);
  files.resize(std::min<size_t>(files.size(), 10));
  std::string text;
  for (const auto& file : files) text += file + "\n";
  (void)write_file_atomically(recent_files_path(), text);
}

ImU32 colour_u32(const std::array<int, 3>& c, int alpha = 255) {
  return IM_COL32(c[0], c[1], c[2], alpha);
}

// The partner's name for mirror placement: x_L ↔ x_R.
std::string partner_name(const std::string& name) {
  if (name.ends_with("_L")) return name.substr(0, name.size() - 2) + "_R";
  if (name.ends_with("_R")) return name.substr(0, name.size() - 2) + "_L";
  return name + "_R";
}

class Studio {
 public:
  Studio(std::unique_ptr<StudioSession> session, GlContext& context, int width, int height)
      : session_(std::move(session)), context_(context), width_(width), height_(height) {
    session_->update();
    settings_.camera = scene_camera(session_->pipeline(), static_cast<double>(width) / height);
    if (session_->scene().camera) settings_.camera = *session_->scene().camera;
    std::error_code ignored;
    if (std::filesystem::exists(session_->autosave_path(), ignored)) recovery_offered_ = true;
    if (!session_->scene().path.empty()) remember_recent_file(session_->scene().path);
  }

  // One frame of the user interface: input already given to ImGui, panels built, viewport and
  // panels drawn into the bound framebuffer (width × height pixels).
  void frame(int width, int height, double seconds) {
    width_ = width;
    height_ = height;
    settings_.width = width;
    settings_.height = height;
    if (binding_thread_.joinable()) {
      // The session is the binding thread's until it is done: show its progress and nothing else.
      if (!binding_done_) {
        binding_progress_frame();
        return;
      }
      binding_thread_.join();
      if (session_->stage_error())
        message(session_->stage_error()->message, true);
      else
        message(fmt::format("bound in {:.0f} ms", 1000.0 * session_->last_bind_seconds()));
    }
    advance_playback(seconds);
    session_->update();
    refresh_gpu_scene();
    ImGui::NewFrame();
    menu_bar();
    tool_window();
    domain_window();
    timeline_window();
    history_window();
    popups();
    status_bar();
    viewport_input();
    if (show_names_) marker_names();
    ImGui::Render();
    draw_viewport();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (autosave_clock_ += seconds; autosave_clock_ > 60.0) {
      autosave_clock_ = 0.0;
      if (auto saved = session_->autosave(); !saved) message(saved.error().message, true);
    }
  }

  ~Studio() {
    if (binding_thread_.joinable()) binding_thread_.join();
  }

  // The studio's own actions, for scripts (the session runs scene commands and its own actions).
  Expected<std::string> action(const Command& command) {
    json a = json::parse(command.arguments.empty() ? "{}" : command.arguments, nullptr, false);
    if (a.is_discarded() || !a.is_object()) return Error{command.name + ": the arguments are not a JSON object"};
    auto text = [&](const char* key) { return a.contains(key) && a[key].is_string() ? a[key].get<std::string>() : ""; };
    if (command.name == "show_panel") {
      std::string name = text("name");
      for (int p = 0; p < 6; ++p)
        if (name == panel_names[p]) {
          requested_panel_ = p;
          return "panel " + name;
        }
      return Error{"show_panel: unknown panel '" + name + "'"};
    }
    if (command.name == "select_marker") {
      int index = session_->scene().marker_index(text("name"));
      if (index < 0) return Error{"select_marker: no marker named '" + text("name") + "'"};
      selected_marker_ = index;
      return "selected " + text("name");
    }
    if (command.name == "select_edge") {
      if (!session_->has_surface()) return Error{"select_edge: the control surface is not built"};
      int from = session_->scene().marker_index(text("from")), to = session_->scene().marker_index(text("to"));
      const auto& edges = session_->pipeline().surface->surface.mesh().edges;
      for (size_t e = 0; e < edges.size(); ++e)
        if ((edges[e][0] == from && edges[e][1] == to) || (edges[e][0] == to && edges[e][1] == from)) {
          selected_edge_ = static_cast<int>(e);
          return fmt::format("selected edge {}", e);
        }
      return Error{"select_edge: no control edge between '" + text("from") + "' and '" + text("to") + "'"};
    }
    if (command.name == "set_view") {
      if (a.contains("shading")) {
        std::string shading = text("shading");
        auto found = std::find(std::begin(shading_names), std::end(shading_names), shading);
        if (found == std::end(shading_names)) return Error{"set_view: unknown shading '" + shading + "'"};
        shading_ = static_cast<int>(found - std::begin(shading_names));
      }
      auto flag = [&](const char* key, bool& value) {
        if (a.contains(key) && a[key].is_boolean()) value = a[key].get<bool>();
      };
      flag("markers", show_markers_);
      flag("names", show_names_);
      flag("boundaries", show_boundaries_);
      flag("polyhedron", settings_.overlays.control_polyhedron);
      flag("patches", settings_.overlays.patch_edges);
      flag("edge_points", show_edge_points_);
      flag("singular", settings_.overlays.singular_vertices);
      flag("wireframe", settings_.overlays.wireframe);
      flag("medial", show_medial_);
      flag("performer", show_performer_);
      flag("wrinkles", settings_.wrinkles);
      if (a.contains("yaw") && a["yaw"].is_number()) settings_.camera.yaw = a["yaw"].get<double>();
      if (a.contains("pitch") && a["pitch"].is_number()) settings_.camera.pitch = a["pitch"].get<double>();
      if (show_medial_) compute_medial();
      apply_shading_colours();
      return std::string("view set");
    }
    if (command.name == "frame_vertex") {
      if (!a.contains("vertex") || !a["vertex"].is_number_integer())
        return Error{"frame_vertex: needs {\"vertex\": n}"};
      int v = a["vertex"].get<int>();
      if (v < 0 || v >= static_cast<int>(session_->pipeline().mesh.positions.size()))
        return Error{fmt::format("frame_vertex: vertex {} is outside the mesh", v)};
      frame_point(session_->pipeline().mesh.positions[v], session_->pipeline().mesh.bounding_diagonal() * 0.08);
      return fmt::format("framed vertex {}", v);
    }
    if (command.name == "play") {
      if (auto loaded = session_->load_animation(); !loaded) return loaded.error();
      show_take_ = true;
      playing_ = !a.contains("playing") || !a["playing"].is_boolean() || a["playing"].get<bool>();
      if (a.contains("gpu") && a["gpu"].is_boolean()) use_gpu_ = a["gpu"].get<bool>();
      return std::string(playing_ ? "playing" : "paused");
    }
    if (command.name == "screenshot") {
      if (text("path").empty()) return Error{"screenshot: needs {\"path\": file.png}"};
      pending_screenshots_.push_back(text("path"));
      return "screenshot " + text("path");
    }
    return Error{fmt::format("unknown command '{}'", command.name)};
  }

  // Screenshots asked for by the last script, written after the next frame.
  std::vector<std::filesystem::path> take_pending_screenshots() { return std::exchange(pending_screenshots_, {}); }
  StudioSession& session() { return *session_; }
  bool quit_requested() const { return quit_; }

  // Where markers and buttons are on screen, for tests that drive the studio with real input.
  json probe() const {
    json markers = json::object();
    const auto& positions = marker_positions();
    for (size_t m = 0; m < positions.size() && m < session_->scene().markers.size(); ++m) {
      auto pixel = to_screen(positions[m]);
      if (pixel) markers[session_->scene().markers[m].name] = {pixel->x, pixel->y};
    }
    json buttons = json::object();
    for (const auto& [name, at] : buttons_) buttons[name] = {at.x, at.y};
    json handles = json::array();
    for (int end = 0; end < 2; ++end)
      if (auto handle = edge_handle(end))
        if (auto pixel = to_screen(*handle)) handles.push_back({pixel->x, pixel->y});
    return {{"markers", markers},
            {"buttons", buttons},
            {"handles", handles},
            {"dirty", session_->dirty()},
            {"bound", !binding_thread_.joinable() && session_->has_binding()}};
  }

 private:
  // --- state shared by the panels -------------------------------------------------------------
  std::unique_ptr<StudioSession> session_;
  GlContext& context_;
  int width_, height_;
  RenderSettings settings_;
  std::optional<GpuScene> gpu_;
  std::string gpu_key_;
  int shading_ = 0;
  bool show_markers_ = true, show_names_ = false, show_boundaries_ = true, show_edge_points_ = false,
       show_medial_ = false, show_performer_ = true;
  std::vector<glm::dvec3> medial_points_, medial_crossings_;
  std::string medial_key_;
  int selected_marker_ = -1, hovered_marker_ = -1, selected_edge_ = -1, dragging_marker_ = -1, dragging_handle_ = -1;
  int active_panel_ = markers_panel, requested_panel_ = -1;
  bool adding_markers_ = false, mirror_mode_ = false;
  std::string marker_filter_, new_marker_name_ = "marker", rename_buffer_;
  int marker_counter_ = 1;
  int drawing_boundary_ = -1;  // index of the boundary that clicks on markers extend
  std::string new_boundary_name_ = "boundary";
  int new_boundary_kind_ = 0;
  std::optional<glm::dvec3> hover_point_;
  bool show_take_ = false, playing_ = false, loop_ = true, use_gpu_ = true;
  float speed_ = 1.0f;
  double play_clock_ = 0.0, autosave_clock_ = 0.0;
  // The viewport's CPU time per frame (deformation, uploads, commands; with a software renderer, the
  // drawing too), smoothed, and its GPU time, read frames later.
  double cpu_ms_ = 0.0;
  GpuTimer gpu_timer_;
  bool show_history_ = false, recovery_offered_ = false, quit_ = false;
  std::string popup_, path_buffer_;
  std::string wrinkle_path_, wrinkle_info_;  // the Animation tab's model field; the loaded model
  std::string wrinkle_key_;                  // what wrinkle_textures_ were loaded from
  std::shared_ptr<const WrinkleTextures> wrinkle_textures_;
  std::string message_;
  bool message_is_error_ = false;
  std::vector<std::filesystem::path> pending_screenshots_;
  std::map<std::string, ImVec2> buttons_;
  std::thread binding_thread_;
  std::atomic<bool> binding_done_{false};

  // Binds on a thread of its own, so that the window keeps drawing (a progress bar) on large meshes.
  void start_binding() {
    if (binding_thread_.joinable()) return;
    binding_done_ = false;
    binding_thread_ = std::thread([this] {
      session_->update(true);
      binding_done_ = true;
    });
  }

  void binding_progress_frame() {
    ImGui::NewFrame();
    ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) / 2 - 200, static_cast<float>(height_) / 2 - 40));
    ImGui::SetNextWindowSize(ImVec2(400, 80));
    ImGui::Begin("Binding", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings);
    ImGui::Text("binding %zu vertices to the control surface...", session_->pipeline().mesh.positions.size());
    ImGui::ProgressBar(static_cast<float>(session_->bind_progress()), ImVec2(-1, 0));
    ImGui::End();
    ImGui::Render();
    clear_framebuffer(width_, height_, settings_.background);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  void message(const std::string& text, bool error = false) {
    message_ = text;
    message_is_error_ = error;
  }

  void run(const Command& command) {
    auto result = session_->run(command, [this](const Command& c) { return action(c); });
    if (!result)
      message(result.error().message, true);
    else
      message(*result);
  }
  void preview(const Command& command) {
    if (auto previewed = session_->stack().preview(command); !previewed) message(previewed.error().message, true);
  }

  // A button whose centre is recorded for the probe.
  bool button(const char* label) {
    bool pressed = ImGui::Button(label);
    ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    buttons_[label] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
    return pressed;
  }

  const std::vector<glm::dvec3>& marker_positions() const {
    static const std::vector<glm::dvec3> none;
    if (!session_->has_topology()) return none;
    if (show_take_ && gpu_ && session_->has_binding()) return gpu_->deformer->surface().positions();
    return session_->pipeline().topology.markers.positions;
  }

  // --- GPU data ---------------------------------------------------------------------------------
  void refresh_gpu_scene() {
    std::string key =
        fmt::format("{}:{}:{}", session_->has_binding(), session_->binding_revision(), session_->scene().wrinkle_model);
    if (gpu_ && key == gpu_key_) return;
    gpu_key_ = key;
    gpu_.reset();
    if (session_->has_binding()) {
      auto scene = make_gpu_scene(session_->pipeline(), false);
      if (!scene) {
        message(scene.error().message, true);
        return;
      }
      gpu_ = std::move(*scene);
      gpu_->renderer->set_wrinkle_textures(wrinkle_textures());
    } else {
      // Not bound yet: the rest mesh, every vertex rigid.
      const Mesh& mesh = session_->pipeline().mesh;
      Binding rigid;
      rigid.vertices.assign(mesh.positions.size(), VertexBinding{});
      rigid.counts[static_cast<int>(BindStatus::rigid)] = static_cast<int>(mesh.positions.size());
      ControlSurface empty{ControlMesh{}};
      auto deformer = GpuDeformer::create(mesh, empty, rigid);
      if (!deformer) {
        message(deformer.error().message, true);
        return;
      }
      GpuScene scene;
      scene.deformer = std::move(*deformer);
      auto renderer = Renderer::create(*scene.deformer);
      if (!renderer) {
        message(renderer.error().message, true);
        return;
      }
      scene.renderer = std::move(*renderer);
      gpu_ = std::move(scene);
    }
    apply_shading_colours();
  }

  // The scene's wrinkle model on the GPU, loaded and uploaded again only when its file, or the kind of
  // texture space of the mesh, changes (the GPU scene is remade after every binding edit). A model
  // that cannot be read leaves the scene drawn without it, with the message.
  std::shared_ptr<const WrinkleTextures> wrinkle_textures() {
    const Scene& scene = session_->scene();
    if (scene.wrinkle_model.empty()) {
      wrinkle_key_.clear();
      wrinkle_textures_.reset();
      wrinkle_info_.clear();
      return nullptr;
    }
    const std::filesystem::path path = scene.resolve(scene.wrinkle_model);
    std::error_code ignored;
    const std::filesystem::path file = wrinkle_model_file(path);
    std::string key = fmt::format("{}:{}:{}", path.string(),
                                  std::filesystem::last_write_time(file, ignored).time_since_epoch().count(),
                                  session_->pipeline().mesh.has_uvs());
    if (key == wrinkle_key_) return wrinkle_textures_;
    wrinkle_key_ = key;
    wrinkle_textures_.reset();
    wrinkle_info_.clear();
    auto model = load_wrinkle_model(path, &session_->pipeline());
    if (!model) {
      message("wrinkles: " + model.error().message, true);
      return nullptr;
    }
    wrinkle_textures_ = std::make_shared<const WrinkleTextures>(*model);
    wrinkle_info_ = fmt::format("{}x{}, degrees {{{}, {}, {}}}", model->width, model->height, model->degrees.ss,
                                model->degrees.tt, model->degrees.st);
    return wrinkle_textures_;
  }

  void apply_shading_colours() {
    if (!gpu_) return;
    if (shading_ == 3 && session_->has_binding()) {
      gpu_->deformer->set_vertex_colours(binding_vertex_colours(session_->pipeline().binding->binding));
    } else {
      gpu_->deformer->set_vertex_colours({});
    }
  }

  void compute_medial() {
    if (!session_->has_surface()) return;
    std::string key = fmt::format("{}", session_->stack().revision());
    if (key == medial_key_) return;
    medial_key_ = key;
    MedialSurface medial = approximate_medial_surface(session_->pipeline().surface->surface, 4);
    medial_points_.clear();
    medial_crossings_.clear();
    double limit = session_->pipeline().mesh.bounding_diagonal();
    // Poles within 1 % of the mesh's size from the mesh: where the mesh crosses the medial surface.
    auto add = [&](const glm::dvec3& pole) {
      medial_points_.push_back(pole);
      if (session_->pipeline().bvh->closest_point(pole).distance < 0.01 * limit) medial_crossings_.push_back(pole);
    };
    for (size_t i = 0; i < medial.pole_above.size(); ++i) {
      if (medial.radius_above[i] < limit) add(medial.pole_above[i]);
      if (medial.radius_below[i] < limit) add(medial.pole_below[i]);
    }
  }

  void advance_playback(double seconds) {
    if (!playing_ || !session_->animation()) return;
    const auto& take = session_->animation()->take;
    play_clock_ += seconds * speed_ * (take.rate > 0 ? take.rate : 30.0);
    int steps = static_cast<int>(play_clock_);
    if (steps == 0) return;
    play_clock_ -= steps;
    int next = session_->frame() + steps, count = session_->animation()->frame_count();
    if (next >= count) {
      if (loop_)
        next %= count;
      else {
        next = count - 1;
        playing_ = false;
      }
    }
    session_->set_frame(next);
  }

  // --- camera and picking -------------------------------------------------------------------------
  std::optional<glm::dvec2> to_screen(const glm::dvec3& p) const {
    double aspect = static_cast<double>(width_) / std::max(height_, 1);
    glm::dvec4 clip = settings_.camera.projection(aspect) * settings_.camera.view() * glm::dvec4(p, 1.0);
    if (clip.w <= 0.0) return std::nullopt;
    glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
    return glm::dvec2((ndc.x + 1.0) / 2.0 * width_, (1.0 - ndc.y) / 2.0 * height_);
  }

  std::pair<glm::dvec3, glm::dvec3> mouse_ray(const ImVec2& mouse) const {
    double aspect = static_cast<double>(width_) / std::max(height_, 1);
    glm::dmat4 inverse = glm::inverse(settings_.camera.projection(aspect) * settings_.camera.view());
    double x = 2.0 * mouse.x / width_ - 1.0, y = 1.0 - 2.0 * mouse.y / height_;
    glm::dvec4 near_point = inverse * glm::dvec4(x, y, -1.0, 1.0), far_point = inverse * glm::dvec4(x, y, 1.0, 1.0);
    glm::dvec3 a = glm::dvec3(near_point) / near_point.w, b = glm::dvec3(far_point) / far_point.w;
    return {a, glm::normalize(b - a)};
  }

  // The rest mesh under the mouse.
  std::optional<glm::dvec3> pick_surface(const ImVec2& mouse) const {
    auto [origin, direction] = mouse_ray(mouse);
    auto hit = session_->pipeline().bvh->ray_cast(origin, direction);
    if (!hit) return std::nullopt;
    return origin + hit->t * direction;
  }

  int pick_marker(const ImVec2& mouse) const {
    const auto& positions = marker_positions();
    int best = -1;
    double best_distance = 10.0;  // pixels
    for (size_t m = 0; m < positions.size(); ++m) {
      auto pixel = to_screen(positions[m]);
      if (!pixel) continue;
      double d = glm::length(*pixel - glm::dvec2(mouse.x, mouse.y));
      if (d < best_distance) {
        best_distance = d;
        best = static_cast<int>(m);
      }
    }
    return best;
  }

  void frame_point(const glm::dvec3& centre, double radius) {
    settings_.camera.frame(centre, radius, static_cast<double>(width_) / std::max(height_, 1));
  }

  void frame_selection() {
    if (selected_marker_ >= 0 && selected_marker_ < static_cast<int>(marker_positions().size())) {
      frame_point(marker_positions()[selected_marker_], session_->pipeline().mesh.bounding_diagonal() * 0.12);
      return;
    }
    settings_.camera = scene_camera(session_->pipeline(), static_cast<double>(width_) / std::max(height_, 1));
  }

  void viewport_input() {
    ImGuiIO& io = ImGui::GetIO();
    bool ctrl = io.KeyCtrl, shift = io.KeyShift;
    if (!io.WantCaptureKeyboard) {
      if (ctrl && ImGui::IsKeyPressed(GLFW_KEY_Z)) run({shift ? "redo" : "undo", "{}"});
      if (ctrl && ImGui::IsKeyPressed(GLFW_KEY_Y)) run({"redo", "{}"});
      if (ctrl && ImGui::IsKeyPressed(GLFW_KEY_S)) run({"save", "{}"});
      if (!ctrl && ImGui::IsKeyPressed(GLFW_KEY_F)) frame_selection();
      if (!ctrl && (ImGui::IsKeyPressed(GLFW_KEY_1) || ImGui::IsKeyPressed(GLFW_KEY_KP_1))) {
        settings_.camera.yaw = 0.0;
        settings_.camera.pitch = 0.0;
      }
      if (!ctrl && (ImGui::IsKeyPressed(GLFW_KEY_3) || ImGui::IsKeyPressed(GLFW_KEY_KP_3))) {
        settings_.camera.yaw = 90.0;
        settings_.camera.pitch = 0.0;
      }
      if (ImGui::IsKeyPressed(GLFW_KEY_SPACE)) run({"play", playing_ ? R"({"playing": false})" : "{}"});
      if (ImGui::IsKeyPressed(GLFW_KEY_DELETE) && selected_marker_ >= 0 &&
          selected_marker_ < static_cast<int>(session_->scene().markers.size()))
        run({"delete_marker", json({{"name", session_->scene().markers[selected_marker_].name}}).dump()});
    }
    if (io.WantCaptureMouse) {
      hover_point_.reset();
      hovered_marker_ = -1;
      return;
    }
    ImVec2 mouse = io.MousePos;
    // Orbit: middle drag or Alt + left drag; pan: Shift + middle or Alt + middle; zoom: wheel or
    // Alt + right drag.
    ImVec2 delta = io.MouseDelta;
    bool alt = io.KeyAlt;
    if ((ImGui::IsMouseDragging(ImGuiMouseButton_Middle) && !shift && !alt) ||
        (alt && ImGui::IsMouseDragging(ImGuiMouseButton_Left))) {
      settings_.camera.yaw -= 0.4 * delta.x;
      settings_.camera.pitch = std::clamp(settings_.camera.pitch + 0.4 * delta.y, -89.0, 89.0);
      return;
    }
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Middle) && (shift || alt)) {
      glm::dmat3 camera_to_world = glm::transpose(glm::dmat3(settings_.camera.view()));
      double scale = settings_.camera.distance * 0.0015;
      settings_.camera.target += camera_to_world * glm::dvec3(-delta.x * scale, delta.y * scale, 0.0);
      return;
    }
    if (io.MouseWheel != 0.0f) settings_.camera.distance *= std::pow(0.9, io.MouseWheel);
    if (alt && ImGui::IsMouseDragging(ImGuiMouseButton_Right))
      settings_.camera.distance *= std::pow(1.005, delta.x - delta.y);

    hovered_marker_ = pick_marker(mouse);
    hover_point_ = pick_surface(mouse);
    bool editing = !show_take_;
    if (dragging_handle_ >= 0) {
      if (ImGui::IsMouseDown(ImGuiMouseButton_Left))
        drag_edge_handle(mouse);
      else {
        session_->stack().commit();
        dragging_handle_ = -1;
      }
      return;
    }
    if (dragging_marker_ >= 0) {
      if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
        if (hover_point_ && std::abs(io.MouseDelta.x) + std::abs(io.MouseDelta.y) > 0.0f)
          preview({"move_marker", json({{"name", session_->scene().markers[dragging_marker_].name},
                                        {"position", {hover_point_->x, hover_point_->y, hover_point_->z}}})
                                      .dump()});
      } else {
        session_->stack().commit();
        dragging_marker_ = -1;
      }
      return;
    }
    if (!ImGui::IsMouseClicked(ImGuiMouseButton_Left) || alt) return;
    if (!editing) {
      message("the take is shown: markers are edited on the rest pose (Animation: untick \"show take\")");
      return;
    }
    if (active_panel_ == surface_panel && (dragging_handle_ = pick_edge_handle(mouse)) >= 0) return;
    if (active_panel_ == boundaries_panel && drawing_boundary_ >= 0 && hovered_marker_ >= 0 &&
        drawing_boundary_ < static_cast<int>(session_->scene().boundaries.size())) {
      run({"insert_boundary_marker", json({{"boundary", session_->scene().boundaries[drawing_boundary_].name},
                                           {"marker", session_->scene().markers[hovered_marker_].name}})
                                         .dump()});
      return;
    }
    if (hovered_marker_ >= 0) {
      selected_marker_ = hovered_marker_;
      dragging_marker_ = hovered_marker_;
      return;
    }
    if (active_panel_ == markers_panel && adding_markers_ && hover_point_) add_marker_at(*hover_point_);
  }

  // The selected edge's inner control point at `end`, on the rest surface, if both ends are markers.
  std::optional<glm::dvec3> edge_handle(int end) const {
    if (!session_->has_surface() || selected_edge_ < 0) return std::nullopt;
    const ControlSurface& surface = session_->pipeline().surface->surface;
    if (selected_edge_ >= static_cast<int>(surface.mesh().edges.size())) return std::nullopt;
    const auto& edge = surface.mesh().edges[selected_edge_];
    if (edge[0] >= surface.mesh().marker_count || edge[1] >= surface.mesh().marker_count) return std::nullopt;
    return surface.edge_point(selected_edge_, end);
  }

  int pick_edge_handle(const ImVec2& mouse) const {
    for (int end = 0; end < 2; ++end) {
      auto handle = edge_handle(end);
      if (!handle) continue;
      auto pixel = to_screen(*handle);
      if (pixel && glm::length(*pixel - glm::dvec2(mouse.x, mouse.y)) < 10.0) return end;
    }
    return -1;
  }

  // Moves the dragged handle to where the mouse ray meets the tangent plane at its end, as an edge
  // offset (along the edge and across it, in units of the edge length; see ControlSurface).
  void drag_edge_handle(const ImVec2& mouse) {
    auto handle = edge_handle(dragging_handle_);
    if (!handle) return;
    const SceneSurface& scene_surface = *session_->pipeline().surface;
    const ControlSurface& surface = scene_surface.surface;
    const auto& edge = surface.mesh().edges[selected_edge_];
    int l = edge[dragging_handle_], m = edge[1 - dragging_handle_];
    const glm::dvec3& pl = surface.positions()[l];
    const glm::dvec3& n = surface.vertex_normals()[l];
    glm::dvec3 chord = surface.positions()[m] - pl;
    glm::dvec3 along = chord - glm::dot(chord, n) * n;
    double length = glm::length(chord);
    if (glm::length(along) == 0.0 || length == 0.0) return;
    along = glm::normalize(along);
    glm::dvec3 across = glm::cross(n, along);
    auto [origin, direction] = mouse_ray(mouse);
    double facing = glm::dot(direction, n);
    if (std::abs(facing) < 1e-9) return;
    glm::dvec3 hit = origin + (glm::dot(pl - origin, n) / facing) * direction;
    EdgeOffset current =
        scene_surface.offsets.empty() ? EdgeOffset{} : scene_surface.offsets[selected_edge_][dragging_handle_];
    glm::dvec3 unoffset = *handle - length * (current.along * along + current.across * across);
    glm::dvec3 d = hit - unoffset;
    // The committed offset is the drag's origin: previews replace each other.
    preview({"set_edge_offset", json({{"from", session_->scene().markers[l].name},
                                      {"to", session_->scene().markers[m].name},
                                      {"along", std::clamp(glm::dot(d, along) / length, -0.5, 0.5)},
                                      {"across", std::clamp(glm::dot(d, across) / length, -0.5, 0.5)}})
                                    .dump()});
  }

  void add_marker_at(const glm::dvec3& p) {
    std::string name = new_marker_name_;
    while (session_->scene().marker_index(name) >= 0) name = fmt::format("{}_{}", new_marker_name_, marker_counter_++);
    json arguments = {{"name", name}, {"position", {p.x, p.y, p.z}}};
    if (mirror_mode_ && session_->has_topology()) {
      const Projection& projection = session_->pipeline().topology.projection;
      std::string partner = partner_name(name);
      if (!name.ends_with("_L") && !name.ends_with("_R")) {
        arguments["name"] = name + "_L";
        partner = name + "_R";
      }
      glm::dvec3 point = projection.centre, normal = projection.right;
      arguments["mirror"] = {
          {"name", partner}, {"point", {point.x, point.y, point.z}}, {"normal", {normal.x, normal.y, normal.z}}};
    }
    run({"add_marker", arguments.dump()});
    selected_marker_ = static_cast<int>(session_->scene().markers.size()) - (arguments.contains("mirror") ? 2 : 1);
  }

  // --- drawing ------------------------------------------------------------------------------------
  void draw_viewport() {
    if (!gpu_) return;
    auto start = std::chrono::steady_clock::now();
    bool bound = session_->has_binding();
    if (bound) {
      std::vector<glm::dvec3> markers =
          show_take_ ? session_->frame_markers() : session_->pipeline().topology.markers.positions;
      if (use_gpu_ || !show_take_) {
        gpu_->deformer->deform(markers);
      } else if (auto mesh = session_->deformed_mesh(); mesh) {
        gpu_->deformer->deform(markers);  // for the overlays
        gpu_->deformer->upload_predeformed(mesh->positions, vertex_normals(*mesh));
      }
    }
    settings_.shading = shading_ == 0   ? Shading::skin
                        : shading_ == 1 ? Shading::flat
                        : shading_ == 2 ? Shading::normals
                        : shading_ == 3 ? Shading::colours
                                        : Shading::compression;
    // Binding colours and strain need a binding.
    if (shading_ >= 3 && !bound) settings_.shading = Shading::skin;
    settings_.overlays.markers = false;
    RenderSettings drawn = settings_;
    if (!bound) drawn.overlays = {};
    gpu_timer_.begin();  // after the CPU's part: the GPU would idle waiting for it
    gpu_->renderer->draw(drawn);
    const auto& markers = marker_positions();
    const auto& scene = session_->scene();
    if (show_boundaries_ && session_->has_topology() && markers.size() == scene.markers.size()) {
      for (const auto& boundary : scene.boundaries) {
        std::vector<glm::dvec3> segments;
        size_t n = boundary.markers.size();
        for (size_t k = 0; k + (boundary.kind == BoundaryKind::midline ? 1 : 0) < n && n > 1; ++k) {
          int a = scene.marker_index(boundary.markers[k]), b = scene.marker_index(boundary.markers[(k + 1) % n]);
          if (a < 0 || b < 0) continue;
          segments.push_back(markers[a]);
          segments.push_back(markers[b]);
        }
        glm::vec4 colour = boundary.kind == BoundaryKind::mask    ? glm::vec4(1.0f, 0.55f, 0.1f, 1.0f)
                           : boundary.kind == BoundaryKind::mouth ? glm::vec4(1.0f, 0.25f, 0.3f, 1.0f)
                           : boundary.kind == BoundaryKind::eye   ? glm::vec4(0.3f, 0.8f, 1.0f, 1.0f)
                                                                  : glm::vec4(0.8f, 0.8f, 0.8f, 1.0f);
        gpu_->renderer->draw_lines(segments, colour);
      }
    }
    if (show_edge_points_ && session_->has_surface()) {
      const ControlSurface& surface = bound ? gpu_->deformer->surface() : session_->pipeline().surface->surface;
      std::vector<glm::dvec3> points;
      for (size_t e = 0; e < surface.mesh().edges.size(); ++e)
        for (int end = 0; end < 2; ++end) points.push_back(surface.edge_point(static_cast<int>(e), end));
      gpu_->renderer->draw_points(points, {0.9f, 0.4f, 1.0f, 1.0f}, 4.0f);
    }
    if (selected_edge_ >= 0 && session_->has_surface() &&
        selected_edge_ < static_cast<int>(session_->pipeline().surface->surface.mesh().edges.size())) {
      const ControlSurface& surface = bound ? gpu_->deformer->surface() : session_->pipeline().surface->surface;
      const auto& edge = surface.mesh().edges[selected_edge_];
      std::vector<glm::dvec3> curve;
      glm::dvec3 p0 = surface.positions()[edge[0]], p1 = surface.edge_point(selected_edge_, 0),
                 p2 = surface.edge_point(selected_edge_, 1), p3 = surface.positions()[edge[1]];
      for (int k = 0; k < 16; ++k)
        for (int end = 0; end < 2; ++end) {
          double t = (k + end) / 16.0, s = 1.0 - t;
          curve.push_back(s * s * s * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 + t * t * t * p3);
        }
      gpu_->renderer->draw_lines(curve, {1.0f, 1.0f, 0.2f, 1.0f});
      std::vector<glm::dvec3> handles{p1, p2};
      gpu_->renderer->draw_points(handles, {1.0f, 1.0f, 0.2f, 1.0f}, 10.0f);
    }
    if (show_medial_) {
      gpu_->renderer->draw_points(medial_points_, {0.2f, 0.6f, 0.7f, 0.6f}, 2.0f);
      gpu_->renderer->draw_points(medial_crossings_, {1.0f, 0.2f, 0.2f, 1.0f}, 5.0f);
    }
    if (show_markers_ && !markers.empty()) {
      gpu_->renderer->draw_points(markers, settings_.marker_colour, settings_.marker_size);
      std::vector<glm::dvec3> highlighted;
      if (selected_marker_ >= 0 && selected_marker_ < static_cast<int>(markers.size()))
        highlighted.push_back(markers[selected_marker_]);
      gpu_->renderer->draw_points(highlighted, {1.0f, 1.0f, 1.0f, 1.0f}, settings_.marker_size + 5.0f);
      if (hovered_marker_ >= 0 && hovered_marker_ < static_cast<int>(markers.size())) {
        std::vector<glm::dvec3> hovered{markers[hovered_marker_]};
        gpu_->renderer->draw_points(hovered, {1.0f, 0.9f, 0.3f, 1.0f}, settings_.marker_size + 3.0f);
      }
    }
    if (show_performer_ && show_take_ && session_->animation()) performer_markers();
    if (hover_point_ && !show_take_) {
      std::vector<glm::dvec3> hover{*hover_point_};
      gpu_->renderer->draw_points(hover, {1.0f, 1.0f, 1.0f, 0.8f}, 5.0f);
    }
    gpu_timer_.end();
    // A software renderer (llvmpipe) draws on these CPUs, later, when flushed: time it with the rest.
    if (context_.software()) context_.finish();
    cpu_ms_ = 0.9 * cpu_ms_ +
              0.1 * std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

  // The performer's markers at the current frame, beside the model: turned into the model's frame by
  // the rigid motion that best maps the performer's first frame onto the markers they drive, then moved
  // 1.25 marker-layout widths to the right. What drives the retargeted markers, in the performer's shape.
  void performer_markers() {
    const SceneAnimation& animation = *session_->animation();
    const auto& frames = animation.performer.frames;
    int frame = std::clamp(session_->frame(), 0, static_cast<int>(frames.size()) - 1);
    if (frames.empty() || marker_positions().empty()) return;
    // Scene markers driven by a performer marker pair the two layouts at the first frame.
    std::vector<glm::dvec3> from, to;
    for (size_t i = 0; i < animation.source.size() && !animation.take.frames.empty(); ++i) {
      int m = animation.source[i];
      if (m >= 0 && is_measured(frames[0][m])) {
        from.push_back(frames[0][m]);
        to.push_back(animation.take.frames[0][i]);
      }
    }
    RigidTransform to_model = best_rigid_transform(from, to);
    glm::dvec3 right = glm::transpose(glm::dmat3(settings_.camera.view()))[0];
    double lo = 1e300, hi = -1e300;
    for (const auto& p : marker_positions()) {
      lo = std::min(lo, glm::dot(p, right));
      hi = std::max(hi, glm::dot(p, right));
    }
    glm::dvec3 shift = 1.25 * (hi - lo) * right;
    std::vector<glm::dvec3> points;
    for (const auto& p : frames[frame])
      if (is_measured(p)) points.push_back(to_model.apply(p) + shift);
    gpu_->renderer->draw_points(points, {1.0f, 0.55f, 0.2f, 1.0f}, settings_.marker_size);
  }

  void marker_names() {
    ImDrawList* draw = ImGui::GetBackgroundDrawList();
    const auto& positions = marker_positions();
    for (size_t m = 0; m < positions.size() && m < session_->scene().markers.size(); ++m) {
      auto pixel = to_screen(positions[m]);
      if (!pixel) continue;
      ImVec2 at(static_cast<float>(pixel->x) + 7, static_cast<float>(pixel->y) - 7);
      const char* name = session_->scene().markers[m].name.c_str();
      draw->AddText(ImVec2(at.x + 1, at.y + 1), IM_COL32(0, 0, 0, 200), name);
      draw->AddText(
          at, static_cast<int>(m) == selected_marker_ ? IM_COL32(255, 255, 255, 255) : IM_COL32(190, 255, 200, 255),
          name);
    }
  }

  // --- panels -------------------------------------------------------------------------------------
  void menu_bar() {
    if (!ImGui::BeginMainMenuBar()) return;
    if (ImGui::BeginMenu("File")) {
      if (ImGui::MenuItem("Open...")) open_popup("Open");
      if (ImGui::MenuItem("Save", "Ctrl+S")) run({"save", "{}"});
      if (ImGui::MenuItem("Save as...")) open_popup("Save as");
      if (ImGui::BeginMenu("Recent")) {
        for (const auto& file : read_recent_files())
          if (ImGui::MenuItem(file.c_str())) open_scene(file);
        ImGui::EndMenu();
      }
      ImGui::Separator();
      if (ImGui::MenuItem("Export frame as OBJ...")) open_popup("Export OBJ");
      if (ImGui::MenuItem("Screenshot...")) open_popup("Screenshot");
      ImGui::Separator();
      if (ImGui::MenuItem("Quit")) quit_ = true;
      ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("Edit")) {
      if (ImGui::MenuItem("Undo", "Ctrl+Z", false, session_->stack().can_undo())) run({"undo", "{}"});
      if (ImGui::MenuItem("Redo", "Ctrl+Shift+Z", false, session_->stack().can_redo())) run({"redo", "{}"});
      ImGui::MenuItem("History", nullptr, &show_history_);
      ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("View")) {
      if (ImGui::MenuItem("Front", "1")) settings_.camera.yaw = settings_.camera.pitch = 0.0;
      if (ImGui::MenuItem("Side", "3")) {
        settings_.camera.yaw = 90.0;
        settings_.camera.pitch = 0.0;
      }
      if (ImGui::MenuItem("Frame selected", "F")) frame_selection();
      if (ImGui::MenuItem("Store view in scene"))
        run({"set_camera",
             json({{"target", {settings_.camera.target.x, settings_.camera.target.y, settings_.camera.target.z}},
                   {"yaw", settings_.camera.yaw},
                   {"pitch", settings_.camera.pitch},
                   {"distance", settings_.camera.distance},
                   {"fov", settings_.camera.fov_y}})
                 .dump()});
      ImGui::Separator();
      int previous = shading_;
      for (int s = 0; s < static_cast<int>(std::size(shading_names)); ++s)
        if (ImGui::MenuItem(shading_names[s], nullptr, shading_ == s)) shading_ = s;
      if (previous != shading_) apply_shading_colours();
      ImGui::MenuItem("Wrinkles", nullptr, &settings_.wrinkles, gpu_ && gpu_->renderer->has_wrinkle_model());
      ImGui::Separator();
      ImGui::MenuItem("Markers", nullptr, &show_markers_);
      ImGui::MenuItem("Performer's markers (with a take)", nullptr, &show_performer_);
      ImGui::MenuItem("Boundaries", nullptr, &show_boundaries_);
      ImGui::MenuItem("Control polyhedron", nullptr, &settings_.overlays.control_polyhedron);
      ImGui::MenuItem("Micro-patches", nullptr, &settings_.overlays.patch_edges);
      ImGui::MenuItem("Edge-curve control points", nullptr, &show_edge_points_);
      ImGui::MenuItem("Singular vertices", nullptr, &settings_.overlays.singular_vertices);
      ImGui::MenuItem("Wireframe", nullptr, &settings_.overlays.wireframe);
      if (ImGui::MenuItem("Medial-surface approximation", nullptr, &show_medial_) && show_medial_) compute_medial();
      ImGui::EndMenu();
    }
    std::string title = session_->scene().path.filename().string() + (session_->dirty() ? " *" : "");
    ImGui::SameLine(ImGui::GetWindowWidth() - ImGui::CalcTextSize(title.c_str()).x - 20);
    ImGui::TextUnformatted(title.c_str());
    ImGui::EndMainMenuBar();
  }

  void open_popup(const std::string& name) {
    popup_ = name;
    path_buffer_ = name == "Save as" ? session_->scene().path.string() : "";
  }

  void open_scene(const std::filesystem::path& path) {
    auto opened = StudioSession::open(path);
    if (!opened) {
      message(opened.error().message, true);
      return;
    }
    session_ = std::move(*opened);
    session_->update();
    gpu_.reset();
    gpu_key_.clear();
    selected_marker_ = selected_edge_ = -1;
    settings_.camera = scene_camera(session_->pipeline(), static_cast<double>(width_) / std::max(height_, 1));
    remember_recent_file(path);
    message("opened " + path.string());
  }

  void popups() {
    if (!popup_.empty()) {
      ImGui::OpenPopup(popup_.c_str());
      popup_.clear();
    }
    if (recovery_offered_) {
      ImGui::OpenPopup("Recover");
      recovery_offered_ = false;
    }
    if (ImGui::BeginPopupModal("Recover", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::Text("Unsaved changes of this scene were kept in\n%s", session_->autosave_path().string().c_str());
      if (button("Recover")) {
        auto recovered = load_scene(session_->autosave_path());
        if (recovered) {
          recovered->path = session_->scene().path;
          session_->stack().replace({"recover_autosave", "{}"}, *recovered);
          message("recovered the autosaved scene (Ctrl+Z returns to the saved file)");
        } else {
          message(recovered.error().message, true);
        }
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (button("Discard")) {
        std::error_code ignored;
        std::filesystem::remove(session_->autosave_path(), ignored);
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
    for (const char* name : {"Open", "Save as", "Export OBJ", "Screenshot"}) {
      if (!ImGui::BeginPopupModal(name, nullptr, ImGuiWindowFlags_AlwaysAutoResize)) continue;
      ImGui::SetNextItemWidth(480);
      ImGui::InputText("file", &path_buffer_);
      if (button("OK") && !path_buffer_.empty()) {
        std::string n = name;
        if (n == "Open")
          open_scene(path_buffer_);
        else if (n == "Save as")
          run({"save", json({{"path", path_buffer_}}).dump()});
        else if (n == "Export OBJ")
          run({"export_obj", json({{"path", path_buffer_}}).dump()});
        else
          run({"screenshot", json({{"path", path_buffer_}}).dump()});
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (button("Cancel")) ImGui::CloseCurrentPopup();
      ImGui::EndPopup();
    }
  }
  void tool_window() {
    ImGui::SetNextWindowPos(ImVec2(8, 28), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(440, static_cast<float>(height_) - 150), ImGuiCond_FirstUseEver);
    ImGui::Begin("Tools");
    if (ImGui::BeginTabBar("panels")) {
      for (int p = 0; p < 6; ++p) {
        ImGuiTabItemFlags flags = requested_panel_ == p ? ImGuiTabItemFlags_SetSelected : 0;
        bool open = ImGui::BeginTabItem(panel_names[p], nullptr, flags);
        ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
        buttons_[std::string("tab ") + panel_names[p]] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
        if (open) {
          active_panel_ = p;
          switch (p) {
            case markers_panel:
              markers_tab();
              break;
            case boundaries_panel:
              boundaries_tab();
              break;
            case topology_panel:
              topology_tab();
              break;
            case surface_panel:
              surface_tab();
              break;
            case binding_panel:
              binding_tab();
              break;
            case animation_panel:
              animation_tab();
              break;
          }
          ImGui::EndTabItem();
        }
      }
      ImGui::EndTabBar();
    }
    requested_panel_ = -1;
    ImGui::End();
  }

  void markers_tab() {
    const Scene& scene = session_->scene();
    ImGui::Checkbox("add on click", &adding_markers_);
    ImGui::SameLine();
    ImGui::Checkbox("mirror", &mirror_mode_);
    ImGui::SetNextItemWidth(200);
    ImGui::InputText("new name", &new_marker_name_);
    ImGui::TextDisabled("click a marker to select it, drag it to slide it on the surface");
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##filter", "search markers", &marker_filter_);
    if (ImGui::BeginListBox("##markers", ImVec2(-1, 260))) {
      for (size_t m = 0; m < scene.markers.size(); ++m) {
        const std::string& name = scene.markers[m].name;
        if (!marker_filter_.empty() && name.find(marker_filter_) == std::string::npos) continue;
        if (ImGui::Selectable(name.c_str(), selected_marker_ == static_cast<int>(m))) {
          selected_marker_ = static_cast<int>(m);
          rename_buffer_ = name;
        }
      }
      ImGui::EndListBox();
    }
    if (selected_marker_ < 0 || selected_marker_ >= static_cast<int>(scene.markers.size())) return;
    const MarkerSpec& marker = scene.markers[selected_marker_];
    ImGui::Separator();
    ImGui::Text("%s", marker.name.c_str());
    if (marker.position)
      ImGui::Text("at (%.3f, %.3f, %.3f)", marker.position->x, marker.position->y, marker.position->z);
    else
      ImGui::Text("on vertex %d", marker.vertex);
    if (rename_buffer_.empty()) rename_buffer_ = marker.name;
    ImGui::SetNextItemWidth(200);
    ImGui::InputText("##rename", &rename_buffer_);
    ImGui::SameLine();
    if (button("Rename") && rename_buffer_ != marker.name)
      run({"rename_marker", json({{"name", marker.name}, {"to", rename_buffer_}}).dump()});
    ImGui::SameLine();
    if (button("Delete")) {
      run({"delete_marker", json({{"name", marker.name}}).dump()});
      selected_marker_ = -1;
      return;
    }
    std::string partner;
    for (const auto& pair : scene.mirror_pairs)
      if (pair[0] == marker.name || pair[1] == marker.name) partner = pair[0] == marker.name ? pair[1] : pair[0];
    if (!partner.empty()) {
      ImGui::Text("paired with %s", partner.c_str());
      ImGui::SameLine();
      if (button("Unpair")) run({"unpair_marker", json({{"name", marker.name}}).dump()});
    } else if (ImGui::BeginCombo("pair with", "choose...")) {
      for (const auto& other : scene.markers)
        if (other.name != marker.name && ImGui::Selectable(other.name.c_str()))
          run({"pair_markers", json({{"left", marker.name}, {"right", other.name}}).dump()});
      ImGui::EndCombo();
    }
  }

  void boundaries_tab() {
    const Scene& scene = session_->scene();
    static const char* kinds[] = {"mask", "mouth", "eye", "midline"};
    for (size_t b = 0; b < scene.boundaries.size(); ++b) {
      const BoundarySpec& boundary = scene.boundaries[b];
      ImGui::PushID(static_cast<int>(b));
      bool drawing = drawing_boundary_ == static_cast<int>(b);
      std::string label = fmt::format("{} ({}, {} markers){}", boundary.name, to_string(boundary.kind),
                                      boundary.markers.size(), drawing ? "  - drawing" : "");
      if (ImGui::CollapsingHeader(label.c_str())) {
        if (button(drawing ? "Stop drawing" : "Draw")) drawing_boundary_ = drawing ? -1 : static_cast<int>(b);
        ImGui::SameLine();
        if (button("Reverse")) run({"reverse_boundary", json({{"name", boundary.name}}).dump()});
        ImGui::SameLine();
        if (button("Delete")) {
          run({"delete_boundary", json({{"name", boundary.name}}).dump()});
          drawing_boundary_ = -1;
          ImGui::PopID();
          break;
        }
        int kind = static_cast<int>(boundary.kind);
        ImGui::SetNextItemWidth(120);
        if (ImGui::Combo("kind", &kind, kinds, 4))
          run({"set_boundary", json({{"name", boundary.name}, {"kind", kinds[kind]}}).dump()});
        for (size_t k = 0; k < boundary.markers.size(); ++k) {
          ImGui::PushID(static_cast<int>(k));
          ImGui::Text("%2zu %s", k, boundary.markers[k].c_str());
          ImGui::SameLine(220);
          if (ImGui::SmallButton("remove"))
            run({"remove_boundary_marker",
                 json({{"boundary", boundary.name}, {"marker", boundary.markers[k]}}).dump()});
          if (selected_marker_ >= 0 && selected_marker_ < static_cast<int>(scene.markers.size())) {
            ImGui::SameLine();
            if (ImGui::SmallButton("insert selected before"))
              run({"insert_boundary_marker",
                   json({{"boundary", boundary.name}, {"marker", scene.markers[selected_marker_].name}, {"index", k}})
                       .dump()});
          }
          ImGui::PopID();
        }
      }
      ImGui::PopID();
    }
    ImGui::Separator();
    ImGui::SetNextItemWidth(140);
    ImGui::InputText("name", &new_boundary_name_);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    ImGui::Combo("##kind", &new_boundary_kind_, kinds, 4);
    ImGui::SameLine();
    if (button("New boundary")) {
      run({"add_boundary",
           json({{"name", new_boundary_name_}, {"kind", kinds[new_boundary_kind_]}, {"markers", json::array()}})
               .dump()});
      drawing_boundary_ = static_cast<int>(session_->scene().boundaries.size()) - 1;
    }
    ImGui::TextDisabled("Draw: click markers in the viewport in order (loops close by themselves)");
    validation_message();
  }

  void validation_message() {
    if (session_->stage_error()) {
      ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 110, 110, 255));
      ImGui::TextWrapped("%s", session_->stage_error()->message.c_str());
      ImGui::PopStyleColor();
    } else if (session_->has_topology()) {
      ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.5f, 1.0f), "the boundaries are valid");
    }
  }

  void topology_tab() {
    const Scene& scene = session_->scene();
    static const char* projections[] = {"auto", "cylindrical", "ellipsoidal", "planar"};
    static const char* modes[] = {"conforming", "constrained"};
    int projection = static_cast<int>(scene.projection);
    if (ImGui::Combo("projection", &projection, projections, 4))
      run({"set_projection", json({{"type", projections[projection]}}).dump()});
    int mode = static_cast<int>(scene.topology_mode);
    if (ImGui::Combo("triangulation", &mode, modes, 2))
      run({"set_topology_mode", json({{"mode", modes[mode]}}).dump()});
    bool mirror = scene.mirror;
    if (ImGui::Checkbox("mirror the left half", &mirror)) run({"mirror", json({{"enabled", mirror}}).dump()});
    if (button("Rebuild")) run({"rebuild_topology", "{}"});
    validation_message();
    if (!session_->has_topology()) return;
    const SceneTopology& topology = session_->pipeline().topology;
    ImGui::Separator();
    for (const auto& line : topology.projection_report) ImGui::TextWrapped("%s", line.c_str());
    ImGui::Text("%d markers, %zu inserted points, %zu triangles, Euler characteristic %d",
                topology.topology.marker_count, topology.topology.steiner.size(), topology.topology.triangles.size(),
                topology.topology.euler_characteristic());
  }

  void surface_tab() {
    if (!session_->has_surface()) {
      validation_message();
      return;
    }
    const SceneSurface& surface = *session_->pipeline().surface;
    const Scene& scene = session_->scene();
    ImGui::Text("G1 defect: %.2f deg at most across control edges (%.2g inside patches)",
                surface.defect.max_macro_edge_degrees, surface.defect.max_split_edge_degrees);
    ImGui::TextDisabled("click an edge in the domain view, then drag its handles in the viewport");
    if (button("Reset all offsets")) run({"reset_edge_offsets", "{}"});
    const ControlMesh& mesh = surface.surface.mesh();
    if (selected_edge_ < 0 || selected_edge_ >= static_cast<int>(mesh.edges.size())) return;
    const auto& edge = mesh.edges[selected_edge_];
    ImGui::Separator();
    ImGui::Text("edge %d: G1 defect %.2f deg", selected_edge_, surface.defect.per_edge_degrees[selected_edge_]);
    if (edge[0] >= mesh.marker_count || edge[1] >= mesh.marker_count) {
      ImGui::TextWrapped("this edge ends on an inserted point: its curve follows its parent segment");
      return;
    }
    for (int end = 0; end < 2; ++end) {
      const std::string& from = scene.markers[edge[end]].name;
      const std::string& to = scene.markers[edge[1 - end]].name;
      EdgeOffset offset = surface.offsets.empty() ? EdgeOffset{} : surface.offsets[selected_edge_][end];
      float values[2] = {static_cast<float>(offset.along), static_cast<float>(offset.across)};
      ImGui::PushID(end);
      ImGui::Text("at %s (towards %s)", from.c_str(), to.c_str());
      if (ImGui::DragFloat2("along, across", values, 0.002f, -0.5f, 0.5f, "%.3f"))
        preview({"set_edge_offset",
                 json({{"from", from}, {"to", to}, {"along", values[0]}, {"across", values[1]}}).dump()});
      if (ImGui::IsItemDeactivatedAfterEdit()) session_->stack().commit();
      ImGui::SameLine();
      if (ImGui::SmallButton("reset")) run({"reset_edge_offsets", json({{"from", from}, {"to", to}}).dump()});
      ImGui::PopID();
    }
  }

  void binding_tab() {
    if (button("Bind")) start_binding();
    validation_message();
    if (!session_->has_binding()) {
      ImGui::TextDisabled("not bound yet");
      return;
    }
    const Binding& binding = session_->pipeline().binding->binding;
    ImGui::Text("bound in %.0f ms", 1000.0 * session_->last_bind_seconds());
    static const char* names[] = {"bound", "outside the coverage", "singular", "rigid"};
    for (int s = 0; s < 4; ++s) ImGui::BulletText("%s: %d", names[s], binding.counts[s]);
    if (ImGui::Checkbox("medial-surface approximation", &show_medial_) && show_medial_) compute_medial();
    ImGui::Text("singular and outside vertices (click to frame):");
    if (ImGui::BeginListBox("##vertices", ImVec2(-1, 220))) {
      int shown = 0;
      for (size_t v = 0; v < binding.vertices.size() && shown < 500; ++v) {
        BindStatus status = binding.vertices[v].status;
        if (status != BindStatus::singular && status != BindStatus::outside) continue;
        ++shown;
        std::string label = fmt::format("{} {}", v, to_string(status));
        if (ImGui::Selectable(label.c_str())) run({"frame_vertex", json({{"vertex", v}}).dump()});
      }
      ImGui::EndListBox();
    }
  }

  void animation_tab() {
    take_section();
    wrinkles_section();
  }

  void wrinkles_section() {
    ImGui::Separator();
    ImGui::TextUnformatted("Wrinkles");
    if (wrinkle_info_.empty())
      ImGui::TextDisabled(session_->scene().wrinkle_model.empty() ? "no wrinkle model" : "the model is not loaded");
    else
      ImGui::Text("model %s", wrinkle_info_.c_str());
    if (wrinkle_path_.empty()) wrinkle_path_ = session_->scene().wrinkle_model;
    ImGui::SetNextItemWidth(220);
    ImGui::InputTextWithHint("##wrinkle_model", "wrinkles fit folder", &wrinkle_path_);
    ImGui::SameLine();
    if (button("Set model")) run({"set_wrinkle_model", json({{"path", wrinkle_path_}}).dump()});
    ImGui::BeginDisabled(wrinkle_info_.empty());
    ImGui::Checkbox("wrinkles on", &settings_.wrinkles);
    ImGui::EndDisabled();
    bool compression = shading_ == 4;
    if (ImGui::Checkbox("show compression", &compression)) {
      shading_ = compression ? 4 : 0;
      apply_shading_colours();
    }
  }

  void take_section() {
    if (session_->scene().animation.empty()) {
      ImGui::TextDisabled("the scene has no take (set_animation)");
      return;
    }
    if (!session_->animation()) {
      if (button("Load take")) run({"load_animation", "{}"});
      return;
    }
    const auto& take = session_->animation()->take;
    ImGui::Text("%zu frames at %.0f Hz, %zu markers", take.frames.size(), take.rate, take.names.size());
    if (!session_->animation()->filled.empty())
      ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%zu gaps filled", session_->animation()->filled.size());
    ImGui::Checkbox("show take", &show_take_);
    ImGui::Checkbox("GPU deformer", &use_gpu_);
    if (context_.software())
      ImGui::Text("viewport %.2f ms (software renderer)", cpu_ms_);
    else
      ImGui::Text("viewport: CPU %.2f ms, GPU %.2f ms", cpu_ms_, gpu_timer_.last_ms());
  }

  void timeline_window() {
    if (!session_->animation()) return;
    ImGui::SetNextWindowPos(ImVec2(460, static_cast<float>(height_) - 110), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(static_cast<float>(width_) - 470, 80), ImGuiCond_FirstUseEver);
    ImGui::Begin("Timeline");
    if (button(playing_ ? "Pause" : "Play")) run({"play", playing_ ? R"({"playing": false})" : "{}"});
    ImGui::SameLine();
    ImGui::Checkbox("loop", &loop_);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(100);
    ImGui::SliderFloat("speed", &speed_, 0.1f, 2.0f, "%.2fx");
    ImGui::SameLine();
    int frame = session_->frame();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderInt("##frame", &frame, 0, session_->animation()->frame_count() - 1)) {
      session_->set_frame(frame);
      show_take_ = true;
    }
    // Filled gaps drawn under the slider.
    ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    ImDrawList* draw = ImGui::GetWindowDrawList();
    double count = std::max(1, session_->animation()->frame_count() - 1);
    for (const auto& gap : session_->animation()->filled) {
      float x0 = lo.x + static_cast<float>(gap.gap.first_frame_index / count) * (hi.x - lo.x);
      float x1 =
          lo.x + static_cast<float>((gap.gap.first_frame_index + gap.gap.frame_count - 1) / count) * (hi.x - lo.x);
      draw->AddRectFilled(ImVec2(x0, hi.y), ImVec2(std::max(x1, x0 + 2), hi.y + 4), IM_COL32(255, 190, 60, 255));
    }
    ImGui::End();
  }

  void history_window() {
    if (!show_history_) return;
    ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) - 420, 28), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(400, 300), ImGuiCond_FirstUseEver);
    ImGui::Begin("History", &show_history_);
    const auto& steps = session_->stack().history();
    size_t position = session_->stack().position();
    if (ImGui::Selectable("(opened)", position == 0))
      while (session_->stack().undo()) {
      }
    for (size_t k = 0; k < steps.size(); ++k) {
      ImGui::PushID(static_cast<int>(k));
      bool applied = k < position;
      ImGui::PushStyleColor(ImGuiCol_Text, applied ? IM_COL32(230, 230, 230, 255) : IM_COL32(130, 130, 130, 255));
      if (ImGui::Selectable(steps[k].command.describe().c_str(), k + 1 == position)) {
        while (session_->stack().position() > k + 1) session_->stack().undo();
        while (session_->stack().position() < k + 1) session_->stack().redo();
      }
      ImGui::PopStyleColor();
      ImGui::PopID();
    }
    ImGui::End();
  }

  // The 2-D domain: triangles, boundaries, markers and inserted points; on the Surface tab the
  // control edges are coloured by their G1 defect and a click selects one.
  void domain_window() {
    if (active_panel_ != topology_panel && active_panel_ != surface_panel) return;
    ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) - 470, 28), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(460, 460), ImGuiCond_FirstUseEver);
    ImGui::Begin("Domain");
    if (!session_->has_topology()) {
      validation_message();
      ImGui::End();
      return;
    }
    const ControlTopology& topology = session_->pipeline().topology.topology;
    ImVec2 origin = ImGui::GetCursorScreenPos(), size = ImGui::GetContentRegionAvail();
    ImGui::InvisibleButton("domain", size);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(25, 27, 30, 255));
    glm::dvec2 lo(1e300), hi(-1e300);
    for (const auto& p : topology.domain_points) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    double scale = 0.92 * std::min(size.x / std::max(hi.x - lo.x, 1e-9), size.y / std::max(hi.y - lo.y, 1e-9));
    glm::dvec2 middle = (lo + hi) / 2.0;
    auto at = [&](int v) {
      glm::dvec2 p = topology.domain_points[v];
      return ImVec2(origin.x + size.x / 2 + static_cast<float>((p.x - middle.x) * scale),
                    origin.y + size.y / 2 - static_cast<float>((p.y - middle.y) * scale));
    };
    bool surface_view = active_panel_ == surface_panel && session_->has_surface();
    if (surface_view) {
      const SceneSurface& surface = *session_->pipeline().surface;
      const auto& edges = surface.surface.mesh().edges;
      double worst = std::max(surface.defect.max_macro_edge_degrees, 1e-9);
      for (size_t e = 0; e < edges.size(); ++e) {
        auto c = ramp_colour(surface.defect.per_edge_degrees[e] / worst);
        float thickness = static_cast<int>(e) == selected_edge_ ? 4.0f : 1.5f;
        draw->AddLine(at(edges[e][0]), at(edges[e][1]),
                      static_cast<int>(e) == selected_edge_ ? IM_COL32(255, 255, 60, 255) : colour_u32(c), thickness);
      }
      if (ImGui::IsItemClicked()) {
        ImVec2 mouse = ImGui::GetIO().MousePos;
        double best = 12.0;
        for (size_t e = 0; e < edges.size(); ++e) {
          ImVec2 a = at(edges[e][0]), b = at(edges[e][1]);
          glm::dvec2 pa(a.x, a.y), pb(b.x, b.y), q(mouse.x, mouse.y);
          double t = std::clamp(glm::dot(q - pa, pb - pa) / std::max(glm::dot(pb - pa, pb - pa), 1e-12), 0.0, 1.0);
          double d = glm::length(pa + t * (pb - pa) - q);
          if (d < best) {
            best = d;
            selected_edge_ = static_cast<int>(e);
          }
        }
      }
    } else {
      for (const auto& t : topology.triangles)
        draw->AddTriangle(at(t[0]), at(t[1]), at(t[2]), IM_COL32(120, 125, 135, 255), 1.0f);
    }
    for (size_t b = 0; b < topology.boundary_vertices.size(); ++b) {
      const auto& loop = topology.boundary_vertices[b];
      bool open =
          b < session_->scene().boundaries.size() && session_->scene().boundaries[b].kind == BoundaryKind::midline;
      for (size_t k = 0; k + (open ? 1 : 0) < loop.size() && loop.size() > 1; ++k)
        draw->AddLine(at(loop[k]), at(loop[(k + 1) % loop.size()]), IM_COL32(255, 150, 40, 255), 2.0f);
    }
    // Markers the current error names are drawn red.
    std::string error = session_->stage_error() ? session_->stage_error()->message : "";
    for (int v = 0; v < topology.vertex_count(); ++v) {
      bool marker = v < topology.marker_count;
      ImU32 colour = marker ? IM_COL32(120, 255, 140, 255) : IM_COL32(255, 170, 60, 255);
      if (marker && v < static_cast<int>(session_->scene().markers.size()) && !error.empty() &&
          error.find("'" + session_->scene().markers[v].name + "'") != std::string::npos)
        colour = IM_COL32(255, 60, 60, 255);
      draw->AddCircleFilled(at(v), v == selected_marker_ ? 6.0f : 3.0f, colour);
    }
    ImGui::End();
  }

  void status_bar() {
    ImGui::SetNextWindowPos(ImVec2(0, static_cast<float>(height_) - 26));
    ImGui::SetNextWindowSize(ImVec2(static_cast<float>(width_), 26));
    ImGui::Begin("##status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoBringToFrontOnFocus);
    if (message_is_error_)
      ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.45f, 1.0f), "%s", message_.c_str());
    else
      ImGui::TextUnformatted(message_.c_str());
    ImGui::End();
  }
};

int studio_command(const std::vector<std::string>& words) {
  using namespace cli;
  auto arguments = parse_arguments(words, {"script", "screenshot", "size", "probe"}, {"exit", "headless"});
  if (!arguments || arguments->positional.size() > 1) {
    fmt::print(stderr,
               "usage: facewarp studio [SCENE] [--script FILE] [--screenshot out.png] [--exit] [--headless] "
               "[--size WxH]\n");
    return usage_error;
  }
  StudioOptions options;
  options.scene = arguments->positional.empty() ? std::filesystem::path(FACEWARP_DEFAULT_SCENE)
                                                : std::filesystem::path(arguments->positional[0]);
  if (arguments->has("script")) options.script = arguments->options["script"];
  if (arguments->has("screenshot")) options.screenshot = arguments->options["screenshot"];
  if (arguments->has("probe")) options.probe = arguments->options["probe"];
  options.exit_after = arguments->has("exit");
  options.headless = arguments->has("headless");
  if (arguments->has("size") &&
      std::sscanf(arguments->options["size"].c_str(), "%dx%d", &options.width, &options.height) != 2) {
    fmt::print(stderr, "facewarp: --size takes WIDTHxHEIGHT\n");
    return usage_error;
  }
  return run_studio(options);
}

}  // namespace

int run_studio(const StudioOptions& options) {
  using cli::failed;
  auto session = StudioSession::open(options.scene);
  if (!session) {
    fmt::print(stderr, "facewarp: error: {}\n", session.error().message);
    return failed;
  }
  auto context =
      options.headless ? GlContext::headless() : GlContext::window("facewarp studio", options.width, options.height);
  if (!context) {
    fmt::print(stderr, "facewarp: error: {}\n", context.error().message);
    return failed;
  }
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // layouts are the studio's, not remembered between runs
  ImGui::StyleColorsDark();
  if (!options.headless) ImGui_ImplGlfw_InitForOpenGL((*context)->glfw_window(), true);
  ImGui_ImplOpenGL3_Init("#version 430 core");

  int status = 0;
  {
    Studio studio(std::move(*session), **context, options.width, options.height);
    std::unique_ptr<OffscreenTarget> target;
    if (options.headless) {
      auto created = OffscreenTarget::create(options.width, options.height);
      if (!created) {
        fmt::print(stderr, "facewarp: error: {}\n", created.error().message);
        return failed;
      }
      target = std::move(*created);
    }
    auto read_frame = [&]() -> RgbaImage {
      if (target) return target->read();
      int width = 0, height = 0;
      glfwGetFramebufferSize((*context)->glfw_window(), &width, &height);
      return read_window_pixels(width, height);
    };
    auto one_frame = [&](double seconds) {
      int width = options.width, height = options.height;
      if (target) {
        io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
        io.DeltaTime = static_cast<float>(std::max(seconds, 1e-3));
        ImGui_ImplOpenGL3_NewFrame();
        target->bind();
      } else {
        glfwPollEvents();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        glfwGetFramebufferSize((*context)->glfw_window(), &width, &height);
        bind_window_framebuffer();
      }
      studio.frame(width, height, seconds);
    };
    auto write_screenshots = [&](std::vector<std::filesystem::path> paths) {
      for (const auto& path : paths) {
        if (auto saved = save_png(path, read_frame()); !saved) {
          fmt::print(stderr, "facewarp: error: {}\n", saved.error().message);
          status = failed;
        } else {
          fmt::print("wrote {}\n", path.string());
        }
      }
    };
    // Two frames first, so that the windows have their sizes when the script starts.
    one_frame(1.0 / 60);
    one_frame(1.0 / 60);
    if (!options.script.empty()) {
      // Screenshots are taken after the frame that follows each one's command.
      auto text = read_file(options.script);
      if (!text) {
        fmt::print(stderr, "facewarp: error: {}\n", text.error().message);
        return failed;
      }
      auto ran = studio.session().run_script(options.script, [&](const Command& command) {
        auto result = studio.action(command);
        if (result && command.name == "screenshot") {
          one_frame(1.0 / 60);
          one_frame(1.0 / 60);
          write_screenshots(studio.take_pending_screenshots());
        } else if (result && (command.name == "show_panel" || command.name == "set_view" || command.name == "play")) {
          one_frame(1.0 / 60);
        }
        return result;
      });
      if (!ran) {
        fmt::print(stderr, "facewarp: error: {}\n", ran.error().message);
        status = failed;
      } else {
        fmt::print("ran {} commands from {}\n", *ran, options.script.string());
      }
    }
    one_frame(1.0 / 60);
    one_frame(1.0 / 60);
    if (!options.screenshot.empty()) write_screenshots({options.screenshot});
    if (!options.exit_after && !options.headless && status == 0) {
      auto last = std::chrono::steady_clock::now();
      while (!glfwWindowShouldClose((*context)->glfw_window()) && !studio.quit_requested()) {
        auto now = std::chrono::steady_clock::now();
        double seconds = std::chrono::duration<double>(now - last).count();
        last = now;
        one_frame(seconds);
        write_screenshots(studio.take_pending_screenshots());
        glfwSwapBuffers((*context)->glfw_window());
        if (!options.probe.empty()) (void)write_file_atomically(options.probe, studio.probe().dump());
      }
      if (studio.session().dirty())
        if (auto saved = studio.session().autosave(); saved)
          fmt::print(stderr, "facewarp: unsaved changes kept in {}\n", studio.session().autosave_path().string());
    }
    ImGui_ImplOpenGL3_Shutdown();
    if (!options.headless) ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  return status;
}

std::vector<CliCommand> studio_commands() {
  return {{"studio",
           "  studio [SCENE] [--script FILE] [--screenshot out.png] [--exit] [--headless] [--size WxH]\n"
           "      The interactive studio (default scene when none is given): markers, boundaries, topology,\n"
           "      control surface, binding and animation panels over undoable commands. --script runs\n"
           "      commands first (docs/studio.md), --screenshot saves the window afterwards, --exit leaves\n"
           "      then; --headless draws without a window (EGL), for scripts and tests.\n",
           studio_command}};
}

}  // namespace facewarp
