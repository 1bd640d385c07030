// The Surface panel: the G1 defect and the selected edge curve's offsets.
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

void Studio::surface_tab() {
  surface_controls();
  domain_view();
}

void Studio::surface_controls() {
  if (!session_->has_surface()) {
    validation_message();
    return;
  }
  const SceneSurface& surface = *session_->pipeline().surface;
  const Scene& scene = session_->scene();
  ImGui::Text("G1 defect: %.2f deg at most across control edges (%.2g inside patches)",
              surface.defect.max_macro_edge_degrees, surface.defect.max_split_edge_degrees);
  ImGui::TextDisabled("click an edge in the domain view, then drag its handles in the viewport");
  if (button("Reset all offsets")) run({"reset_edge_offsets", "{}"});
  const ControlMesh& mesh = surface.surface.mesh();
  if (selected_edge_ < 0 || selected_edge_ >= static_cast<int>(mesh.edges.size())) return;
  const auto& edge = mesh.edges[selected_edge_];
  ImGui::Separator();
  ImGui::Text("edge %d: G1 defect %.2f deg", selected_edge_, surface.defect.per_edge_degrees[selected_edge_]);
  if (edge[0] >= mesh.marker_count || edge[1] >= mesh.marker_count) {
    ImGui::TextWrapped("this edge ends on an inserted point: its curve follows its parent segment");
    return;
  }
  for (int end = 0; end < 2; ++end) {
    const std::string& from = scene.markers[edge[end]].name;
    const std::string& to = scene.markers[edge[1 - end]].name;
    EdgeOffset offset = surface.offsets.empty() ? EdgeOffset{} : surface.offsets[selected_edge_][end];
    float values[2] = {static_cast<float>(offset.along), static_cast<float>(offset.across)};
    ImGui::PushID(end);
    ImGui::Text("at %s (towards %s)", from.c_str(), to.c_str());
    if (ImGui::DragFloat2("along, across", values, 0.002f, -0.5f, 0.5f, "%.3f"))
      preview(
          {"set_edge_offset", json({{"from", from}, {"to", to}, {"along", values[0]}, {"across", values[1]}}).dump()});
    if (ImGui::IsItemDeactivatedAfterEdit()) session_->stack().commit();
    ImGui::SameLine();
    if (ImGui::SmallButton("reset")) run({"reset_edge_offsets", json({{"from", from}, {"to", to}}).dump()});
    ImGui::PopID();
  }
}

}  // namespace facewarp
