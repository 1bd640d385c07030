// The Animation panel and the Timeline: the take, playback, the CPU or GPU deformer, wrinkles.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <imgui.h>
#include <imgui_stdlib.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/scene_animation.h"
#include "app/scene_deformer.h"
#include "ui/studio_window.h"

namespace facewarp {

using json = nlohmann::json;

void Studio::animation_tab() {
  live_section();
  take_section();
  wrinkles_section();
  name_table();
}

// Live: listen to an OSC stream (docs/MOCAP.md, "Live streams"), its figures as they come, and the
// retargeting's neutral taken again from the next frame.
void Studio::live_section() {
  const auto status = session_->live_status();
  if (!status) {
    ImGui::SetNextItemWidth(200);
    ImGui::InputText("##live", &live_url_);
    ImGui::SameLine();
    if (button("Listen")) run({"listen", json({{"url", live_url_}}).dump()});
    return;
  }
  ImGui::Text("live: osc.udp://:%d, %.0f frames/s", status->port, status->rate);
  ImGui::SameLine();
  if (button("Stop listening")) run({"stop_listening", ""});
  ImGui::SameLine();
  if (button("Take neutral")) run({"take_neutral", ""});
  if (status->recording.empty()) {
    ImGui::SetNextItemWidth(200);
    ImGui::InputText("##record", &live_record_path_);
    ImGui::SameLine();
    if (button("Record")) run({"record_live", json({{"path", live_record_path_}}).dump()});
  } else {
    ImGui::Text("recording %s: %zu frames", ascii_text(status->recording).c_str(), status->recorded);
    ImGui::SameLine();
    if (button("Stop and save")) run({"stop_recording", ""});
  }
  if (status->frames == 0) {
    ImGui::TextDisabled("no frame yet");
    return;
  }
  std::vector<double> latencies(live_latencies_.begin(), live_latencies_.end());
  std::sort(latencies.begin(), latencies.end());
  auto at = [&](double share) {
    return latencies.empty()
               ? 0.0
               : 1000.0 * latencies[static_cast<size_t>(share * static_cast<double>(latencies.size() - 1))];
  };
  ImGui::TextWrapped(
      "frame %d (neutral %d): %ld received, %ld not shown (newer came), %ld late or repeated, %ld malformed",
      status->shown, status->neutral, status->frames, status->skipped, status->out_of_order, status->malformed);
  ImGui::TextWrapped("latency, arrival to screen: median %.1f ms, 99th percentile %.1f ms (%zu frames)", at(0.5),
                     at(0.99), latencies.size());
  if (!status->missing.empty())
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%zu markers missing this frame (filled): %s",
                       status->missing.size(), ascii_text(fmt::format("{}", fmt::join(status->missing, ", "))).c_str());
  for (const auto& warning : status->warnings)
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%s", ascii_text(warning).c_str());
  if (!status->unused.empty())
    ImGui::TextWrapped(
        "%s",
        ascii_text(fmt::format("stream markers the scene does not use: {}", fmt::join(status->unused, ", "))).c_str());
  if (!status->unknown_addresses.empty())
    ImGui::TextWrapped("%s", ascii_text(fmt::format("messages to other addresses, ignored: {}",
                                                    fmt::join(status->unknown_addresses, ", ")))
                                 .c_str());
  if (!status->problem.empty())
    ImGui::TextColored(ImVec4(1.0f, 0.4f, 0.3f, 1.0f), "%s", ascii_text(status->problem).c_str());
}

// The mapping editor: the take's markers beside the scene's, each pair with its distance once the two
// layouts are aligned, editable before the take loads: pick a take marker (a click, or up and down), then
// the scene marker it is to drive; Unpair; Suggest by position pairs the take again by place; the table
// can be saved for every take of the marker set.
void Studio::name_table() {
  const Scene& scene = session_->scene();
  if (scene.animation.empty()) return;
  ImGui::Separator();
  auto rows = session_->take_table();
  if (!rows) {
    ImGui::TextWrapped("name table: %s", rows.error().message.c_str());
    return;
  }
  const int paired =
      static_cast<int>(std::count_if(rows->begin(), rows->end(), [](const auto& r) { return !r.scene.empty(); }));
  ImGui::SetNextItemOpen(true, ImGuiCond_Once);
  if (!ImGui::TreeNode("names", "name table: %d of %zu take markers drive scene markers", paired, rows->size())) return;
  const std::string file_key = scene.animation_format;
  const AnimationSpec& options = scene.animation_options;
  // The table with take marker `take` driving `target` (none: empty), every other entry kept unless it
  // claimed `target`.
  auto pair = [&](const std::string& take, const std::string& target) {
    json names = json::array();
    for (const auto& entry : options.names)
      if (entry[0] != take && entry[1] != target) names.push_back({entry[0], entry[1]});
    if (!target.empty()) names.push_back({take, target});
    run({"set_animation", json({{file_key, scene.animation}, {"names", names}}).dump()});
  };
  if (button("Suggest by position")) run({"attach_take", json({{"path", scene.animation}}).dump()});
  ImGui::SameLine();
  if (button("Add unpaired markers")) run({"add_take_markers", ""});
  ImGui::SameLine();
  if (button("Markers from the take")) run({"markers_from_take", ""});
  if (selected_take_ >= static_cast<int>(rows->size())) selected_take_ = -1;
  ImGui::BeginDisabled(selected_take_ < 0);
  if (button("Unpair")) pair((*rows)[static_cast<size_t>(selected_take_)].take, "");
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(180);
  ImGui::InputTextWithHint("##table_file", "name table file", &table_path_);
  record("name table file");
  ImGui::SameLine();
  ImGui::BeginDisabled(table_path_.empty());
  if (button("Save table")) run({"save_name_table", json({{"path", table_path_}}).dump()});
  ImGui::EndDisabled();
  if (!options.names_file.empty()) ImGui::TextDisabled("the table is the file %s", options.names_file.c_str());

  // The take's rows carry their pair and distance: they get the wider column.
  const float room = ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x;
  const float wide = 0.6f * room, narrow = room - wide;
  const std::string& units = scene.units;
  auto matches = [](const std::string& name, const std::string& filter) {
    if (filter.empty()) return true;
    auto lower = [](std::string text) {
      std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
      return text;
    };
    return lower(name).find(lower(filter)) != std::string::npos;
  };
  ImGui::BeginGroup();
  ImGui::SetNextItemWidth(wide);
  ImGui::InputTextWithHint("##take_filter", "filter take markers", &take_filter_);
  ImGui::BeginChild("take markers", ImVec2(wide, 260), true);
  if (ImGui::IsWindowFocused() && !rows->empty()) {  // up and down walk the take's markers
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_DownArrow)))
      selected_take_ = std::min<int>(selected_take_ + 1, static_cast<int>(rows->size()) - 1);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_UpArrow))) selected_take_ = std::max(selected_take_ - 1, 0);
  }
  for (size_t t = 0; t < rows->size(); ++t) {
    const auto& row = (*rows)[t];
    if (!matches(row.take, take_filter_) && !matches(row.scene, take_filter_)) continue;
    const std::string label = row.scene.empty() ? fmt::format("{}  (unpaired)", row.take)
                              : std::isnan(row.distance)
                                  ? fmt::format("{}  -> {}", row.take, row.scene)
                                  : fmt::format("{}  -> {}  {}", row.take, row.scene, length_text(row.distance, units));
    ImGui::PushID(static_cast<int>(t));
    if (ImGui::Selectable(label.c_str(), selected_take_ == static_cast<int>(t))) selected_take_ = static_cast<int>(t);
    if (selected_take_ == static_cast<int>(t) && ImGui::IsWindowFocused()) ImGui::SetScrollHereY();
    record("take marker " + row.take);
    ImGui::PopID();
  }
  ImGui::EndChild();
  ImGui::EndGroup();
  ImGui::SameLine();
  ImGui::BeginGroup();
  ImGui::SetNextItemWidth(narrow);
  ImGui::InputTextWithHint("##scene_filter", "filter scene markers", &scene_filter_);
  ImGui::BeginChild("scene markers", ImVec2(narrow, 260), true);
  std::map<std::string, std::string> driver;
  for (const auto& row : *rows)
    if (!row.scene.empty()) driver[row.scene] = row.take;
  for (const auto& marker : scene.markers) {
    if (!matches(marker.name, scene_filter_)) continue;
    auto found = driver.find(marker.name);
    const std::string label =
        found == driver.end() ? marker.name : fmt::format("{}  <- {}", marker.name, found->second);
    const bool target = selected_take_ >= 0 && (*rows)[static_cast<size_t>(selected_take_)].scene == marker.name;
    if (ImGui::Selectable(label.c_str(), target) && selected_take_ >= 0) {
      pair((*rows)[static_cast<size_t>(selected_take_)].take, marker.name);
      selected_take_ = std::min<int>(selected_take_ + 1, static_cast<int>(rows->size()) - 1);
    }
    record("scene marker " + marker.name);
  }
  ImGui::EndChild();
  ImGui::EndGroup();
  ImGui::TextDisabled(selected_take_ < 0 ? "pick a take marker, then the scene marker it drives"
                                         : "now the scene marker it drives (or Unpair)");
  ImGui::TreePop();
}

void Studio::wrinkles_section() {
  ImGui::Separator();
  ImGui::TextUnformatted("Wrinkles");
  if (wrinkle_info_.empty())
    ImGui::TextDisabled(session_->scene().wrinkle_model.empty() ? "no wrinkle model" : "the model is not loaded");
  else
    ImGui::Text("model %s", wrinkle_info_.c_str());
  if (wrinkle_path_.empty()) wrinkle_path_ = session_->scene().wrinkle_model;
  ImGui::SetNextItemWidth(220);
  ImGui::InputTextWithHint("##wrinkle_model", "wrinkles fit folder", &wrinkle_path_);
  ImGui::SameLine();
  if (button("Set model")) run({"set_wrinkle_model", json({{"path", wrinkle_path_}}).dump()});
  ImGui::BeginDisabled(wrinkle_info_.empty());
  ImGui::Checkbox("wrinkles on", &settings_.wrinkles);
  ImGui::EndDisabled();
  bool compression = shading_ == 4;
  if (ImGui::Checkbox("show compression", &compression)) {
    shading_ = compression ? 4 : 0;
    apply_shading_colours();
  }
}

void Studio::take_section() {
  const Scene& scene = session_->scene();
  // Attaching a take: its file; the names are matched automatically and shown as an editable table.
  if (take_path_.empty()) take_path_ = scene.animation;
  ImGui::SetNextItemWidth(260);
  ImGui::InputTextWithHint("##take", "TRC, C3D or CSV take", &take_path_);
  record("take file");
  ImGui::SameLine();
  if (button("Attach take") && !take_path_.empty()) run({"attach_take", json({{"path", take_path_}}).dump()});
  if (scene.animation.empty()) {
    ImGui::TextDisabled("the scene has no take");
    return;
  }
  const AnimationSpec& options = scene.animation_options;
  bool stabilise = options.stabilise.has_value(), retarget = options.retarget.has_value();
  std::string file_key = scene.animation_format;
  if (ImGui::Checkbox("stabilise the head", &stabilise))
    run({"set_animation", json({{file_key, scene.animation}, {"stabilise", stabilise}}).dump()});
  if (stabilise && options.stabilise && session_->animation()) {
    // The stable markers: ticked ones, or by name when none is (forehead, temples, nose bridge).
    const auto& names = session_->animation()->performer.names;
    std::vector<std::string> stable = options.stabilise->markers;
    if (ImGui::TreeNode("stable", "stable markers: %s",
                        stable.empty() ? "by name" : fmt::format("{}", stable.size()).c_str())) {
      for (const auto& name : names) {
        bool ticked = std::find(stable.begin(), stable.end(), name) != stable.end();
        if (ImGui::Checkbox(name.c_str(), &ticked)) {
          if (ticked)
            stable.push_back(name);
          else
            std::erase(stable, name);
          json value = json::object();
          if (!stable.empty()) value["markers"] = stable;
          if (options.stabilise->reference_frame) value["reference_frame"] = *options.stabilise->reference_frame;
          run({"set_animation", json({{file_key, scene.animation}, {"stabilise", value}}).dump()});
        }
      }
      ImGui::TreePop();
    }
  }
  if (ImGui::Checkbox("retarget (performer to model)", &retarget))
    run({"set_animation", json({{file_key, scene.animation}, {"retarget", retarget}}).dump()});
  if (retarget && options.retarget) {
    int neutral = options.retarget->neutral_frame.value_or(0);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    if (ImGui::InputInt("neutral frame", &neutral) && neutral > 0)
      run({"set_animation", json({{file_key, scene.animation}, {"retarget", {{"neutral_frame", neutral}}}}).dump()});
  }
  if (!session_->animation()) {
    if (button("Load take")) run({"load_animation", "{}"});
    return;
  }
  const SceneAnimation& animation = *session_->animation();
  for (const auto& warning : animation.warnings)
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%s", ascii_text(warning).c_str());
  for (const auto& left_out : animation.performer.warnings)
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%s", ascii_text(left_out).c_str());
  const auto& take = session_->animation()->take;
  ImGui::Text("%zu frames at %.0f Hz, %zu markers", take.frames.size(), take.rate, take.names.size());
  if (!session_->animation()->filled.empty())
    ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%zu gaps filled", session_->animation()->filled.size());
  ImGui::Checkbox("show take", &show_take_);
  // The scene's deformer (an undoable scene edit): BIDS and the shell run in the vertex shader (or on the
  // CPU without the GPU deformer), RBF on the CPU with its results uploaded per frame.
  const auto chosen = std::find(deformer_kinds.begin(), deformer_kinds.end(), scene.deformer.kind);
  int kind = static_cast<int>(chosen - deformer_kinds.begin());
  std::array<const char*, deformer_kinds.size()> kinds{};
  for (size_t k = 0; k < kinds.size(); ++k) kinds[k] = to_string(deformer_kinds[k]);
  ImGui::SetNextItemWidth(120);
  if (ImGui::Combo("deformer", &kind, kinds.data(), static_cast<int>(kinds.size())) &&
      deformer_kinds[static_cast<size_t>(kind)] != scene.deformer.kind)
    run({"set_deformer", json({{"deformer", kinds[static_cast<size_t>(kind)]}}).dump()});
  if (scene.deformer.kind != DeformerKind::rbf) ImGui::Checkbox("GPU deformer", &use_gpu_);
  // The scene's example shapes: set from a folder or file, on or off (compare the deformer alone), and this
  // frame's weights.
  if (examples_path_.empty() && scene.examples.meshes.size() == 1) examples_path_ = scene.examples.meshes[0];
  ImGui::SetNextItemWidth(220);
  ImGui::InputTextWithHint("##examples", "example shapes: folder or file", &examples_path_);
  ImGui::SameLine();
  if (button("Set examples"))
    run({"set_examples",
         json({{"meshes", examples_path_.empty() ? json::array() : json::array({examples_path_})}}).dump()});
  if (!scene.examples.meshes.empty()) {
    bool examples = scene.deformer.examples;
    if (ImGui::Checkbox("example shapes", &examples))
      run({"set_deformer", json({{"deformer", kinds[kind]}, {"examples", examples}}).dump()});
    if (show_take_ && shown_examples_) {
      const ExampleFrame& shown = *shown_examples_;
      const auto& names = shown_example_names_;
      std::vector<size_t> order(shown.weights.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return std::abs(shown.weights[a]) > std::abs(shown.weights[b]); });
      std::string top;
      for (size_t k = 0; k < std::min<size_t>(3, order.size()) && k < names.size(); ++k)
        top += fmt::format("{}{} {:.2f}", k ? ", " : "", names[order[k]], shown.weights[order[k]]);
      ImGui::TextWrapped("gate %.2f, inside %.2f (explained %.0f%%): %s", shown.gate, shown.inside_gate,
                         100.0 * shown.explained, ascii_text(top).c_str());
    }
    // Why the examples do nothing on this frame, and what to do about it.
    example_advice_.clear();
    if (show_take_ && shown_examples_ && shown_example_choice_ && shown_examples_->explained > 0.0 &&
        shown_examples_->gate <= 0.0 && shown_examples_->inside_gate <= 0.0)
      example_advice_ = fmt::format(
          "Not applied on this frame: the examples explain {:.0f} % of the markers' motion, and the gate opens "
          "from {:.0f} %. Fix a lower gate below to apply them anyway (unseen poses may get worse), or add "
          "examples nearer this take.",
          100.0 * shown_examples_->explained,
          100.0 * std::min(shown_example_choice_->gate[0], shown_example_choice_->inside_gate[0]));
    if (!example_advice_.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.8f, 0.3f, 1.0f));
      ImGui::TextWrapped("%s", example_advice_.c_str());
      ImGui::PopStyleColor();
    }
    example_settings(scene);
  }
  if (!deformer_status_.empty()) ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "%s", deformer_status_.c_str());
  if (context_.software())
    ImGui::Text("viewport %.2f ms (software renderer)", cpu_ms_);
  else
    ImGui::Text("viewport: CPU %.2f ms, GPU %.2f ms", cpu_ms_, gpu_timer_.last_ms());
}

// The example shapes' ridge and gates: each chosen by leave-one-out (the default) or fixed, set on Apply
// (an undoable scene edit, like any other).
void Studio::example_settings(const Scene& scene) {
  const bool open = ImGui::TreeNode("Example settings");
  record("Example settings");
  if (!open) return;
  const ExamplesSpec& spec = scene.examples;
  const ExampleShapeReport* chosen = shown_example_choice_ ? &*shown_example_choice_ : nullptr;
  if (example_settings_for_ != spec) {  // the scene's settings changed (or are shown for the first time)
    example_settings_for_ = spec;
    fix_ridge_ = spec.ridge.has_value();
    fix_gate_ = spec.gate.has_value();
    fix_inside_gate_ = spec.inside_gate.has_value();
    if (spec.ridge) ridge_edit_ = *spec.ridge;
    for (int k = 0; k < 2; ++k) {
      if (spec.gate) gate_edit_[k] = static_cast<float>((*spec.gate)[k]);
      if (spec.inside_gate) inside_gate_edit_[k] = static_cast<float>((*spec.inside_gate)[k]);
    }
  }
  // Ticking "fixed" starts from what leave-one-out chose.
  if (ImGui::Checkbox("fixed ridge", &fix_ridge_) && fix_ridge_ && chosen && !spec.ridge) ridge_edit_ = chosen->ridge;
  record("fixed ridge");
  if (fix_ridge_) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(100);
    ImGui::InputDouble("##ridge", &ridge_edit_, 0.0, 0.0, "%g");
    ridge_edit_ = std::clamp(ridge_edit_, 0.0, 1e6);
  }
  auto gate_row = [&](const char* label, bool& fixed, float* edit, const std::optional<std::array<double, 2>>& given,
                      const std::array<double, 2>* now) {
    if (ImGui::Checkbox(label, &fixed) && fixed && now && !given)
      for (int k = 0; k < 2; ++k) edit[k] = static_cast<float>((*now)[k]);
    record(label);
    if (!fixed) return;
    ImGui::SameLine();
    ImGui::SetNextItemWidth(180);
    ImGui::DragFloatRange2((std::string("##") + label).c_str(), &edit[0], &edit[1], 0.002f, 0.0f, 1.0f, "%.3f");
  };
  gate_row("fixed gate", fix_gate_, gate_edit_, spec.gate, chosen ? &chosen->gate : nullptr);
  gate_row("fixed inside gate", fix_inside_gate_, inside_gate_edit_, spec.inside_gate,
           chosen ? &chosen->inside_gate : nullptr);
  if (chosen)
    ImGui::TextDisabled("in use: ridge %g, gate [%.3f, %.3f], inside [%.3f, %.3f]", chosen->ridge, chosen->gate[0],
                        chosen->gate[1], chosen->inside_gate[0], chosen->inside_gate[1]);
  if (button("Apply settings")) {
    // The gates as edited in single precision, to the 1e-4 the scene file shows them to.
    auto gate = [](const float* edit) {
      return json{std::round(edit[0] * 1e4) / 1e4, std::round(edit[1] * 1e4) / 1e4};
    };
    json arguments = {{"meshes", spec.meshes}};
    if (fix_ridge_) arguments["ridge"] = ridge_edit_;
    if (fix_gate_) arguments["gate"] = gate(gate_edit_);
    if (fix_inside_gate_) arguments["inside_gate"] = gate(inside_gate_edit_);
    run({"set_examples", arguments.dump()});
  }
  ImGui::TreePop();
}

void Studio::timeline_window() {
  if (!session_->animation()) return;
  ImGui::SetNextWindowPos(ImVec2(560, static_cast<float>(height_) - 110), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(static_cast<float>(width_) - 570, 80), ImGuiCond_FirstUseEver);
  ImGui::Begin("Timeline");
  if (button(playing_ ? "Pause" : "Play")) run({"play", playing_ ? R"({"playing": false})" : "{}"});
  ImGui::SameLine();
  ImGui::Checkbox("loop", &loop_);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(100);
  ImGui::SliderFloat("speed", &speed_, 0.1f, 2.0f, "%.2fx");
  ImGui::SameLine();
  int frame = session_->frame();
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderInt("##frame", &frame, 0, session_->animation()->frame_count() - 1)) {
    session_->set_frame(frame);
    show_take_ = true;
  }
  // Filled gaps drawn under the slider.
  ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  ImDrawList* draw = ImGui::GetWindowDrawList();
  double count = std::max(1, session_->animation()->frame_count() - 1);
  for (const auto& gap : session_->animation()->filled) {
    float x0 = lo.x + static_cast<float>(gap.gap.first_frame_index / count) * (hi.x - lo.x);
    float x1 = lo.x + static_cast<float>((gap.gap.first_frame_index + gap.gap.frame_count - 1) / count) * (hi.x - lo.x);
    draw->AddRectFilled(ImVec2(x0, hi.y), ImVec2(std::max(x1, x0 + 2), hi.y + 4), IM_COL32(255, 190, 60, 255));
  }
  ImGui::End();
}

}  // namespace facewarp
