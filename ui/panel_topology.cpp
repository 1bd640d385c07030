// The Topology panel: projection, triangulation mode, mirroring, and the fitted projection's report.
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

void Studio::topology_tab() {
  topology_controls();
  domain_view();
}

void Studio::topology_controls() {
  const Scene& scene = session_->scene();
  static const char* projections[] = {"auto", "cylindrical", "ellipsoidal", "planar"};
  static const char* modes[] = {"conforming", "constrained"};
  int projection = static_cast<int>(scene.projection);
  if (ImGui::Combo("projection", &projection, projections, 4))
    run({"set_projection", json({{"type", projections[projection]}}).dump()});
  int mode = static_cast<int>(scene.topology_mode);
  if (ImGui::Combo("triangulation", &mode, modes, 2)) run({"set_topology_mode", json({{"mode", modes[mode]}}).dump()});
  bool mirror = scene.mirror;
  if (ImGui::Checkbox("mirror the left half", &mirror)) run({"mirror", json({{"enabled", mirror}}).dump()});
  if (button("Rebuild")) run({"rebuild_topology", "{}"});
  validation_message();
  if (!session_->has_topology()) return;
  const SceneTopology& topology = session_->pipeline().topology;
  ImGui::Separator();
  for (const auto& line : topology.projection_report) ImGui::TextWrapped("%s", ascii_text(line).c_str());
  ImGui::Text("%d markers, %zu inserted points, %zu triangles, Euler characteristic %d", topology.topology.marker_count,
              topology.topology.steiner.size(), topology.topology.triangles.size(),
              topology.topology.euler_characteristic());
}

}  // namespace facewarp
