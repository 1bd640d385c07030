// The Pieces panel: how the mesh's pieces outside the region move (geometry/piece_motions.h). The scene's
// motions (rigid motions of marker sets; "head" built in) and its pieces, each with a motion to choose:
// following the deformer from where it meets the skin, rigid with a motion, or a blend of two; a
// suggestion from the geometry and the markers to start from; for a piece that follows the deformer its far
// side's motion and falloff, for a blend its transition. Every change is an undoable scene edit.
#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include "app/scene_pieces.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

namespace {

struct PieceChoice {
  std::string label;
  json motion;
};

}  // namespace

void Studio::pieces_tab() {
  const Scene& scene = session_->scene();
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

  // The mesh file's named groups (objects, groups, materials): each can become a piece by its name. Names
  // of the same vertices (an object and its one material) share a line; its piece takes the first.
  const MeshCheck& check = session_->mesh_check();
  if (!check.groups.empty()) {
    ImGui::Separator();
    ImGui::Text("the mesh file's groups:");
    for (const auto& set : check.group_sets) {
      const VertexGroup& group = check.groups[set.front()];
      std::vector<std::string> names;
      for (int g : set) names.push_back(check.groups[g].name);
      ImGui::PushID(("group " + group.name).c_str());
      const bool taken = std::any_of(scene.pieces.begin(), scene.pieces.end(), [&](const PieceSpec& piece) {
        return std::find_first_of(piece.groups.begin(), piece.groups.end(), names.begin(), names.end()) !=
               piece.groups.end();
      });
      if (ImGui::SmallButton("frame")) {
        glm::dvec3 lo(INFINITY), hi(-INFINITY);
        for (int v : group.vertices) {
          lo = glm::min(lo, session_->pipeline().mesh.positions[v]);
          hi = glm::max(hi, session_->pipeline().mesh.positions[v]);
        }
        frame_point(0.5 * (lo + hi), 0.6 * glm::distance(lo, hi) + 1e-9);
      }
      ImGui::SameLine();
      ImGui::BeginDisabled(taken);
      if (ImGui::SmallButton("make a piece"))
        run({"set_piece",
             json({{"name", group.name}, {"groups", json::array({group.name})}, {"motion", "head"}}).dump()});
      ImGui::EndDisabled();
      if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip(taken ? "a piece takes this group"
                                : "a piece of this group's vertices, rigid with the head "
                                  "(choose its motion below)");
      ImGui::SameLine();
      ImGui::Text("%s (%zu vertices)", fmt::format("{}", fmt::join(names, " = ")).c_str(), group.vertices.size());
      ImGui::PopID();
    }
  }

  // Pieces, each with its motion.
  ImGui::Separator();
  if (scene.pieces.empty()) {
    ImGui::TextDisabled("no pieces: outside the region everything is rigid with the head");
    return;
  }
  std::vector<PieceChoice> choices = {{"follows the deformer", "deformer"}};
  for (const auto& name : motion_names) choices.push_back({"rigid with " + name, name});
  for (const auto& a : motion_names)
    for (const auto& b : motion_names)
      if (a != b) choices.push_back({fmt::format("blend: {} to {}", a, b), json::array({a, b})});
  for (const PieceSpec& piece : scene.pieces) {
    ImGui::PushID(("piece " + piece.name).c_str());
    const auto vertices = piece_vertices(piece, session_->pipeline().mesh.positions.size(), check.groups);
    const size_t count = vertices ? vertices->size() : 0;
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    if (vertices)
      for (int v : *vertices) {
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
    std::string shown = current >= 0 ? choices[current].label
                        : piece.kind == facewarp::PieceMotion::Kind::deformer
                            ? fmt::format("follows the deformer, far side {}", fmt::join(piece.motions, "/"))
                            : std::string("(set in the scene file)");
    ImGui::SetNextItemWidth(260);
    if (ImGui::BeginCombo("motion", shown.c_str())) {
      for (size_t c = 0; c < choices.size(); ++c)
        if (ImGui::Selectable(choices[c].label.c_str(), static_cast<int>(c) == current))
          run({"set_piece", json({{"name", piece.name}, {"motion", choices[c].motion}}).dump()});
      ImGui::EndCombo();
    }
    ImGui::SameLine();
    if (ImGui::SmallButton("remove")) run({"remove_piece", json({{"name", piece.name}}).dump()});
    // A piece that follows the deformer: the motion of its far side and how far in from the border the
    // deformer's motion reaches; a piece whose motion blends two (itself, or its far side): how wide the
    // change from one to the other is. Sliders preview while dragged and commit one undo step.
    {
      const bool follows = piece.kind == facewarp::PieceMotion::Kind::deformer;
      auto edit = [&](const std::vector<std::string>& motions, double falloff, double transition) {
        json motion = {{"type", follows                                            ? "deformer"
                                : piece.kind == facewarp::PieceMotion::Kind::blend ? "blend"
                                                                                   : "rigid"},
                       {"motions", motions},
                       {"transition", transition},
                       {"falloff", falloff}};
        return Command{"set_piece", json({{"name", piece.name}, {"motion", motion}}).dump()};
      };
      ImGui::Indent();
      if (follows) {
        std::string far_side = "rigid with " + piece.motions[0];
        if (piece.motions.size() == 2) far_side = fmt::format("blend: {} to {}", piece.motions[0], piece.motions[1]);
        ImGui::SetNextItemWidth(220);
        if (ImGui::BeginCombo("far side", far_side.c_str())) {
          for (const PieceChoice& choice : choices) {
            if (choice.motion == "deformer") continue;
            const std::vector<std::string> motions = choice.motion.is_array()
                                                         ? choice.motion.get<std::vector<std::string>>()
                                                         : std::vector<std::string>{choice.motion.get<std::string>()};
            if (ImGui::Selectable(choice.label.c_str(), motions == piece.motions))
              run(edit(motions, piece.falloff, piece.transition));
          }
          ImGui::EndCombo();
        }
        float falloff = static_cast<float>(piece.falloff);
        ImGui::SetNextItemWidth(220);
        if (ImGui::SliderFloat("falloff", &falloff, 0.01f, 1.0f, "%.2f of its size"))
          preview(edit(piece.motions, falloff, piece.transition));
        if (ImGui::IsItemDeactivatedAfterEdit()) session_->stack().commit();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("how far in from the border the deformer's motion reaches");
      }
      if (piece.motions.size() == 2) {
        float transition = static_cast<float>(piece.transition);
        ImGui::SetNextItemWidth(220);
        if (ImGui::SliderFloat("transition", &transition, 0.01f, 1.0f, "%.2f"))
          preview(edit(piece.motions, piece.falloff, transition));
        if (ImGui::IsItemDeactivatedAfterEdit()) session_->stack().commit();
        if (ImGui::IsItemHovered())
          ImGui::SetTooltip("how wide the change from %s's motion to %s's is (a share of the distances)",
                            piece.motions[0].c_str(), piece.motions[1].c_str());
      }
      ImGui::Unindent();
    }
    ImGui::PopID();
  }
}

}  // namespace facewarp
