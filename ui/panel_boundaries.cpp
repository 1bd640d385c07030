// The Boundaries panel: the mask, mouth, eye and midline polylines, drawn by clicking markers.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

namespace {

bool scene_has_boundary(const Scene& scene, const std::string& name) {
  return std::any_of(scene.boundaries.begin(), scene.boundaries.end(),
                     [&](const BoundarySpec& b) { return b.name == name; });
}

}  // namespace

void Studio::boundaries_tab() {
  const Scene& scene = session_->scene();
  static const char* kinds[] = {"mask", "mouth", "eye", "midline"};
  for (size_t b = 0; b < scene.boundaries.size(); ++b) {
    const BoundarySpec& boundary = scene.boundaries[b];
    ImGui::PushID(static_cast<int>(b));
    bool drawing = drawing_boundary_ == boundary.name;
    std::string label = fmt::format("{} ({}, {} markers){}", boundary.name, to_string(boundary.kind),
                                    boundary.markers.size(), drawing ? "  - drawing" : "");
    // Labels carry the boundary's name after ##, so that the probe tells the buttons apart.
    label += "###header " + boundary.name;
    bool open = ImGui::CollapsingHeader(label.c_str(), drawing ? ImGuiTreeNodeFlags_DefaultOpen : 0);
    {
      ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
      buttons_["header " + boundary.name] = ImVec2((lo.x + hi.x) / 2, (lo.y + hi.y) / 2);
    }
    if (open) {
      if (button(fmt::format("{}##{}", drawing ? "Stop drawing" : "Draw", boundary.name).c_str()))
        drawing_boundary_ = drawing ? "" : boundary.name;
      ImGui::SameLine();
      if (button(fmt::format("Reverse##{}", boundary.name).c_str()))
        run({"reverse_boundary", json({{"name", boundary.name}}).dump()});
      ImGui::SameLine();
      if (button(fmt::format("Delete##{}", boundary.name).c_str())) {
        run({"delete_boundary", json({{"name", boundary.name}}).dump()});
        if (drawing) drawing_boundary_.clear();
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
          run({"remove_boundary_marker", json({{"boundary", boundary.name}, {"marker", boundary.markers[k]}}).dump()});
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
  // A new boundary starts empty and in drawing mode; until it has enough markers it is left out of
  // the topology. Its name is the field's, or its kind's.
  ImGui::SetNextItemWidth(170);
  ImGui::InputTextWithHint("##new name", "name (or the kind's)", &new_boundary_name_);
  for (int k = 0; k < 4; ++k) {
    ImGui::SameLine();
    if (!button(fmt::format("+ {}", kinds[k]).c_str())) continue;
    std::string base = new_boundary_name_.empty() ? kinds[k] : new_boundary_name_;
    std::string name = base;
    for (int n = 2; scene_has_boundary(session_->scene(), name); ++n) name = fmt::format("{}_{}", base, n);
    size_t before = session_->scene().boundaries.size();
    run({"add_boundary", json({{"name", name}, {"kind", kinds[k]}, {"markers", json::array()}}).dump()});
    if (session_->scene().boundaries.size() > before) {
      drawing_boundary_ = name;
      new_boundary_name_.clear();
      message("drawing boundary '" + name +
              "': click markers in order; a click on the first marker or Enter ends it, Esc stops");
    }
  }
  ImGui::TextDisabled("Draw: click markers in the viewport in order (loops close by themselves)");
  for (const auto& note : session_->notes())
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%s", ascii_text(note).c_str());
  validation_message();
}

void Studio::validation_message() {
  if (session_->stage_error()) {
    ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 110, 110, 255));
    ImGui::TextWrapped("%s", ascii_text(stage_reason()).c_str());
    ImGui::PopStyleColor();
  } else if (session_->has_topology()) {
    ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.5f, 1.0f), "the boundaries are valid");
  }
}

}  // namespace facewarp
