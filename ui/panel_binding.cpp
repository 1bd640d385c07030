// The Binding panel: bind (on its own thread), counts per status, the singular and outside
// vertices, the medial-surface approximation, and the region to bind.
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

void Studio::binding_tab() {
  if (button("Bind")) start_binding();
  ImGui::SameLine();
  if (session_->scene().region.empty()) {
    ImGui::TextUnformatted("region: every vertex");
  } else {
    const std::vector<bool>& in_region = session_->region();
    ImGui::TextWrapped("region: %zu of %zu vertices (Setup: inside the mask, painted or listed)",
                       static_cast<size_t>(std::count(in_region.begin(), in_region.end(), true)), in_region.size());
  }
  validation_message();
  if (!session_->has_binding()) {
    ImGui::TextDisabled("not bound yet");
    return;
  }
  const Binding& binding = session_->pipeline().binding->binding;
  ImGui::Text("bound in %.0f ms", 1000.0 * session_->last_bind_seconds());
  static const char* names[] = {"bound", "outside the coverage", "singular", "rigid"};
  for (int s = 0; s < 4; ++s) ImGui::BulletText("%s: %d", names[s], binding.counts[s]);
  if (ImGui::Checkbox("medial-surface approximation", &show_medial_) && show_medial_) compute_medial();
  static const char* filters[] = {"singular and outside", "singular", "outside the coverage"};
  ImGui::SetNextItemWidth(200);
  ImGui::Combo("vertices (click to frame)", &status_filter_, filters, 3);
  if (ImGui::BeginListBox("##vertices", ImVec2(-1, 220))) {
    int shown = 0;
    for (size_t v = 0; v < binding.vertices.size() && shown < 500; ++v) {
      BindStatus status = binding.vertices[v].status;
      if (status != BindStatus::singular && status != BindStatus::outside) continue;
      if ((status_filter_ == 1 && status != BindStatus::singular) ||
          (status_filter_ == 2 && status != BindStatus::outside))
        continue;
      ++shown;
      std::string label = fmt::format("{} {}", v, to_string(status));
      if (ImGui::Selectable(label.c_str())) run({"frame_vertex", json({{"vertex", v}}).dump()});
    }
    ImGui::EndListBox();
  }
}

}  // namespace facewarp
