// The Domain window: the 2-D domain of the control topology, and on the Surface panel the control
// edges coloured by their G1 defect (a click selects one).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/mesh_picture.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

namespace {

ImU32 colour_u32(const std::array<int, 3>& c, int alpha = 255) {
  return IM_COL32(c[0], c[1], c[2], alpha);
}

}  // namespace

// The 2-D domain, in the rest of the Topology or Surface panel (so that nothing covers the
// viewport): triangles, boundaries, markers and inserted points; on the Surface panel the control
// edges are coloured by their G1 defect and a click selects one.
void Studio::domain_view() {
  if (!session_->has_topology()) return;
  ImGui::Separator();
  ImGui::TextDisabled("domain (the projection's 2-D plane)");
  const ControlTopology& topology = session_->pipeline().topology.topology;
  ImVec2 origin = ImGui::GetCursorScreenPos(), size = ImGui::GetContentRegionAvail();
  size.y = std::max(size.y, 260.0f);
  size.x = std::max(size.x, 100.0f);
  ImGui::InvisibleButton("domain", size);
  ImDrawList* draw = ImGui::GetWindowDrawList();
  draw->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(25, 27, 30, 255));
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const auto& p : topology.domain_points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  double scale = 0.92 * std::min(size.x / std::max(hi.x - lo.x, 1e-9), size.y / std::max(hi.y - lo.y, 1e-9));
  glm::dvec2 middle = (lo + hi) / 2.0;
  auto at = [&](int v) {
    glm::dvec2 p = topology.domain_points[v];
    return ImVec2(origin.x + size.x / 2 + static_cast<float>((p.x - middle.x) * scale),
                  origin.y + size.y / 2 - static_cast<float>((p.y - middle.y) * scale));
  };
  bool surface_view = active_panel_ == surface_panel && session_->has_surface();
  if (surface_view) {
    const SceneSurface& surface = *session_->pipeline().surface;
    const auto& edges = surface.surface.mesh().edges;
    double worst = std::max(surface.defect.max_macro_edge_degrees, 1e-9);
    for (size_t e = 0; e < edges.size(); ++e) {
      auto c = ramp_colour(surface.defect.per_edge_degrees[e] / worst);
      float thickness = static_cast<int>(e) == selected_edge_ ? 4.0f : 1.5f;
      draw->AddLine(at(edges[e][0]), at(edges[e][1]),
                    static_cast<int>(e) == selected_edge_ ? IM_COL32(255, 255, 60, 255) : colour_u32(c), thickness);
    }
    if (ImGui::IsItemClicked()) {
      ImVec2 mouse = ImGui::GetIO().MousePos;
      double best = 12.0;
      for (size_t e = 0; e < edges.size(); ++e) {
        ImVec2 a = at(edges[e][0]), b = at(edges[e][1]);
        glm::dvec2 pa(a.x, a.y), pb(b.x, b.y), q(mouse.x, mouse.y);
        double t = std::clamp(glm::dot(q - pa, pb - pa) / std::max(glm::dot(pb - pa, pb - pa), 1e-12), 0.0, 1.0);
        double d = glm::length(pa + t * (pb - pa) - q);
        if (d < best) {
          best = d;
          selected_edge_ = static_cast<int>(e);
        }
      }
    }
  } else {
    for (const auto& t : topology.triangles)
      draw->AddTriangle(at(t[0]), at(t[1]), at(t[2]), IM_COL32(120, 125, 135, 255), 1.0f);
  }
  for (size_t b = 0; b < topology.boundary_vertices.size(); ++b) {
    const auto& loop = topology.boundary_vertices[b];
    // The topology's loops are those of the boundaries it was built from (complete ones only).
    const auto& boundaries = session_->pipeline().scene.boundaries;
    bool open = b < boundaries.size() && boundaries[b].kind == BoundaryKind::midline;
    for (size_t k = 0; k + (open ? 1 : 0) < loop.size() && loop.size() > 1; ++k)
      draw->AddLine(at(loop[k]), at(loop[(k + 1) % loop.size()]), IM_COL32(255, 150, 40, 255), 2.0f);
  }
  // Markers the current error names are drawn red.
  std::string error = session_->stage_error() ? session_->stage_error()->message : "";
  for (int v = 0; v < topology.vertex_count(); ++v) {
    bool marker = v < topology.marker_count;
    ImU32 colour = marker ? IM_COL32(120, 255, 140, 255) : IM_COL32(255, 170, 60, 255);
    if (marker && v < static_cast<int>(session_->scene().markers.size()) && !error.empty() &&
        mentions(error, session_->scene().markers[v].name))
      colour = IM_COL32(255, 60, 60, 255);
    draw->AddCircleFilled(at(v), v == selected_marker_ ? 6.0f : 3.0f, colour);
  }
}

}  // namespace facewarp
