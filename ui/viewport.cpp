// The viewport: camera, picking (mouse ray against the rest mesh), mouse and key input, and the
// overlays drawn over the deformed mesh (markers, boundaries, edge curves, medial surface, performer).
#include <algorithm>
#include <chrono>
#include <cmath>

#include <backends/imgui_impl_opengl3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/mesh_picture.h"
#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "app/scene_wrinkles.h"
#include "geometry/medial_surface.h"
#include "geometry/shell_deformer.h"
#include "geometry/texture_space.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

const char* const shading_names[6] = {"skin", "flat", "normals", "binding", "compression", "pieces"};

namespace {

// The pieces shading's colour of mesh piece p.
std::array<float, 3> piece_colour(size_t p) {
  static const std::array<float, 3> palette[] = {{0.85f, 0.62f, 0.5f},  {0.35f, 0.65f, 0.95f}, {0.95f, 0.8f, 0.3f},
                                                 {0.55f, 0.85f, 0.45f}, {0.85f, 0.45f, 0.85f}, {0.4f, 0.85f, 0.85f}};
  return palette[p % std::size(palette)];
}

// Key codes as the ImGui GLFW backend reports them (GLFW's: letters and digits are their ASCII codes).
constexpr int key_keypad_1 = 321, key_keypad_3 = 323;

// The partner's name for mirror placement: x_L ↔ x_R.
std::string partner_name(const std::string& name) {
  if (name.ends_with("_L")) return name.substr(0, name.size() - 2) + "_R";
  if (name.ends_with("_R")) return name.substr(0, name.size() - 2) + "_L";
  return name + "_R";
}

bool key_pressed(ImGuiKey key) {
  return ImGui::IsKeyPressed(ImGui::GetKeyIndex(key));
}

}  // namespace

const std::vector<glm::dvec3>& Studio::marker_positions() const {
  if (show_take_ && gpu_ && session_->has_binding()) return gpu_->deformer->surface().positions();
  return session_->marker_positions();
}

void Studio::refresh_gpu_scene() {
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
    texture_derivatives_.clear();  // of the mesh just uploaded, made at the next CPU-deformed frame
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
std::shared_ptr<const WrinkleTextures> Studio::wrinkle_textures() {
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
  std::string key =
      fmt::format("{}:{}:{}", path.string(), std::filesystem::last_write_time(file, ignored).time_since_epoch().count(),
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

void Studio::apply_shading_colours() {
  if (!gpu_) return;
  if (shading_ == 3 && session_->has_binding()) {
    gpu_->deformer->set_vertex_colours(binding_vertex_colours(session_->pipeline().binding->binding));
  } else if (shading_ == 5) {
    // The mesh's pieces: each its own colour, those that will move rigidly grey.
    const auto& pieces = session_->mesh_check().pieces;
    std::vector<std::array<float, 3>> colours(session_->pipeline().mesh.positions.size(), {0.45f, 0.45f, 0.45f});
    for (size_t p = 0; p < pieces.size(); ++p) {
      if (piece_moves(p) != PieceMotion::follows) continue;
      for (int v : pieces[p].vertices) colours[v] = piece_colour(p);
    }
    gpu_->deformer->set_vertex_colours(colours);
  } else {
    gpu_->deformer->set_vertex_colours({});
  }
}

// What the viewport's colours mean, in its top right corner, for every shading mode but the skin's.
void Studio::shading_legend() {
  const bool bound = session_->has_binding();
  std::vector<std::pair<std::string, std::array<float, 3>>> entries;  // label, colour (none: text only)
  std::string title;
  switch (shading_) {
    case 0:  // the skin as it is: nothing to explain
      return;
    case 1:
      title = "flat: one normal per triangle, to see the facets";
      break;
    case 2:
      title = "normals: the shading normal's x, y, z as red, green, blue";
      entries = {{"+x", {1.0f, 0.5f, 0.5f}}, {"+y", {0.5f, 1.0f, 0.5f}}, {"+z", {0.5f, 0.5f, 1.0f}}};
      break;
    case 3: {
      if (!bound) {
        title = "binding: bind first (Binding tab); the skin is shown meanwhile";
        break;
      }
      title = "binding: how each vertex is bound";
      for (const auto& [label, rgb] : binding_legend(session_->pipeline().binding->binding))
        entries.push_back({label,
                           {static_cast<float>(rgb[0]) / 255.0f, static_cast<float>(rgb[1]) / 255.0f,
                            static_cast<float>(rgb[2]) / 255.0f}});
      break;
    }
    case 4: {
      if (!bound) {
        title = "compression: bind first (Binding tab); the skin is shown meanwhile";
        break;
      }
      title = fmt::format("compression: the skin's squeeze, 0 to {:.2g} (red)", settings_.compression_range);
      for (double t : {0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0}) {
        const auto rgb = ramp_colour(t);
        entries.push_back({fmt::format("{:.2g}", t * settings_.compression_range),
                           {static_cast<float>(rgb[0]) / 255.0f, static_cast<float>(rgb[1]) / 255.0f,
                            static_cast<float>(rgb[2]) / 255.0f}});
      }
      break;
    }
    case 5: {
      title = "pieces: each piece that follows the markers in a colour of its own";
      const auto& pieces = session_->mesh_check().pieces;
      for (size_t p = 0; p < pieces.size() && entries.size() < 6; ++p)
        if (piece_moves(p) == PieceMotion::follows)
          entries.push_back({fmt::format("{} vertices", pieces[p].vertices.size()), piece_colour(p)});
      entries.push_back({"rigid with the head", {0.45f, 0.45f, 0.45f}});
      break;
    }
    default:
      return;
  }
  // The top right corner: the framed head sits in the middle of the free part, clear of it.
  ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) - 12.0f, 32.0f), ImGuiCond_Always, ImVec2(1.0f, 0.0f));
  ImGui::SetNextWindowSize(ImVec2(250.0f, 0.0f));
  ImGui::SetNextWindowBgAlpha(0.75f);
  ImGui::Begin("##legend", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                   ImGuiWindowFlags_NoInputs);
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextUnformatted(title.c_str());
  ImGui::PopTextWrapPos();
  for (const auto& [label, rgb] : entries) {
    ImGui::ColorButton(label.c_str(), ImVec4(rgb[0], rgb[1], rgb[2], 1.0f), ImGuiColorEditFlags_NoTooltip,
                       ImVec2(12.0f, 12.0f));
    ImGui::SameLine();
    ImGui::TextUnformatted(label.c_str());
  }
  ImGui::End();
}

void Studio::compute_medial() {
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

void Studio::advance_playback(double seconds) {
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

std::optional<glm::dvec2> Studio::to_screen(const glm::dvec3& p) const {
  double aspect = static_cast<double>(width_) / std::max(height_, 1);
  glm::dvec4 clip = settings_.camera.projection(aspect) * settings_.camera.view() * glm::dvec4(p, 1.0);
  if (clip.w <= 0.0) return std::nullopt;
  glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  return glm::dvec2((ndc.x + 1.0) / 2.0 * width_, (1.0 - ndc.y) / 2.0 * height_);
}

std::pair<glm::dvec3, glm::dvec3> Studio::mouse_ray(const ImVec2& mouse) const {
  double aspect = static_cast<double>(width_) / std::max(height_, 1);
  glm::dmat4 inverse = glm::inverse(settings_.camera.projection(aspect) * settings_.camera.view());
  double x = 2.0 * mouse.x / width_ - 1.0, y = 1.0 - 2.0 * mouse.y / height_;
  glm::dvec4 near_point = inverse * glm::dvec4(x, y, -1.0, 1.0), far_point = inverse * glm::dvec4(x, y, 1.0, 1.0);
  glm::dvec3 a = glm::dvec3(near_point) / near_point.w, b = glm::dvec3(far_point) / far_point.w;
  return {a, glm::normalize(b - a)};
}

// The rest mesh under the mouse.
std::optional<glm::dvec3> Studio::pick_surface(const ImVec2& mouse) const {
  auto [origin, direction] = mouse_ray(mouse);
  auto hit = session_->pipeline().bvh->ray_cast(origin, direction);
  if (!hit) return std::nullopt;
  return origin + hit->t * direction;
}

int Studio::pick_marker(const ImVec2& mouse) const {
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

// Framing happens in the part of the window that the Tools window leaves free (its right): the view is
// fitted to that part's aspect and moved so that what is framed sits in its middle, not under the panel.
void Studio::frame_point(const glm::dvec3& centre, double radius) {
  const double tools = tools_width + 16.0;
  const double free_aspect = std::max((width_ - tools) / std::max(height_, 1), 0.5);
  settings_.camera.frame(centre, radius, std::min(static_cast<double>(width_) / std::max(height_, 1), free_aspect));
  clear_of_the_tools();
}

void Studio::clear_of_the_tools() {
  const double tools = tools_width + 16.0;
  const double world_per_pixel =
      2.0 * settings_.camera.distance * std::tan(glm::radians(settings_.camera.fov_y) / 2.0) / std::max(height_, 1);
  const glm::dvec3 right = glm::transpose(glm::dmat3(settings_.camera.view()))[0];
  settings_.camera.target -= right * (world_per_pixel * tools / 2.0);
}

// The scene's camera, or a front view framing the mesh, clear of the Tools window.
void Studio::frame_mesh() {
  double aspect = static_cast<double>(width_) / std::max(height_, 1);
  const double tools = tools_width + 16.0;
  double free_aspect = (width_ - tools) / std::max(height_, 1);
  settings_.camera = scene_camera(session_->pipeline(), std::min(aspect, std::max(free_aspect, 0.5)));
  clear_of_the_tools();
}

void Studio::frame_selection() {
  if (selected_marker_ >= 0 && selected_marker_ < static_cast<int>(marker_positions().size())) {
    frame_point(marker_positions()[selected_marker_], session_->pipeline().mesh.bounding_diagonal() * 0.12);
    return;
  }
  frame_mesh();
}

void Studio::viewport_input() {
  ImGuiIO& io = ImGui::GetIO();
  bool ctrl = io.KeyCtrl, shift = io.KeyShift;
  if (!io.WantCaptureKeyboard) {
    if (ctrl && key_pressed(ImGuiKey_Z)) run({shift ? "redo" : "undo", "{}"});
    if (ctrl && key_pressed(ImGuiKey_Y)) run({"redo", "{}"});
    if (ctrl && ImGui::IsKeyPressed('S')) run({"save", "{}"});
    if (!ctrl && ImGui::IsKeyPressed('F')) frame_selection();
    if (!ctrl && (ImGui::IsKeyPressed('1') || ImGui::IsKeyPressed(key_keypad_1))) {
      settings_.camera.yaw = 0.0;
      settings_.camera.pitch = 0.0;
    }
    if (!ctrl && (ImGui::IsKeyPressed('3') || ImGui::IsKeyPressed(key_keypad_3))) {
      settings_.camera.yaw = 90.0;
      settings_.camera.pitch = 0.0;
    }
    if (key_pressed(ImGuiKey_Space)) run({"play", playing_ ? R"({"playing": false})" : "{}"});
    if (key_pressed(ImGuiKey_Escape)) {
      if (!landmarks_to_click_.empty()) message("template placement cancelled");
      if (!drawing_boundary_.empty()) message("stopped drawing boundary '" + drawing_boundary_ + "'");
      landmarks_to_click_.clear();
      landmark_points_.clear();
      drawing_boundary_.clear();
      adding_markers_ = guided_ = painting_ = false;
    }
    if (key_pressed(ImGuiKey_Enter) && !drawing_boundary_.empty()) {
      message("boundary '" + drawing_boundary_ + "' done");
      drawing_boundary_.clear();
    }
    if (key_pressed(ImGuiKey_Backspace) && !landmark_points_.empty()) {
      landmark_points_.pop_back();
      landmarks_to_click_.insert(landmarks_to_click_.begin(), pending_landmarks_.at(landmark_points_.size()));
    }
    if (key_pressed(ImGuiKey_Delete) && selected_marker_ >= 0 &&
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
  if (!stroke_.empty() || (painting_ && ImGui::IsMouseDown(ImGuiMouseButton_Left) && !alt && editing)) {
    // A brush stroke: vertices gathered while the button is held, one paint_region step at release.
    if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
      if (stroke_.empty()) stroke_removes_ = shift;
      if (hover_point_) {
        for (int v : session_->vertices_near(*hover_point_, brush_radius_)) stroke_.push_back(v);
        std::sort(stroke_.begin(), stroke_.end());
        stroke_.erase(std::unique(stroke_.begin(), stroke_.end()), stroke_.end());
      }
    } else {
      std::vector<int> stroke = std::exchange(stroke_, {});
      if (!stroke.empty()) run(session_->region_stroke(stroke, stroke_removes_));
    }
    return;
  }
  if (!ImGui::IsMouseClicked(ImGuiMouseButton_Left) || alt) return;
  if (!editing) {
    message("the take is shown: markers are edited on the rest pose (Animation: untick \"show take\")");
    return;
  }
  if (!landmarks_to_click_.empty()) {
    if (!hover_point_) return;
    landmark_points_.push_back(*hover_point_);
    landmarks_to_click_.erase(landmarks_to_click_.begin());
    if (landmarks_to_click_.empty()) {
      json points = json::array();
      for (const auto& p : landmark_points_) points.push_back({p.x, p.y, p.z});
      json arguments = {{"landmarks", points}};
      if (!template_path_.empty()) arguments["template"] = template_path_;
      landmark_points_.clear();
      run({"place_template", arguments.dump()});
      selected_marker_ = -1;
    }
    return;
  }
  if (active_panel_ == surface_panel && (dragging_handle_ = pick_edge_handle(mouse)) >= 0) return;
  if (!drawing_boundary_.empty() && hovered_marker_ >= 0) {
    const Scene& scene = session_->scene();
    auto boundary = std::find_if(scene.boundaries.begin(), scene.boundaries.end(),
                                 [&](const BoundarySpec& b) { return b.name == drawing_boundary_; });
    if (boundary == scene.boundaries.end()) {
      drawing_boundary_.clear();
      return;
    }
    const std::string& marker = scene.markers[hovered_marker_].name;
    if (!boundary->markers.empty() && boundary->markers.front() == marker && boundary->markers.size() >= 3) {
      // A click on the first marker closes the loop.
      message("boundary '" + drawing_boundary_ + "' closed");
      drawing_boundary_.clear();
      return;
    }
    run({"insert_boundary_marker", json({{"boundary", drawing_boundary_}, {"marker", marker}}).dump()});
    return;
  }
  if (hovered_marker_ >= 0) {
    selected_marker_ = hovered_marker_;
    dragging_marker_ = hovered_marker_;
    return;
  }
  if (adding_markers_ && hover_point_) add_marker_at(*hover_point_);
}

// The selected edge's inner control point at `end`, on the rest surface, if both ends are markers.
std::optional<glm::dvec3> Studio::edge_handle(int end) const {
  if (!session_->has_surface() || selected_edge_ < 0) return std::nullopt;
  const ControlSurface& surface = session_->pipeline().surface->surface;
  if (selected_edge_ >= static_cast<int>(surface.mesh().edges.size())) return std::nullopt;
  const auto& edge = surface.mesh().edges[selected_edge_];
  if (edge[0] >= surface.mesh().marker_count || edge[1] >= surface.mesh().marker_count) return std::nullopt;
  return surface.edge_point(selected_edge_, end);
}

int Studio::pick_edge_handle(const ImVec2& mouse) const {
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
void Studio::drag_edge_handle(const ImVec2& mouse) {
  if (!edge_handle(dragging_handle_)) return;
  const SceneSurface& scene_surface = *session_->pipeline().surface;
  const ControlSurface& surface = scene_surface.surface;
  auto frame = surface.offset_frame(selected_edge_, dragging_handle_);
  if (!frame) return;
  auto [origin, direction] = mouse_ray(mouse);
  double facing = glm::dot(direction, frame->normal);
  if (std::abs(facing) < 1e-9) return;
  glm::dvec3 hit = origin + (glm::dot(frame->origin - origin, frame->normal) / facing) * direction;
  EdgeOffset current =
      scene_surface.offsets.empty() ? EdgeOffset{} : scene_surface.offsets[selected_edge_][dragging_handle_];
  EdgeOffset offset = surface.offset_towards(selected_edge_, dragging_handle_, hit, current);
  const auto& edge = surface.mesh().edges[selected_edge_];
  // The committed offset is the drag's origin: previews replace each other.
  preview({"set_edge_offset", json({{"from", session_->scene().markers[edge[dragging_handle_]].name},
                                    {"to", session_->scene().markers[edge[1 - dragging_handle_]].name},
                                    {"along", std::clamp(offset.along, -0.5, 0.5)},
                                    {"across", std::clamp(offset.across, -0.5, 0.5)}})
                                  .dump()});
}

void Studio::add_marker_at(const glm::dvec3& p) {
  std::string base = new_marker_name_;
  if (guided_) {
    std::vector<std::string> next = unplaced_template_names();
    if (next.empty()) {
      guided_ = false;
      message("every marker of the template is placed");
      return;
    }
    base = next.front();
  }
  std::string name = base;
  while (session_->scene().marker_index(name) >= 0) name = fmt::format("{}_{}", base, marker_counter_++);
  json arguments = {{"name", name}, {"position", {p.x, p.y, p.z}}};
  if (mirror_mode_) {
    // The partner across the mesh's own symmetry plane.
    const SymmetryPlane& plane = session_->symmetry_plane();
    std::string partner = partner_name(name);
    if (!name.ends_with("_L") && !name.ends_with("_R")) {
      arguments["name"] = name + "_L";
      partner = name + "_R";
    }
    // The performer's left is the plane normal's side: a click on the other side names the _R marker.
    std::string clicked = arguments["name"].get<std::string>();
    if (glm::dot(p - plane.point, plane.normal) < 0.0 && clicked.ends_with("_L")) {
      arguments["name"] = partner;
      partner = clicked;
    }
    glm::dvec3 point = plane.point, normal = plane.normal;
    arguments["mirror"] = {
        {"name", partner}, {"point", {point.x, point.y, point.z}}, {"normal", {normal.x, normal.y, normal.z}}};
  }
  run({"add_marker", arguments.dump()});
  selected_marker_ = static_cast<int>(session_->scene().markers.size()) - (arguments.contains("mirror") ? 2 : 1);
}

std::vector<std::string> Studio::unplaced_template_names() const {
  std::vector<std::string> names;
  for (const auto& name : guided_names_)
    if (session_->scene().marker_index(name) < 0) names.push_back(name);
  return names;
}

void Studio::draw_viewport() {
  refresh_gpu_scene();  // a panel may have bound the scene since the frame began
  if (!gpu_) return;
  auto start = std::chrono::steady_clock::now();
  bool bound = session_->has_binding();
  if (bound) {
    std::vector<glm::dvec3> markers =
        show_take_ ? session_->frame_markers() : session_->pipeline().topology.markers.positions;
    // BIDS in the vertex shader (its S' also places the overlays); the shell too, from its weights; RBF
    // (or either without the GPU deformer) on the CPU, uploaded per frame. The shell's weights (the
    // deformer's, or the strain field's) give the skin strain whatever places the vertices. A deformer
    // still being made after an edit leaves BIDS on screen meanwhile.
    const DeformerKind kind = session_->scene().deformer.kind;
    deformer_status_.clear();
    MeshDeformer* ready = nullptr;
    if (show_take_) {
      auto deformer = session_->ready_deformer();
      if (!deformer) {
        message(deformer.error().message, true);
        show_take_ = false;
      } else if (!*deformer) {
        deformer_status_ = fmt::format("making the {} deformer (BIDS meanwhile)", to_string(kind));
      } else {
        ready = *deformer;
        if (texture_derivatives_.size() != session_->pipeline().mesh.positions.size())
          texture_derivatives_ = vertex_texture_derivatives(wrinkle_mesh(session_->pipeline()));
        if (shell_generation_ != session_->deformer_generation() ||
            gpu_->deformer->has_shell() != (session_->strain_field() != nullptr)) {
          if (session_->strain_field()) {
            gpu_->deformer->attach_shell(*session_->strain_field(), texture_derivatives_);
          } else {
            gpu_->deformer->detach_shell();
            if (shell_generation_ != session_->deformer_generation()) message(session_->strain_warning());
          }
          if (const PieceMotions* pieces = piece_motions(*ready))
            gpu_->deformer->attach_pieces(*pieces);
          else
            gpu_->deformer->detach_pieces();
          if (const ExampleShapes* examples = example_shapes(*ready))
            gpu_->deformer->attach_examples(*examples);
          else
            gpu_->deformer->detach_examples();
          shell_generation_ = session_->deformer_generation();
        }
      }
    }
    gpu_->deformer->deform(markers);
    if (ready && !(use_gpu_ && kind == DeformerKind::bids)) {
      if (use_gpu_ && kind == DeformerKind::shell)
        gpu_->deformer->deform_shell(markers);
      else
        gpu_->deformer->upload_deformed(*ready, markers, texture_derivatives_);
    }
    // The example shapes' weights of this frame, for the Animation panel.
    shown_examples_.reset();
    if (ready && example_shapes(*ready)) {
      const bool on_gpu = use_gpu_ && kind != DeformerKind::rbf && gpu_->deformer->has_examples();
      shown_examples_ = on_gpu ? gpu_->deformer->example_frame() : *example_frame(*ready);
      // The names and the ridge and gates in use, once per deformer.
      if (example_choice_generation_ != session_->deformer_generation()) {
        shown_example_names_ = example_shapes(*ready)->names();
        shown_example_choice_ = example_shapes(*ready)->report();
        shown_example_choice_->examples.clear();
        example_choice_generation_ = session_->deformer_generation();
      }
    }
  }
  settings_.shading = shading_ == 0   ? Shading::skin
                      : shading_ == 1 ? Shading::flat
                      : shading_ == 2 ? Shading::normals
                      : shading_ == 3 ? Shading::colours
                      : shading_ == 4 ? Shading::compression
                                      : Shading::colours;
  // Binding colours and strain need a binding.
  if ((shading_ == 3 || shading_ == 4) && !bound) settings_.shading = Shading::skin;
  settings_.overlays.markers = false;
  RenderSettings drawn = settings_;
  if (!bound) drawn.overlays = {};
  gpu_timer_.begin();  // after the CPU's part: the GPU would idle waiting for it
  gpu_->renderer->draw(drawn);
  const auto& markers = marker_positions();
  if (show_boundaries_ && markers.size() == session_->scene().markers.size()) draw_boundaries(markers);
  if (show_region_ && !session_->scene().region.empty()) {
    const std::vector<bool>& in = session_->region();
    std::vector<glm::dvec3> points;
    const auto& positions = session_->pipeline().mesh.positions;
    for (size_t v = 0; v < positions.size(); v += 1)
      if (in[v]) points.push_back(positions[v]);
    gpu_->renderer->draw_points(points, {0.3f, 0.9f, 0.5f, 0.5f}, 2.0f);
  }
  if (!stroke_.empty()) {
    std::vector<glm::dvec3> points;
    for (int v : stroke_) points.push_back(session_->pipeline().mesh.positions[v]);
    gpu_->renderer->draw_points(
        points, stroke_removes_ ? glm::vec4(1.0f, 0.3f, 0.3f, 0.8f) : glm::vec4(0.3f, 1.0f, 0.5f, 0.8f), 3.0f);
  }
  if (!landmark_points_.empty())
    gpu_->renderer->draw_points(landmark_points_, {0.2f, 0.8f, 1.0f, 1.0f}, settings_.marker_size + 3.0f);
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
    std::vector<glm::dvec3> points = surface.edge_curve(selected_edge_, 16), curve;
    for (size_t k = 0; k + 1 < points.size(); ++k) {
      curve.push_back(points[k]);
      curve.push_back(points[k + 1]);
    }
    gpu_->renderer->draw_lines(curve, {1.0f, 1.0f, 0.2f, 1.0f});
    glm::dvec3 p1 = surface.edge_point(selected_edge_, 0), p2 = surface.edge_point(selected_edge_, 1);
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
    if (markers.size() == session_->scene().markers.size()) draw_offending_markers(markers);
  }
  if (show_performer_ && show_take_ && session_->animation()) performer_markers();
  if (hover_point_ && !show_take_) {
    std::vector<glm::dvec3> hover{*hover_point_};
    gpu_->renderer->draw_points(hover, {1.0f, 1.0f, 1.0f, 0.8f}, 5.0f);
  }
  gpu_timer_.end();
  // A software renderer (llvmpipe) draws on these CPUs, later, when flushed: time it with the rest.
  if (context_.software()) context_.finish();
  cpu_ms_ =
      0.9 * cpu_ms_ + 0.1 * std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The scene's boundaries (also those still being drawn), in their kinds' colours; the boundary or
// the markers the topology's error names are red.
void Studio::draw_boundaries(const std::vector<glm::dvec3>& markers) {
  const Scene& scene = session_->scene();
  std::string error = session_->stage_error() ? session_->stage_error()->message : "";
  for (const auto& boundary : scene.boundaries) {
    std::vector<glm::dvec3> segments;
    size_t n = boundary.markers.size();
    bool open = boundary.kind == BoundaryKind::midline || boundary.name == drawing_boundary_ || n < 3;
    for (size_t k = 0; k + (open ? 1 : 0) < n && n > 1; ++k) {
      int a = scene.marker_index(boundary.markers[k]), b = scene.marker_index(boundary.markers[(k + 1) % n]);
      if (a < 0 || b < 0) continue;
      segments.push_back(markers[a]);
      segments.push_back(markers[b]);
    }
    bool named = mentions(error, "'" + boundary.name + "'");
    glm::vec4 colour = named                                  ? glm::vec4(1.0f, 0.1f, 0.1f, 1.0f)
                       : boundary.name == drawing_boundary_   ? glm::vec4(1.0f, 1.0f, 0.3f, 1.0f)
                       : boundary.kind == BoundaryKind::mask  ? glm::vec4(1.0f, 0.55f, 0.1f, 1.0f)
                       : boundary.kind == BoundaryKind::mouth ? glm::vec4(1.0f, 0.25f, 0.3f, 1.0f)
                       : boundary.kind == BoundaryKind::eye   ? glm::vec4(0.3f, 0.8f, 1.0f, 1.0f)
                                                              : glm::vec4(0.8f, 0.8f, 0.8f, 1.0f);
    gpu_->renderer->draw_lines(segments, colour);
  }
}

// The markers that the topology's error names, red over their usual colour.
void Studio::draw_offending_markers(const std::vector<glm::dvec3>& markers) {
  const Scene& scene = session_->scene();
  std::string error = session_->stage_error() ? session_->stage_error()->message : "";
  std::vector<glm::dvec3> offending;
  for (size_t m = 0; m < scene.markers.size() && !error.empty(); ++m)
    if (mentions(error, scene.markers[m].name)) offending.push_back(markers[m]);
  gpu_->renderer->draw_points(offending, {1.0f, 0.1f, 0.1f, 1.0f}, settings_.marker_size + 6.0f);
}

// Beside the markers that the topology's error names: the error, so that a bad layout is seen where
// it is.
void Studio::layout_problems() {
  if (!session_->stage_error() || show_take_) return;
  const std::string& error = session_->stage_error()->message;
  const auto& positions = marker_positions();
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  for (size_t m = 0; m < positions.size() && m < session_->scene().markers.size(); ++m) {
    if (!mentions(error, session_->scene().markers[m].name)) continue;
    auto pixel = to_screen(positions[m]);
    if (!pixel) continue;
    // The reason, without the scene file's name in front, on a dark box.
    std::string reason = ascii_text(stage_reason());
    ImVec2 at(static_cast<float>(pixel->x) + 12, static_cast<float>(pixel->y) + 6);
    ImVec2 size = ImGui::CalcTextSize(reason.c_str(), nullptr, false, 360.0f);
    if (at.x + size.x + 8 > static_cast<float>(width_)) at.x = static_cast<float>(pixel->x) - 12 - size.x;
    draw->AddRectFilled(ImVec2(at.x - 4, at.y - 3), ImVec2(at.x + size.x + 4, at.y + size.y + 3),
                        IM_COL32(20, 20, 24, 220), 3.0f);
    draw->AddText(ImGui::GetFont(), ImGui::GetFontSize(), at, IM_COL32(255, 110, 110, 255), reason.c_str(), nullptr,
                  360.0f);
    break;  // the message once, beside the first marker it names
  }
}

// The performer's markers at the current frame, on the model: mapped by the similarity that best maps the
// performer's first frame onto the markers they drive, so that they are drawn at the model's scale where
// they drive it. What drives the retargeted markers, in the performer's shape.
void Studio::performer_markers() {
  const SceneAnimation& animation = *session_->animation();
  const auto& frames = animation.performer.frames;
  int frame = std::clamp(session_->frame(), 0, static_cast<int>(frames.size()) - 1);
  if (frames.empty() || marker_positions().empty()) return;
  const SimilarityTransform to_model = performer_to_model(animation);
  std::vector<glm::dvec3> points;
  for (const auto& p : frames[frame])
    if (is_measured(p)) points.push_back(to_model.apply(p));
  gpu_->renderer->draw_points(points, {1.0f, 0.55f, 0.2f, 1.0f}, settings_.marker_size);
}

void Studio::marker_names() {
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  const auto& positions = marker_positions();
  for (size_t m = 0; m < positions.size() && m < session_->scene().markers.size(); ++m) {
    auto pixel = to_screen(positions[m]);
    if (!pixel) continue;
    ImVec2 at(static_cast<float>(pixel->x) + 7, static_cast<float>(pixel->y) - 7);
    const char* name = session_->scene().markers[m].name.c_str();
    draw->AddText(ImVec2(at.x + 1, at.y + 1), IM_COL32(0, 0, 0, 200), name);
    draw->AddText(at,
                  static_cast<int>(m) == selected_marker_ ? IM_COL32(255, 255, 255, 255) : IM_COL32(190, 255, 200, 255),
                  name);
  }
}

}  // namespace facewarp
