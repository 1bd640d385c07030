// The Setup panel: a new face from a bare mesh. The mesh's units, its UV-seam duplicates and pieces
// (and how each will move), the openings inside the mouth and eye loops (with a fix for closed ones),
// a marker template placed from a few landmark clicks, guided placement of the rest, the region.
#include <algorithm>
#include <cstdint>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/scene_pieces.h"
#include "geometry/trc.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

const Expected<Scene>& Studio::chosen_template() {
  if (!template_scene_ || template_scene_path_ != template_path_) {
    template_scene_path_ = template_path_;
    template_scene_ = template_path_.empty() ? Expected<Scene>(default_template().scene)
                                             : load_scene(session_->scene().resolve(template_path_));
  }
  return *template_scene_;
}

Studio::PieceMotion Studio::piece_moves(size_t index) const {
  const MeshCheck& check = session_->mesh_check();
  const MeshPiece& piece = check.pieces[index];
  const std::vector<bool>& in_region = session_->region();
  if (std::none_of(piece.vertices.begin(), piece.vertices.end(), [&](int v) { return in_region[v]; }))
    return PieceMotion::outside_region;
  // A marker lies on the piece when the triangle it is placed on is the piece's.
  const Mesh& mesh = session_->pipeline().mesh;
  for (const auto& point : session_->marker_points())
    if (point.triangle >= 0 && check.piece_of[mesh.triangles[point.triangle][0]] == static_cast<int>(index))
      return PieceMotion::follows;
  return PieceMotion::no_marker;
}

void Studio::setup_tab() {
  const Scene& scene = session_->scene();
  const MeshCheck& check = session_->mesh_check();
  const Mesh& mesh = session_->pipeline().mesh;
  ImGui::TextWrapped("%s: %zu vertices, %zu triangles", scene.mesh.c_str(), mesh.positions.size(),
                     mesh.triangles.size());

  // Units.
  ImGui::Separator();
  ImGui::Text("units: %s", scene.units.c_str());
  ImGui::SameLine();
  if (button("Change units")) popup_ = "Units";
  if (session_->units_unconfirmed()) {
    ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 200, 80, 255));
    ImGui::TextWrapped("guessed, not confirmed: %s", check.units.explanation.c_str());
    ImGui::PopStyleColor();
  }

  // Welded duplicates and pieces.
  ImGui::Separator();
  if (check.welded_duplicates > 0)
    ImGui::TextWrapped("%d vertices duplicated along UV seams: welded for binding (the output keeps every vertex)",
                       check.welded_duplicates);
  ImGui::Checkbox("show the region to bind", &show_region_);
  const std::vector<bool>& in_region = session_->region();
  bool pieces_shown = shading_ == 5;
  if (ImGui::Checkbox("colour the pieces", &pieces_shown)) {
    shading_ = pieces_shown ? 5 : 0;
    apply_shading_colours();
  }
  // Per vertex, which of the scene's pieces (the first 64) take it.
  const size_t vertex_count = session_->pipeline().mesh.positions.size();
  std::vector<uint64_t> spec_bits(vertex_count, 0);
  for (size_t s = 0; s < scene.pieces.size() && s < 64; ++s)
    if (auto vertices = piece_vertices(scene.pieces[s], vertex_count, check.groups))
      for (int v : *vertices) spec_bits[v] |= uint64_t{1} << s;
  // A head of many pieces (eyes, lashes, teeth, tear ducts) lists them folded, so that the steps below stay
  // in view.
  ImGui::SetNextItemOpen(check.pieces.size() <= 6, ImGuiCond_Once);
  const bool list_pieces =
      ImGui::TreeNode("pieces", "%zu piece%s", check.pieces.size(), check.pieces.size() == 1 ? "" : "s");
  for (size_t p = 0; list_pieces && p < check.pieces.size() && p < 40; ++p) {
    const MeshPiece& piece = check.pieces[p];
    glm::dvec3 size = piece.hi - piece.lo;
    ImGui::PushID(static_cast<int>(p));
    if (ImGui::SmallButton("frame")) frame_point((piece.lo + piece.hi) / 2.0, 0.6 * glm::length(size) + 1e-9);
    ImGui::PopID();
    ImGui::SameLine();
    PieceMotion motion = piece_moves(p);
    std::string moves = motion == PieceMotion::follows     ? "follows the markers"
                        : motion == PieceMotion::no_marker ? "no marker on it: rigid with the head"
                                                           : "rigid (outside the region)";
    // The scene's pieces (the Pieces panel) that move some of its vertices, and the file's groups it is in.
    std::vector<std::string> named, groups;
    uint64_t specs = 0;
    for (int v : piece.vertices) specs |= spec_bits[v];
    for (size_t s = 0; s < scene.pieces.size() && s < 64; ++s)
      if (specs >> s & 1) named.push_back(scene.pieces[s].name);
    for (int g : check.groups_of_piece[p]) groups.push_back(check.groups[g].name);
    if (!named.empty()) {
      const std::string list = fmt::format("{}", fmt::join(named, ", "));
      const char* plural = named.size() == 1 ? "" : "s";
      moves = motion == PieceMotion::outside_region
                  ? fmt::format("moved by the scene's piece{} {}", plural, list)
                  : fmt::format("{}; the scene's piece{} {} move the rest", moves, plural, list);
    }
    const std::string in_groups = groups.empty() ? "" : fmt::format(" (in {})", fmt::join(groups, ", "));
    ImGui::TextWrapped("%zu vertices%s%s, %.3g x %.3g x %.3g: %s", piece.vertices.size(),
                       piece.closed() ? ", closed" : "", in_groups.c_str(), size.x, size.y, size.z, moves.c_str());
  }
  if (list_pieces) {
    if (check.pieces.size() > 40) ImGui::TextDisabled("... and %zu smaller pieces", check.pieces.size() - 40);
    ImGui::TreePop();
  }

  // Openings inside mouth and eye loops.
  ImGui::Separator();
  const auto& openings = session_->opening_checks();
  for (const auto& opening : openings) {
    ImGui::PushID(opening.boundary.c_str());
    if (opening.open) {
      ImGui::Text("'%s': the mesh is open inside", opening.boundary.c_str());
    } else {
      ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 200, 80, 255));
      ImGui::TextWrapped("'%s' is closed: no opening in the mesh inside the loop, so both sides would move together",
                         opening.boundary.c_str());
      ImGui::PopStyleColor();
      if (button(("Cut open " + opening.boundary).c_str()))
        run({"cut_opening", json({{"boundary", opening.boundary}}).dump()});
    }
    ImGui::PopID();
  }
  if (openings.empty()) ImGui::TextDisabled("openings are checked once the scene has mouth or eye loops");

  // Template from landmarks, and guided placement.
  ImGui::Separator();
  ImGui::TextUnformatted("Markers from a template");
  ImGui::SetNextItemWidth(260);
  ImGui::InputTextWithHint("template", "default layout (or a scene file)", &template_path_);
  const Expected<Scene>& chosen = chosen_template();
  if (!chosen) {
    ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.45f, 1.0f), "%s", ascii_text(chosen.error().message).c_str());
    return;
  }
  std::vector<std::string> landmarks = template_landmarks(*chosen);
  ImGui::TextWrapped("click %zu landmarks (%s); the template's %zu markers and %zu boundaries follow", landmarks.size(),
                     fmt::format("{}", fmt::join(landmarks, ", ")).c_str(), chosen->markers.size(),
                     chosen->boundaries.size());
  if (button("Place template"))
    run({"place_landmarks", template_path_.empty() ? "{}" : json({{"template", template_path_}}).dump()});
  ImGui::SameLine();
  if (button(guided_ ? "Stop guided placement" : "Guided placement")) {
    guided_ = !guided_;
    adding_markers_ = guided_;
    guided_names_.clear();
    for (const auto& marker : chosen->markers) guided_names_.push_back(marker.name);
  }
  if (guided_) {
    std::vector<std::string> next = unplaced_template_names();
    if (next.empty())
      ImGui::Text("every template marker is placed");
    else
      ImGui::TextColored(ImVec4(0.4f, 0.9f, 1.0f, 1.0f), "next: %s (%zu to go; click on the mesh)",
                         next.front().c_str(), next.size());
  }

  // Review: the markers the fit left farthest off the surface first (click: select and frame).
  const auto& review = session_->template_review();
  if (!review.empty() && ImGui::TreeNode("review", "review the placed markers (%zu)", review.size())) {
    ImGui::TextDisabled("farthest from the surface before projection first; click to select and frame");
    for (size_t k = 0; k < review.size() && k < 12; ++k) {
      std::string label = fmt::format("{}  ({})", review[k].first, length_text(review[k].second, scene.units));
      int index = scene.marker_index(review[k].first);
      if (ImGui::Selectable(label.c_str(), index == selected_marker_) && index >= 0) {
        selected_marker_ = index;
        frame_selection();
      }
    }
    ImGui::TreePop();
  }

  // The region.
  ImGui::Separator();
  ImGui::Text("region: %s",
              scene.region.empty()
                  ? "every vertex"
                  : fmt::format("{} vertices", std::count(in_region.begin(), in_region.end(), true)).c_str());
  if (button("Inside the mask")) run({"region_from_mask", "{}"});
  ImGui::SameLine();
  if (button("Every vertex")) run({"set_region", R"({"vertices": []})"});
  if (ImGui::Checkbox("paint", &painting_) && painting_) show_region_ = true;
  record("paint");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(160);
  float diagonal = static_cast<float>(mesh.bounding_diagonal());
  ImGui::SliderFloat("brush", &brush_radius_, 0.002f * diagonal, 0.2f * diagonal, "%.3g");
  ImGui::TextDisabled("paint: left drag adds, Shift + left drag removes (one undo step per stroke)");
}

}  // namespace facewarp
