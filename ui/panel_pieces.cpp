// The Pieces panel: how the mesh's pieces outside the region move (geometry/piece_motions.h). The scene's
// motions (rigid motions of marker sets; "head" built in) and its pieces, each with a motion to choose:
// following the deformer from where it meets the skin, rigid with a motion, or a blend of two; a
// suggestion from the geometry and the markers to start from. Every change is an undoable scene edit.
#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

void Studio::pieces_tab() {
  const Scene& scene = session_->scene();
  const size_t vertex_count = session_->pipeline().mesh.positions.size();
  ImGui::TextWrapped(
      "The deformer moves the region; these say how the rest moves: teeth with the jaw, eyes with the head, "
      "the mouth socket and lashes from where they meet the skin.");
  if (button("Suggest from the geometry")) run({"suggest_pieces", "{}"});
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "replaces the motions and pieces: jaw from the markers below the mouth, head from those "
        "above the eyes; each piece by where it is");

  // Motions.
  ImGui::Separator();
  std::vector<std::string> motion_names = {"head"};
  bool own_head = false;
  for (const MotionSpec& motion : scene.motions) {
    if (motion.name == "head")
      own_head = true;
    else
      motion_names.push_back(motion.name);
  }
  ImGui::Text("motions (the best rigid motion of their markers):");
  if (!own_head) ImGui::BulletText("head: every marker");
  for (const MotionSpec& motion : scene.motions) {
    ImGui::PushID(("motion " + motion.name).c_str());
    ImGui::BulletText("%s: %zu markers", motion.name.c_str(), motion.markers.size());
    if (ImGui::IsItemHovered()) {
      std::string list;
      for (const auto& name : motion.markers) list += (list.empty() ? "" : ", ") + name;
      ImGui::SetTooltip("%s", list.c_str());
    }
    ImGui::SameLine();
    if (ImGui::SmallButton("remove")) run({"remove_motion", json({{"name", motion.name}}).dump()});
    ImGui::PopID();
  }

  // Pieces, each with its motion.
  ImGui::Separator();
  if (scene.pieces.empty()) {
    ImGui::TextDisabled("no pieces: outside the region everything is rigid with the head");
    return;
  }
  struct Choice {
    std::string label;
    json motion;
  };
  std::vector<Choice> choices = {{"follows the deformer", "deformer"}};
  for (const auto& name : motion_names) choices.push_back({"rigid with " + name, name});
  for (const auto& a : motion_names)
    for (const auto& b : motion_names)
      if (a != b) choices.push_back({fmt::format("blend: {} to {}", a, b), json::array({a, b})});
  for (const PieceSpec& piece : scene.pieces) {
    ImGui::PushID(("piece " + piece.name).c_str());
    size_t count = 0;
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const auto& range : piece.vertices)
      for (int v = range[0]; v <= range[1] && v < static_cast<int>(vertex_count); ++v) {
        ++count;
        lo = glm::min(lo, session_->pipeline().mesh.positions[v]);
        hi = glm::max(hi, session_->pipeline().mesh.positions[v]);
      }
    if (ImGui::SmallButton("frame") && count > 0) frame_point(0.5 * (lo + hi), 0.6 * glm::distance(lo, hi) + 1e-9);
    ImGui::SameLine();
    ImGui::Text("%s (%zu vertices)", piece.name.c_str(), count);
    int current = -1;
    for (size_t c = 0; c < choices.size(); ++c) {
      const json& m = choices[c].motion;
      bool same = piece.kind == facewarp::PieceMotion::Kind::deformer
                      ? m == "deformer" && piece.motions == std::vector<std::string>{"head"}
                  : piece.kind == facewarp::PieceMotion::Kind::rigid ? m.is_string() && m == piece.motions[0]
                                                                     : m.is_array() && m == json(piece.motions);
      if (same) current = static_cast<int>(c);
    }
    std::string preview = current >= 0 ? choices[current].label
                          : piece.kind == facewarp::PieceMotion::Kind::deformer
                              ? fmt::format("follows the deformer, far side {}", fmt::join(piece.motions, "/"))
                              : std::string("(set in the scene file)");
    ImGui::SetNextItemWidth(260);
    if (ImGui::BeginCombo("motion", preview.c_str())) {
      for (size_t c = 0; c < choices.size(); ++c)
        if (ImGui::Selectable(choices[c].label.c_str(), static_cast<int>(c) == current))
          run({"set_piece", json({{"name", piece.name}, {"motion", choices[c].motion}}).dump()});
      ImGui::EndCombo();
    }
    ImGui::SameLine();
    if (ImGui::SmallButton("remove")) run({"remove_piece", json({{"name", piece.name}}).dump()});
    ImGui::PopID();
  }
}

}  // namespace facewarp
