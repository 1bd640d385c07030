// The Markers panel: the list, the selected marker's place, rename, delete and mirror pair, and
// the tools that place markers with clicks.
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

void Studio::markers_tab() {
  const Scene& scene = session_->scene();
  ImGui::Checkbox("add on click", &adding_markers_);
  ImGui::SameLine();
  ImGui::Checkbox("mirror", &mirror_mode_);
  ImGui::SetNextItemWidth(200);
  ImGui::InputText("new name", &new_marker_name_);
  if (mirror_mode_) ImGui::TextDisabled("the partner is placed across the mesh's own symmetry plane");
  if (guided_ && !unplaced_template_names().empty())
    ImGui::TextColored(ImVec4(0.4f, 0.9f, 1.0f, 1.0f), "next: %s", unplaced_template_names().front().c_str());
  ImGui::TextDisabled("click a marker to select it, drag it to slide it on the surface");
  if (session_->marker_error()) {
    ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 110, 110, 255));
    ImGui::TextWrapped("%s", ascii_text(session_->marker_error()->message).c_str());
    ImGui::PopStyleColor();
  }
  ImGui::SetNextItemWidth(-1);
  ImGui::InputTextWithHint("##filter", "search markers", &marker_filter_);
  if (ImGui::BeginListBox("##markers", ImVec2(-1, 260))) {
    for (size_t m = 0; m < scene.markers.size(); ++m) {
      const std::string& name = scene.markers[m].name;
      if (!marker_filter_.empty() && name.find(marker_filter_) == std::string::npos) continue;
      if (ImGui::Selectable(name.c_str(), selected_marker_ == static_cast<int>(m)))
        selected_marker_ = static_cast<int>(m);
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
  // The field holds the selected marker's name until it is edited; another selection refills it.
  if (renaming_ != marker.name) {
    renaming_ = marker.name;
    rename_buffer_ = marker.name;
  }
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

}  // namespace facewarp
