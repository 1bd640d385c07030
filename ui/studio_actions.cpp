// The studio's own actions, one table: what scripts and tests call to change the view, select,
// play and take screenshots (documented in docs/studio.md beside the scene commands).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/command_arguments.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

// The studio's own actions, for scripts (the session runs scene commands and its own actions).
const std::vector<PanelEntry>& studio_panels() {
  static const std::vector<PanelEntry> panels = {
      {"Setup", &Studio::setup_tab},           {"Markers", &Studio::markers_tab},
      {"Boundaries", &Studio::boundaries_tab}, {"Topology", &Studio::topology_tab},
      {"Surface", &Studio::surface_tab},       {"Binding", &Studio::binding_tab},
      {"Pieces", &Studio::pieces_tab},         {"Animation", &Studio::animation_tab},
  };
  return panels;
}

const std::vector<StudioAction>& studio_actions() {
  static const std::vector<StudioAction> actions = {
      {{"show_panel",
        R"({"name": "Setup" or "Markers" or "Boundaries" or "Topology" or "Surface" or "Binding" or "Pieces" or "Animation"})",
        "brings a panel to the front"},
       &Studio::show_panel_action},
      {{"select_marker", R"({"name": string})", "selects a marker"}, &Studio::select_marker_action},
      {{"select_edge", R"({"from": string, "to": string})", "selects the control edge between two markers"},
       &Studio::select_edge_action},
      {{"set_view",
        R"({"shading": "skin" or "flat" or "normals" or "binding" or "compression" or "pieces", "wrinkles", "markers", "names", "boundaries", "polyhedron", "patches", "edge_points", "singular", "wireframe", "medial", "performer", "region": bool, "yaw", "pitch": number} (any of them))",
        "view settings"},
       &Studio::set_view_action},
      {{"frame_vertex", R"({"vertex": int})", "frames a mesh vertex"}, &Studio::frame_vertex_action},
      {{"play", R"({"playing": bool, "gpu": bool}?)",
        "shows the take and plays (or pauses) it (an unbound scene is bound first)"},
       &Studio::play_action},
      {{"screenshot", R"({"path": string})", "writes the window as PNG after the next frame"},
       &Studio::screenshot_action},
      {{"draw_boundary", R"({"name": string}?)",
        "clicks on markers now append to that boundary (no name: drawing stops)"},
       &Studio::draw_boundary_action},
      {{"place_landmarks", R"({"template": path?}?)",
        "starts template placement: the landmarks to click are prompted one by one (Esc cancels)"},
       &Studio::place_landmarks_action},
      {{"listen", R"({"url": "osc.udp://:PORT"})",
        "drives the scene from a live OSC stream; its frames show the deformed face as they come"},
       &Studio::listen_action},
      {{"stop_listening", "", "stops listening to the live stream (a recording in progress is written first)"},
       &Studio::stop_listening_action},
      {{"record_live", R"({"path": string})",
        "records every frame of the live stream that arrives from now, drawn or not, as a take (.trc, .c3d or .csv)"},
       &Studio::record_live_action},
      {{"stop_recording", "", "stops the recording and writes the take"}, &Studio::stop_recording_action},
      {{"take_neutral", "", "the next live frame becomes the neutral (retargeting's and stabilisation's)"},
       &Studio::take_neutral_action},
      {{"wait_live", R"({"frame": int, "seconds": number?})",
        "scripts: draws frames until the live frame of that number (or a later one) is shown, failing after `seconds` "
        "(default 30)"},
       &Studio::wait_live_action},
      {{"paint", R"({"enabled": bool, "radius": number?})",
        "the region brush: a left drag adds vertices within the radius, Shift + drag removes them"},
       &Studio::paint_action},
  };
  return actions;
}

Expected<std::string> Studio::action(const Command& command) {
  for (const auto& entry : studio_actions())
    if (entry.info.name == command.name)
      return run_with_arguments(command, [&](const CommandArguments& a) {
        a.check_keys(entry.info.arguments);
        return (this->*entry.run)(a);
      });
  return Error{fmt::format("unknown command '{}'", command.name)};
}

Expected<std::string> Studio::show_panel_action(const CommandArguments& a) {
  std::string name = a.text("name");
  const auto& panels = studio_panels();
  for (size_t p = 0; p < panels.size(); ++p)
    if (name == panels[p].name) {
      requested_panel_ = static_cast<int>(p);
      return "panel " + name;
    }
  a.fail("unknown panel '" + name + "'");
}

Expected<std::string> Studio::select_marker_action(const CommandArguments& a) {
  int index = session_->scene().marker_index(a.text("name"));
  if (index < 0) a.fail("no marker named '" + a.text("name") + "'");
  selected_marker_ = index;
  return "selected " + a.text("name");
}

Expected<std::string> Studio::select_edge_action(const CommandArguments& a) {
  if (!session_->has_surface()) a.fail("the control surface is not built");
  int from = session_->scene().marker_index(a.text("from")), to = session_->scene().marker_index(a.text("to"));
  const auto& edges = session_->pipeline().surface->surface.mesh().edges;
  for (size_t e = 0; e < edges.size(); ++e)
    if ((edges[e][0] == from && edges[e][1] == to) || (edges[e][0] == to && edges[e][1] == from)) {
      selected_edge_ = static_cast<int>(e);
      return fmt::format("selected edge {}", e);
    }
  a.fail("no control edge between '" + a.text("from") + "' and '" + a.text("to") + "'");
}

Expected<std::string> Studio::set_view_action(const CommandArguments& a) {
  if (a.has("shading")) {
    std::string shading = a.text("shading");
    auto found = std::find(std::begin(shading_names), std::end(shading_names), shading);
    if (found == std::end(shading_names)) a.fail("unknown shading '" + shading + "'");
    shading_ = static_cast<int>(found - std::begin(shading_names));
  }
  auto flag = [&](const char* key, bool& value) { value = a.flag_or(key, value); };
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
  flag("region", show_region_);
  settings_.camera.yaw = a.number_or("yaw", settings_.camera.yaw);
  settings_.camera.pitch = a.number_or("pitch", settings_.camera.pitch);
  if (show_medial_) compute_medial();
  apply_shading_colours();
  return std::string("view set");
}

Expected<std::string> Studio::frame_vertex_action(const CommandArguments& a) {
  int v = a.integer("vertex");
  if (v < 0 || v >= static_cast<int>(session_->pipeline().mesh.positions.size()))
    a.fail(fmt::format("vertex {} is outside the mesh", v));
  frame_point(session_->pipeline().mesh.positions[v], session_->pipeline().mesh.bounding_diagonal() * 0.08);
  return fmt::format("framed vertex {}", v);
}

Expected<std::string> Studio::play_action(const CommandArguments& a) {
  if (auto loaded = session_->load_animation(); !loaded) return loaded.error();
  show_take_ = true;
  playing_ = a.flag_or("playing", true);
  use_gpu_ = a.flag_or("gpu", use_gpu_);
  return std::string(playing_ ? "playing" : "paused");
}

Expected<std::string> Studio::screenshot_action(const CommandArguments& a) {
  pending_screenshots_.push_back(a.text("path"));
  return "screenshot " + a.text("path");
}

Expected<std::string> Studio::draw_boundary_action(const CommandArguments& a) {
  std::string name = a.text_or("name", "");
  if (name.empty()) {
    drawing_boundary_.clear();
    return std::string("drawing stopped");
  }
  const auto& boundaries = session_->scene().boundaries;
  if (std::none_of(boundaries.begin(), boundaries.end(), [&](const BoundarySpec& b) { return b.name == name; }))
    a.fail("no boundary named '" + name + "'");
  drawing_boundary_ = name;
  requested_panel_ = boundaries_panel;
  return "drawing boundary " + name + ": click markers in order, Enter or a click on the first marker ends it";
}

Expected<std::string> Studio::place_landmarks_action(const CommandArguments& a) {
  template_path_ = a.text_or("template", template_path_);
  const Expected<Scene>& chosen = chosen_template();
  if (!chosen) return chosen.error();
  reset_tool_modes();
  pending_landmarks_ = landmarks_to_click_ = template_landmarks(*chosen);
  if (landmarks_to_click_.size() < 4) {
    landmarks_to_click_.clear();
    a.fail("the template has too few landmark markers");
  }
  frame_mesh();
  return fmt::format("click {} landmarks, first {}", landmarks_to_click_.size(), landmarks_to_click_.front());
}

Expected<std::string> Studio::paint_action(const CommandArguments& a) {
  painting_ = a.flag("enabled");
  if (a.has("radius")) {
    if (a.number("radius") <= 0.0) a.fail("\"radius\" must be positive");
    brush_radius_ = static_cast<float>(a.number("radius"));
  }
  if (painting_) show_region_ = true;
  return std::string(painting_ ? "painting the region" : "painting stopped");
}

Expected<std::string> Studio::listen_action(const CommandArguments& a) {
  return session_->listen(a.text("url"));
}

Expected<std::string> Studio::stop_listening_action(const CommandArguments&) {
  live_latencies_.clear();
  return session_->stop_listening();
}

Expected<std::string> Studio::record_live_action(const CommandArguments& a) {
  return session_->start_live_recording(a.text("path"));
}

Expected<std::string> Studio::stop_recording_action(const CommandArguments&) {
  return session_->stop_live_recording();
}

Expected<std::string> Studio::take_neutral_action(const CommandArguments&) {
  if (!session_->listening()) return Error{"take_neutral: not listening to a live stream (listen first)"};
  session_->take_live_neutral();
  return std::string("the next live frame becomes the neutral");
}

Expected<std::string> Studio::wait_live_action(const CommandArguments& a) {
  if (!session_->listening()) return Error{"wait_live: not listening to a live stream (listen first)"};
  const double seconds = a.has("seconds") ? a.number("seconds") : 30.0;
  if (!(seconds > 0.0)) a.fail("seconds must be positive");
  live_wait_ = std::pair{static_cast<int>(a.integer("frame")), seconds};
  return fmt::format("waiting for live frame {}", live_wait_->first);
}

}  // namespace facewarp
