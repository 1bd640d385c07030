// The menu bar (file, edit, view), the modal popups, the Tools window's tabs, the history and the
// status bar.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "geometry/file_io.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

namespace {

std::filesystem::path recent_files_path() {
  const char* home = std::getenv("HOME");
  return std::filesystem::path(home ? home : ".") / ".config/facewarp/recent.txt";
}

}  // namespace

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

std::string ascii_text(const std::string& text) {
  static const std::pair<const char*, const char*> spelt[] = {
      {"\u2013", "-"},    {"\u2014", "-"},  {"\u2192", "->"}, {"\u2190", "<-"},  {"\u2194", "<->"}, {"\u00d7", "x"},
      {"\u00b0", " deg"}, {"\u2264", "<="}, {"\u2265", ">="}, {"\u2026", "..."}, {"\u00b2", "^2"},  {"\u2212", "-"},
      {"\u2248", "~"},    {"\u00b1", "+-"}, {"\u2018", "'"},  {"\u2019", "'"},   {"\u201c", "\""},  {"\u201d", "\""}};
  std::string result;
  for (size_t i = 0; i < text.size();) {
    unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      result += text[i++];
      continue;
    }
    bool replaced = false;
    for (const auto& [from, to] : spelt) {
      std::string_view glyph(from);
      if (text.compare(i, glyph.size(), glyph) == 0) {
        result += to;
        i += glyph.size();
        replaced = true;
        break;
      }
    }
    if (replaced) continue;
    // Another UTF-8 sequence: one '?' for all its bytes.
    result += '?';
    for (++i; i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80; ++i) {
    }
  }
  return result;
}

bool mentions(const std::string& text, const std::string& name) {
  auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (size_t at = text.find(name); !name.empty() && at != std::string::npos; at = text.find(name, at + 1)) {
    bool starts = at == 0 || !word(text[at - 1]),
         ends = at + name.size() == text.size() || !word(text[at + name.size()]);
    if (starts && ends) return true;
  }
  return false;
}

std::string Studio::stage_reason() const {
  if (!session_->stage_error()) return "";
  std::string reason = session_->stage_error()->message;
  std::string prefix = session_->scene().path.string() + ": ";
  return reason.starts_with(prefix) ? reason.substr(prefix.size()) : reason;
}

void Studio::menu_bar() {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("New from mesh...")) open_popup("New from mesh");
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

void Studio::open_popup(const std::string& name) {
  popup_ = name;
  path_buffer_ = name == "Save as" ? session_->scene().path.string() : "";
}

void Studio::open_scene(const std::filesystem::path& path) {
  auto opened = StudioSession::open(path);
  if (!opened) {
    message(opened.error().message, true);
    return;
  }
  replace_session(std::move(*opened));
  if (session_->units_unconfirmed()) {
    popup_ = "Units";
    message("new scene from " + path.string() + ": confirm its units");
  } else {
    remember_recent_file(path);
    message("opened " + path.string());
  }
}

void Studio::replace_session(std::unique_ptr<StudioSession> session) {
  session_ = std::move(session);
  session_->update();
  gpu_.reset();
  gpu_key_.clear();
  reset_tool_modes();
  show_take_ = playing_ = false;
  shown_example_choice_.reset();
  example_choice_generation_ = ~0ul;  // the new session counts its deformers afresh
  wrinkle_path_.clear();
  take_path_.clear();
  brush_radius_ = 0.0f;
  frame_mesh();
  if (session_->scene().camera) settings_.camera = *session_->scene().camera;
}

void Studio::popups() {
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
  if (ImGui::BeginPopupModal("Units", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    // Any edit of the scene (a script's set_units, say) answers the prompt.
    const UnitsGuess& guess = session_->mesh_check().units;
    if (ImGui::IsWindowAppearing()) {
      units_prompt_revision_ = session_->stack().revision();
      units_prompt_height_ = guess.plausible ? std::round(guess.height_cm * 10.0) / 10.0 : 25.0;
    }
    if (session_->stack().revision() != units_prompt_revision_) ImGui::CloseCurrentPopup();
    ImGui::TextWrapped("%s.", ascii_text(guess.explanation).c_str());
    ImGui::Text("The mesh's units (the take is converted to them):");
    for (const char* units : {"mm", "cm", "m", "in"}) {
      std::string label = std::string(units) + (units == std::string(to_string(guess.unit)) ? " (guessed)" : "");
      if (button(label.c_str())) {
        run({"set_units", json({{"units", units}}).dump()});
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
    }
    ImGui::NewLine();
    // A head modelled at no standard scale: its height, and one mesh unit is that height's share of it.
    ImGui::TextWrapped("Or its height (a mesh unit becomes that height over the mesh's %.4g units):", guess.height);
    ImGui::SetNextItemWidth(120);
    ImGui::InputDouble("cm tall", &units_prompt_height_, 0.0, 0.0, "%.1f");
    ImGui::SameLine();
    if (button("Set height") && units_prompt_height_ > 0.0 && guess.height > 0.0) {
      run({"set_units", json({{"units", "cm"}, {"scale", units_prompt_height_ / guess.height}}).dump()});
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
  for (const char* name : {"New from mesh", "Open", "Save as", "Export OBJ", "Screenshot"}) {
    if (!ImGui::BeginPopupModal(name, nullptr, ImGuiWindowFlags_AlwaysAutoResize)) continue;
    ImGui::SetNextItemWidth(480);
    ImGui::InputText("file", &path_buffer_);
    if (button("OK") && !path_buffer_.empty()) {
      std::string n = name;
      if (n == "Open" || n == "New from mesh")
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

void Studio::tool_window() {
  ImGui::SetNextWindowPos(ImVec2(8, 28), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(tools_width, static_cast<float>(height_) - 150), ImGuiCond_FirstUseEver);
  ImGui::Begin("Tools");
  if (ImGui::BeginTabBar("panels")) {
    const auto& panels = studio_panels();
    for (size_t p = 0; p < panels.size(); ++p) {
      ImGuiTabItemFlags flags = requested_panel_ == static_cast<int>(p) ? ImGuiTabItemFlags_SetSelected : 0;
      bool open = ImGui::BeginTabItem(panels[p].name, nullptr, flags);
      ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
      buttons_[std::string("tab ") + panels[p].name] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
      if (open) {
        active_panel_ = static_cast<int>(p);
        (this->*panels[p].draw)();
        ImGui::EndTabItem();
      }
    }
    ImGui::EndTabBar();
  }
  requested_panel_ = -1;
  ImGui::End();
}

void Studio::history_window() {
  if (!show_history_) return;
  ImGui::SetNextWindowPos(ImVec2(static_cast<float>(width_) - 420, 28), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(400, 300), ImGuiCond_FirstUseEver);
  ImGui::Begin("History", &show_history_);
  const auto& steps = session_->stack().history();
  size_t position = session_->stack().position();
  if (ImGui::Selectable("(opened)", position == 0)) {
    reset_tool_modes();
    while (session_->stack().undo()) {
    }
  }
  for (size_t k = 0; k < steps.size(); ++k) {
    ImGui::PushID(static_cast<int>(k));
    bool applied = k < position;
    ImGui::PushStyleColor(ImGuiCol_Text, applied ? IM_COL32(230, 230, 230, 255) : IM_COL32(130, 130, 130, 255));
    if (ImGui::Selectable(steps[k].command.describe().c_str(), k + 1 == position)) {
      reset_tool_modes();
      while (session_->stack().position() > k + 1) session_->stack().undo();
      while (session_->stack().position() < k + 1) session_->stack().redo();
    }
    ImGui::PopStyleColor();
    ImGui::PopID();
  }
  ImGui::End();
}

void Studio::status_bar() {
  // As tall as the message, wrapped to the window's width: long messages are read whole.
  float lines = ImGui::CalcTextSize(message_.c_str(), nullptr, false, static_cast<float>(width_) - 16).y;
  float height = std::max(26.0f, lines + 10.0f);
  ImGui::SetNextWindowPos(ImVec2(0, static_cast<float>(height_) - height));
  ImGui::SetNextWindowSize(ImVec2(static_cast<float>(width_), height));
  ImGui::Begin("##status", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                   ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoBringToFrontOnFocus);
  if (message_is_error_) ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 115, 115, 255));
  ImGui::TextWrapped("%s", message_.c_str());
  if (message_is_error_) ImGui::PopStyleColor();
  ImGui::End();
}

}  // namespace facewarp
