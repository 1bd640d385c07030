// The studio's frame loop, its window or headless target, and `facewarp studio`.
#include "ui/studio.h"

#include <algorithm>
#include <cmath>
#include <csignal>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_support.h"
#include "geometry/file_io.h"
#include "ui/key_taps.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

Studio::Studio(std::unique_ptr<StudioSession> session, GlContext& context, int width, int height)
    : session_(std::move(session)), context_(context), width_(width), height_(height) {
  session_->update();
  frame_mesh();
  if (session_->scene().camera) settings_.camera = *session_->scene().camera;
  std::error_code ignored;
  if (std::filesystem::exists(session_->autosave_path(), ignored)) recovery_offered_ = true;
  if (!session_->scene().path.empty() && !session_->units_unconfirmed()) remember_recent_file(session_->scene().path);
  if (session_->units_unconfirmed()) popup_ = "Units";
}

void Studio::take_live_frame() {
  live_arrival_.reset();
  if (!session_->listening()) return;
  auto updated = session_->update_live();
  if (!updated) {
    message(updated.error().message + "; " + session_->stop_listening(), true);
    return;
  }
  const auto status = session_->live_status();
  if (status && status->problem != live_problem_shown_) {
    live_problem_shown_ = status->problem;
    if (!status->problem.empty()) message("live: " + status->problem, true);
  }
  if (!*updated) return;
  // A live frame shows the deformed face at once, playback or not.
  show_take_ = true;
  playing_ = false;
  live_arrival_ = status->arrived;
}

void Studio::presented() {
  if (!live_arrival_) return;
  live_latencies_.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - *live_arrival_).count());
  while (live_latencies_.size() > 600) live_latencies_.pop_front();
  live_arrival_.reset();
}

// One frame of the user interface: input already given to ImGui, panels built, viewport and
// panels drawn into the bound framebuffer (width × height pixels).
void Studio::frame(int width, int height, double seconds) {
  width_ = width;
  height_ = height;
  settings_.width = width;
  settings_.height = height;
  // The take plays on the bound mesh: showing it binds first (a stage that fails says why instead).
  if (show_take_ && !session_->has_binding() && !session_->stage_error()) start_binding();
  if (binding_thread_.joinable()) {
    // The session is the binding thread's until it is done: show its progress and nothing else.
    if (!binding_done_) {
      binding_progress_frame();
      return;
    }
    finish_binding();
  }
  ++frames_drawn_;
  buttons_.clear();  // the probe lists what this frame shows
  follow_history();
  session_->set_drawn_boundary(drawing_boundary_);
  advance_playback(seconds);
  take_live_frame();
  session_->update();
  if (brush_radius_ <= 0.0f) brush_radius_ = static_cast<float>(0.03 * session_->pipeline().mesh.bounding_diagonal());
  refresh_gpu_scene();
  ImGui::NewFrame();
  menu_bar();
  tool_window();
  timeline_window();
  history_window();
  popups();
  status_bar();
  viewport_input();
  if (show_names_) marker_names();
  layout_problems();
  landmark_prompt();
  shading_legend();
  ImGui::Render();
  draw_viewport();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  // Unsaved edits reach the autosave file within a few seconds (it is rewritten only after changes).
  if (autosave_clock_ += seconds; autosave_clock_ > 3.0) {
    autosave_clock_ = 0.0;
    if (auto saved = session_->autosave(); !saved) message(saved.error().message, true);
  }
}

void Studio::reset_tool_modes() {
  drawing_boundary_.clear();
  landmarks_to_click_.clear();
  landmark_points_.clear();
  stroke_.clear();
  renaming_.clear();
  rename_buffer_.clear();
  adding_markers_ = guided_ = painting_ = false;
  selected_marker_ = hovered_marker_ = selected_edge_ = dragging_marker_ = dragging_handle_ = -1;
}

// While a template is placed: which landmark to click next, near the top of the viewport.
void Studio::landmark_prompt() {
  if (landmarks_to_click_.empty()) return;
  size_t done = pending_landmarks_.size() - landmarks_to_click_.size();
  ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) / 2 - 220, 36));
  ImGui::SetNextWindowSize(ImVec2(440, 0));
  ImGui::Begin("##landmarks", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing);
  ImGui::Text("click landmark %zu of %zu:", done + 1, pending_landmarks_.size());
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(0.4f, 0.9f, 1.0f, 1.0f), "%s", landmarks_to_click_.front().c_str());
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextDisabled("on the mesh (its right is the screen's left in the front view); Backspace: back, Esc: cancel");
  ImGui::PopTextWrapPos();
  ImGui::End();
}

Studio::~Studio() {
  if (binding_thread_.joinable()) binding_thread_.join();
}

// Binds on a thread of its own, so that the window keeps drawing (a progress bar) on large meshes.
void Studio::start_binding() {
  if (binding_thread_.joinable()) return;
  binding_done_ = false;
  binding_thread_ = std::thread([this] {
    session_->update(true);
    binding_done_ = true;
  });
}

void Studio::finish_binding() {
  if (!binding_thread_.joinable()) return;
  binding_thread_.join();
  if (session_->stage_error())
    message(session_->stage_error()->message, true);
  else
    message(fmt::format("bound in {:.0f} ms", 1000.0 * session_->last_bind_seconds()));
}

void Studio::binding_progress_frame() {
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

// Undo and redo (from a key, a menu, the history or a script) take the scene from under the tool
// modes, and a template placed or a mesh replaced ends a placement in progress.
void Studio::follow_history() {
  const CommandStack& stack = session_->stack();
  size_t steps = stack.history().size(), position = stack.position();
  bool moved = position != seen_position_ || steps != seen_steps_;
  bool new_step = steps == position && position == seen_position_ + 1 && steps <= seen_steps_ + 1;
  if (moved && !new_step) {
    reset_tool_modes();
  } else if (new_step) {
    const std::string& name = stack.history().back().command.name;
    if (name == "place_markers" || name == "set_mesh") {
      landmarks_to_click_.clear();
      landmark_points_.clear();
    }
  }
  seen_steps_ = steps;
  seen_position_ = position;
}

void Studio::message(const std::string& text, bool error) {
  message_ = ascii_text(text);
  message_is_error_ = error;
}

void Studio::run(const Command& command) {
  auto result = session_->run(command, [this](const Command& c) { return action(c); });
  if (!result)
    message(result.error().message, true);
  else
    message(*result);
}

void Studio::preview(const Command& command) {
  if (auto previewed = session_->stack().preview(command); !previewed) message(previewed.error().message, true);
}

// A button whose centre is recorded for the probe.
void Studio::record(const std::string& name) {
  ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  buttons_[name] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
}

bool Studio::button(const char* label) {
  bool pressed = ImGui::Button(label);
  ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  buttons_[label] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
  return pressed;
}

// Where markers and buttons are on screen, for tests that drive the studio with real input.
json Studio::probe() const {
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
  // The camera, so that a test can find any point of the mesh on screen.
  double aspect = static_cast<double>(width_) / std::max(height_, 1);
  glm::dmat4 view_projection = settings_.camera.projection(aspect) * settings_.camera.view();
  json matrix = json::array();
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 4; ++row) matrix.push_back(view_projection[column][row]);
  json live;
  if (const auto status = session_->live_status())
    live = {{"port", status->port},       {"frames", status->frames},     {"shown", status->shown},
            {"neutral", status->neutral}, {"skipped", status->skipped},   {"missing", status->missing},
            {"problem", status->problem}, {"latencies_ms", json::array()}};
  for (double seconds : live_latencies_)
    if (live.is_object()) live["latencies_ms"].push_back(1000.0 * seconds);
  return {{"markers", markers},
          {"buttons", buttons},
          {"live", live},
          {"handles", handles},
          {"dirty", session_->dirty()},
          {"bound", !binding_thread_.joinable() && session_->has_binding()},
          {"playing", playing_},
          {"frames_drawn", frames_drawn_},
          {"frame", session_->frame()},
          {"landmark", landmarks_to_click_.empty() ? "" : landmarks_to_click_.front()},
          {"drawing", drawing_boundary_},
          {"message", message_},
          {"example_advice", example_advice_},
          {"examples_in_use", shown_example_choice_ ? json{{"ridge", shown_example_choice_->ridge},
                                                           {"gate", shown_example_choice_->gate},
                                                           {"inside_gate", shown_example_choice_->inside_gate}}
                                                    : json()},
          {"size", {width_, height_}},
          {"view_projection", matrix}};
}

namespace {

int studio_command(const std::vector<std::string>& words) {
  using namespace cli;
  std::string scene = FACEWARP_DEFAULT_SCENE;
  std::optional<std::string> script, screenshot, probe, listen;
  std::pair<int, int> size{1600, 900};
  StudioOptions options;
  CommandLine command_line("studio",
                           "The interactive studio: a scene's set-up, markers, boundaries, topology, control surface, "
                           "binding and animation panels over undoable commands; a mesh file starts a new scene of it "
                           "(MESH.json beside it).");
  command_line.positional("SCENE|MESH", scene, "the scene (.json) or mesh to open (default: the default scene)", false);
  command_line.option("--script", script, "studio commands to run after opening (docs/studio.md)").value_name("FILE");
  command_line.option("--screenshot", screenshot, "write a screenshot after the script").value_name("FILE.png");
  command_line.flag("--exit", options.exit_after, "leave after the script and the screenshot");
  command_line.flag("--headless", options.headless, "no window (EGL); implies --exit");
  command_line.option("--listen", listen, "drive the scene from a live OSC stream (docs/MOCAP.md, \"Live streams\")")
      .value_name("osc.udp://:PORT");
  image_size_option(command_line, size);
  command_line
      .option("--probe", probe,
              "rewrite this JSON file each frame with the screen positions of markers "
              "and buttons (tests); with --exit or --headless, once after the script")
      .value_name("FILE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  options.scene = scene;
  if (script) options.script = *script;
  if (screenshot) options.screenshot = *screenshot;
  if (probe) options.probe = *probe;
  if (listen) options.listen = *listen;
  options.width = size.first;
  options.height = size.second;
  return run_studio(options);
}

}  // namespace

namespace {

// SIGTERM, SIGINT or SIGHUP: leave the frame loop as if the window were closed (edits are kept).
volatile std::sig_atomic_t stop_signal = 0;
void request_stop(int) {
  stop_signal = 1;
}

}  // namespace

int run_studio(const StudioOptions& options) {
  for (int signal : {SIGTERM, SIGINT, SIGHUP}) std::signal(signal, request_stop);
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
  if (!options.headless) {
    ImGui_ImplGlfw_InitForOpenGL((*context)->glfw_window(), true);
    keep_key_taps((*context)->glfw_window());
  }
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
      (*context)->framebuffer_size(width, height);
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
        (*context)->poll_events();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        (*context)->framebuffer_size(width, height);
        bind_window_framebuffer();
      }
      studio.frame(width, height, seconds);
      if (!target) release_held_keys();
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
    if (!options.listen.empty()) {
      auto listening = studio.session().listen(options.listen);
      if (!listening) {
        fmt::print(stderr, "facewarp: error: {}\n", listening.error().message);
        return failed;
      }
      fmt::print("{}\n", *listening);
      std::fflush(stdout);
    }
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
      auto ran = studio.session().run_script(options.script, [&](const Command& command) -> Expected<std::string> {
        // A signal stops the script between commands; the edits so far are kept below.
        if (stop_signal) return Error{"stopped by a signal before this command; the rest of the script was not run"};
        auto result = studio.action(command);
        if (result && command.name == "screenshot") {
          one_frame(1.0 / 60);
          studio.finish_binding();
          studio.session().wait_for_deformer();
          one_frame(1.0 / 60);
          one_frame(1.0 / 60);
          write_screenshots(studio.take_pending_screenshots());
        } else if (auto wait = studio.take_live_wait(); result && wait) {
          // Frames are drawn (the stream taken in each) until the frame shows, as in the window's loop.
          const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait->second);
          auto shown = [&] {
            const auto live = studio.session().live_status();
            return live && live->shown >= wait->first;
          };
          while (!shown() && !stop_signal && std::chrono::steady_clock::now() < until) {
            one_frame(1.0 / 60);
            if (!target) (*context)->swap_buffers();
            studio.presented();
          }
          if (!shown())
            return Error{fmt::format("wait_live: live frame {} was not shown within {} s", wait->first, wait->second)};
          studio.session().wait_for_deformer();
        } else if (result && (command.name == "show_panel" || command.name == "set_view" || command.name == "play")) {
          one_frame(1.0 / 60);
          studio.finish_binding();  // showing the take binds: the session is the script's again after it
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
    studio.finish_binding();
    studio.session().wait_for_deformer();
    one_frame(1.0 / 60);
    one_frame(1.0 / 60);
    if (!options.screenshot.empty()) write_screenshots({options.screenshot});
    if (!options.probe.empty() && (options.exit_after || options.headless))
      (void)write_file_atomically(options.probe, studio.probe().dump());
    if (!options.exit_after && !options.headless && status == 0) {
      auto last = std::chrono::steady_clock::now();
      while (!(*context)->should_close() && !studio.quit_requested() && !stop_signal) {
        auto now = std::chrono::steady_clock::now();
        double seconds = std::chrono::duration<double>(now - last).count();
        last = now;
        one_frame(seconds);
        write_screenshots(studio.take_pending_screenshots());
        (*context)->swap_buffers();
        studio.presented();
        if (!options.probe.empty()) (void)write_file_atomically(options.probe, studio.probe().dump());
      }
    }
    // A recording of the live stream still running is written before leaving.
    if (studio.session().listening() && !studio.session().live_status()->recording.empty())
      fmt::print(stderr, "facewarp: {}\n", studio.session().stop_listening());
    if (stop_signal) {
      fmt::print(stderr, "facewarp: stopped by a signal\n");
      status = failed;
    }
    // Leaving with unsaved edits (the window closed, a signal, the end of a script) keeps them.
    if (studio.session().has_edits_to_keep()) {
      if (auto saved = studio.session().autosave(); saved) {
        fmt::print(stderr, "facewarp: unsaved changes kept in {}\n", studio.session().autosave_path().string());
      } else {
        fmt::print(stderr, "facewarp: error: unsaved changes could not be kept: {}\n", saved.error().message);
        status = 1;
      }
    }
    ImGui_ImplOpenGL3_Shutdown();
    if (!options.headless) ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  return status;
}

std::vector<CliCommand> studio_commands() {
  return {{"studio",
           "  studio [SCENE|MESH] [--script FILE] [--screenshot out.png] [--exit] [--headless] [--size WxH]\n"
           "      The interactive studio (default scene when none is given; a mesh file starts a new scene of\n"
           "      it, MESH.json beside it): set-up, markers, boundaries, topology, control surface, binding and\n"
           "      animation panels over undoable commands. --script runs\n"
           "      commands first (docs/studio.md), --screenshot saves the window afterwards, --exit leaves\n"
           "      then; --headless draws without a window (EGL), for scripts and tests.\n",
           studio_command}};
}

}  // namespace facewarp
