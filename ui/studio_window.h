// The studio's window: the state its panels share and the functions that draw them. Each panel is one
// file (ui/panel_*.cpp) that reads the session and changes the scene only through commands; the
// viewport (ui/viewport.cpp) has the camera, picking and overlays; the menus, popups and status bar are
// in ui/menus.cpp; the studio's own actions (views, selection, playback, screenshots) are one table in
// ui/studio_actions.cpp, documented with the scene commands (docs/studio.md).
#pragma once

#include <imgui.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "app/studio_session.h"
#include "geometry/example_shapes.h"
#include "gpu/gpu_timer.h"
#include "scene_gpu/gpu_scene.h"

namespace facewarp {

class Studio;

// A tab of the Tools window: its name (for show_panel and the probe) and what draws it.
struct PanelEntry {
  const char* name;
  void (Studio::*draw)();
};
const std::vector<PanelEntry>& studio_panels();
// The panels' places in studio_panels().
enum PanelIndex {
  setup_panel,
  markers_panel,
  boundaries_panel,
  topology_panel,
  surface_panel,
  binding_panel,
  pieces_panel,
  animation_panel
};

// The studio's actions (not undoable, not part of the scene): name, arguments and effect as in the
// documentation, and what runs them.
struct StudioAction {
  CommandInfo info;
  Expected<std::string> (Studio::*run)(const CommandArguments& arguments);
};
const std::vector<StudioAction>& studio_actions();

extern const char* const shading_names[6];
// The Tools window's width, pixels (the viewport frames the mesh to its right).
inline constexpr float tools_width = 580.0f;

// Text for the studio's font, which has ASCII glyphs only: dashes, arrows, ×, ° and the like spelt
// in ASCII; anything else outside ASCII becomes '?'.
std::string ascii_text(const std::string& text);

// Whether `text` (an error) names `name` as a whole word: not inside a longer marker name.
bool mentions(const std::string& text, const std::string& name);

std::vector<std::string> read_recent_files();
void remember_recent_file(const std::filesystem::path& path);

class Studio {
 public:
  Studio(std::unique_ptr<StudioSession> session, GlContext& context, int width, int height);
  ~Studio();

  // One frame of the user interface: input already given to ImGui, panels built, viewport and
  // panels drawn into the bound framebuffer (width × height pixels).
  void frame(int width, int height, double seconds);
  // The frame just drawn is on screen (after the buffers were swapped, or read back headless): a live
  // frame in it has reached the screen.
  void presented();
  // A script's wait_live: the live frame number to wait for and for how long at most (taken once).
  std::optional<std::pair<int, double>> take_live_wait() { return std::exchange(live_wait_, std::nullopt); }

  // One of the studio's own actions (studio_actions()), for scripts and the panels.
  Expected<std::string> action(const Command& command);
  // Screenshots asked for by the last script, written after the next frame.
  std::vector<std::filesystem::path> take_pending_screenshots() { return std::exchange(pending_screenshots_, {}); }
  StudioSession& session() { return *session_; }
  // Waits for a bind running on its own thread and says how it went (scripts, before their next command).
  void finish_binding();
  bool quit_requested() const { return quit_; }
  // Where markers and buttons are on screen, for tests that drive the studio with real input.
  nlohmann::json probe() const;

  // --- panels (one file each) -----------------------------------------------------------------
  void setup_tab();
  void markers_tab();
  void boundaries_tab();
  void topology_tab();
  void surface_tab();
  void binding_tab();
  void pieces_tab();
  void animation_tab();
  void live_section();

  // --- actions (ui/studio_actions.cpp) --------------------------------------------------------
  Expected<std::string> show_panel_action(const CommandArguments& a);
  Expected<std::string> select_marker_action(const CommandArguments& a);
  Expected<std::string> select_edge_action(const CommandArguments& a);
  Expected<std::string> set_view_action(const CommandArguments& a);
  Expected<std::string> frame_vertex_action(const CommandArguments& a);
  Expected<std::string> play_action(const CommandArguments& a);
  Expected<std::string> screenshot_action(const CommandArguments& a);
  Expected<std::string> draw_boundary_action(const CommandArguments& a);
  Expected<std::string> place_landmarks_action(const CommandArguments& a);
  Expected<std::string> paint_action(const CommandArguments& a);
  Expected<std::string> listen_action(const CommandArguments& a);
  Expected<std::string> stop_listening_action(const CommandArguments& a);
  Expected<std::string> take_neutral_action(const CommandArguments& a);
  Expected<std::string> record_live_action(const CommandArguments& a);
  Expected<std::string> stop_recording_action(const CommandArguments& a);
  std::string live_record_path_ = "live_take.trc";
  Expected<std::string> wait_live_action(const CommandArguments& a);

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
       show_medial_ = false, show_performer_ = true, show_region_ = false;
  std::vector<glm::dvec3> medial_points_, medial_crossings_;
  std::string medial_key_;
  int selected_marker_ = -1, hovered_marker_ = -1, selected_edge_ = -1, dragging_marker_ = -1, dragging_handle_ = -1;
  int active_panel_ = 0, requested_panel_ = -1;
  bool adding_markers_ = false, mirror_mode_ = false, guided_ = false;
  std::string marker_filter_, new_marker_name_ = "marker", rename_buffer_, renaming_;
  int marker_counter_ = 1;
  std::string drawing_boundary_;   // the boundary that clicks on markers extend; empty: none
  std::string new_boundary_name_;  // the next new boundary's name; empty: its kind
  // Template placement: the landmarks still to click, the points clicked so far.
  std::vector<std::string> landmarks_to_click_, pending_landmarks_;
  std::vector<glm::dvec3> landmark_points_;
  // Guided placement: the names of a template's markers, placed one by one in this order.
  std::vector<std::string> guided_names_;
  std::string template_path_, template_scene_path_;
  std::optional<Expected<Scene>> template_scene_;  // the template that template_path_ names
  // Region painting: a brush that adds (or, with Shift, removes) vertices within its radius.
  bool painting_ = false;
  float brush_radius_ = 0.0f;  // scene units; 0: 3 % of the mesh's size, set on the next frame
  std::vector<int> stroke_;    // vertices of the stroke in progress
  bool stroke_removes_ = false;
  std::string take_path_;
  // The mapping editor: its filters, the take marker picked (row index; -1: none), the table file to save.
  std::string take_filter_, scene_filter_, table_path_;
  int selected_take_ = -1;
  int status_filter_ = 0;  // Binding list: 0 singular and outside, 1 singular, 2 outside
  std::optional<glm::dvec3> hover_point_;
  bool show_take_ = false, playing_ = false, loop_ = true, use_gpu_ = true;
  // Live: the address typed, when the frame being drawn arrived (none: no new live frame in it), and the
  // latency of the last frames shown (arrival to the frame on screen), seconds.
  std::string live_url_ = "osc.udp://:9000";
  std::optional<std::chrono::steady_clock::time_point> live_arrival_;
  std::deque<double> live_latencies_;
  std::string live_problem_shown_;
  std::optional<std::pair<int, double>> live_wait_;
  // The example shapes' coefficients of the frame drawn last (none without examples), for the Animation panel.
  std::optional<ExampleFrame> shown_examples_;
  std::vector<std::string> shown_example_names_;
  std::optional<ExampleShapeReport> shown_example_choice_;  // its ridge and gates (no per-example rows)
  unsigned long example_choice_generation_ = ~0ul;          // the session's deformer they were taken from
  std::string example_advice_;                              // why this frame's examples are not applied
  // Example settings being edited (the Animation panel): each fixed, or chosen by leave-one-out.
  ExamplesSpec example_settings_for_;  // the scene's, when the edits were last taken from it
  bool fix_ridge_ = false, fix_gate_ = false, fix_inside_gate_ = false;
  double ridge_edit_ = 0.0;
  float gate_edit_[2] = {0.85f, 0.95f}, inside_gate_edit_[2] = {0.85f, 0.95f};
  float speed_ = 1.0f;
  double play_clock_ = 0.0, autosave_clock_ = 0.0;
  // The viewport's CPU time per frame (deformation, uploads, commands; with a software renderer, the
  // drawing too), smoothed, and its GPU time, read frames later.
  double cpu_ms_ = 0.0;
  // For deformers that run on the CPU: the mesh's texture derivatives and the frame's strain and axes.
  std::vector<std::array<glm::dvec3, 2>> texture_derivatives_;
  unsigned long shell_generation_ = ~0ul;  // the session's deformer the GPU shell was attached from
  std::string deformer_status_;            // while the scene's deformer is being made
  GpuTimer gpu_timer_;
  bool show_history_ = false, recovery_offered_ = false, quit_ = false;
  std::string popup_, path_buffer_;
  unsigned long units_prompt_revision_ = 0;
  double units_prompt_height_ = 25.0;  // the Units prompt's head height, cm
  std::string wrinkle_path_, wrinkle_info_;
  std::string
      examples_path_;  // the Animation tab's example shapes field  // the Animation tab's model field; the loaded model
  std::string wrinkle_key_;  // what wrinkle_textures_ were loaded from
  std::shared_ptr<const WrinkleTextures> wrinkle_textures_;
  std::string message_;
  bool message_is_error_ = false;
  std::vector<std::filesystem::path> pending_screenshots_;
  std::map<std::string, ImVec2> buttons_;
  std::thread binding_thread_;
  std::atomic<bool> binding_done_{false};
  size_t seen_steps_ = 0, seen_position_ = 0;  // the stack's history when tool modes were last checked
  unsigned long frames_drawn_ = 0;             // for the probe: tests hold input until frames later

  // ui/studio.cpp
  void start_binding();
  void binding_progress_frame();
  void message(const std::string& text, bool error = false);
  void run(const Command& command);
  void preview(const Command& command);
  bool button(const char* label);
  // Records the last item's centre for the probe under `name`.
  void record(const std::string& name);
  // Tool modes (drawing, renaming, landmark clicks, selection) end when the scene is replaced or an
  // undo or redo changes it under them.
  void reset_tool_modes();
  void follow_history();
  void landmark_prompt();
  void shading_legend();

  // How a piece of the mesh will move: with the markers (a marker on it, inside the region), or
  // rigidly with the head.
  enum class PieceMotion { follows, no_marker, outside_region };
  PieceMotion piece_moves(size_t piece) const;
  // The template that template_path_ names (the default layout when empty), read again only when the
  // field changes.
  const Expected<Scene>& chosen_template();  // an index into the session's mesh_check().pieces

  // ui/viewport.cpp
  const std::vector<glm::dvec3>& marker_positions() const;
  void refresh_gpu_scene();
  std::shared_ptr<const WrinkleTextures> wrinkle_textures();
  void apply_shading_colours();
  void compute_medial();
  void advance_playback(double seconds);
  void take_live_frame();  // the newest live frame, if one came, shown in this frame
  std::optional<glm::dvec2> to_screen(const glm::dvec3& p) const;
  std::pair<glm::dvec3, glm::dvec3> mouse_ray(const ImVec2& mouse) const;
  std::optional<glm::dvec3> pick_surface(const ImVec2& mouse) const;
  int pick_marker(const ImVec2& mouse) const;
  void frame_point(const glm::dvec3& centre, double radius);
  void clear_of_the_tools();  // moves the view so that its centre is in the middle of the free part
  void frame_selection();
  void frame_mesh();
  void viewport_input();
  std::optional<glm::dvec3> edge_handle(int end) const;
  int pick_edge_handle(const ImVec2& mouse) const;
  void drag_edge_handle(const ImVec2& mouse);
  void add_marker_at(const glm::dvec3& p);
  std::vector<std::string> unplaced_template_names() const;
  void draw_viewport();
  void draw_boundaries(const std::vector<glm::dvec3>& markers);
  void performer_markers();
  void marker_names();
  void layout_problems();
  void draw_offending_markers(const std::vector<glm::dvec3>& markers);
  // The stage error without the scene file's name in front (empty: none).
  std::string stage_reason() const;

  // ui/menus.cpp
  void menu_bar();
  void open_popup(const std::string& name);
  void open_scene(const std::filesystem::path& path);
  void replace_session(std::unique_ptr<StudioSession> session);
  void popups();
  void tool_window();
  void history_window();
  void status_bar();

  // panels' own parts
  void validation_message();
  void wrinkles_section();
  void take_section();
  void name_table();
  void timeline_window();
  void example_settings(const Scene& scene);
  void topology_controls();
  void surface_controls();
  void domain_view();
};

}  // namespace facewarp
