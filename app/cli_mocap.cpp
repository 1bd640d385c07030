// facewarp mocap: inspect and convert motion-capture takes, and run a scene's animation stage (gap
// filling, head stabilisation, retargeting) with its report.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/cli_support.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "geometry/file_io.h"
#include "geometry/gap_fill.h"
#include "geometry/take_formats.h"
#include "geometry/trc.h"

namespace facewarp {
namespace {

using namespace cli;

int convert_command(const std::vector<std::string>& words) {
  std::string in, out_path, frames;
  CommandLine command_line("mocap convert", "Write a TRC, C3D or CSV take as TRC, C3D or CSV.");
  command_line.positional("IN", in, "the take (.trc, .c3d or .csv)");
  command_line.positional("OUT", out_path, "the file to write (.trc, .c3d or .csv)");
  command_line.option("--frames", frames, "only these frames (the take's frame numbers, inclusive; A:, :B)")
      .value_name("A:B");
  if (auto exit = command_line.parse(words)) return *exit;
  const std::filesystem::path out = out_path;
  const TakeFormat* format = take_format_to_write(out);
  if (!format)
    return command_line.usage_error(fmt::format("{}: the output must be {}", out.string(), take_format_names(true)));
  auto take = load_take_file(in);
  if (!take) return report_error(take.error());
  if (!frames.empty()) {
    auto range = parse_frame_range(frames, take->first_frame, static_cast<int>(take->frames.size()));
    if (!range) return report_error(Error{fmt::format("{}: {}", in, range.error().message)});
    take->frames = std::vector(take->frames.begin() + range->first, take->frames.begin() + range->last + 1);
    take->first_frame += range->first;
  }
  auto saved = format->save(out, *take);
  if (!saved) return report_error(saved.error());
  fmt::print("wrote {} ({} markers, {} frames)\n", out.string(), take->names.size(), take->frames.size());
  return ok;
}

int info_command(const std::vector<std::string>& words) {
  std::string file;
  bool json = false;
  CommandLine command_line("mocap info",
                           "Markers, frames, rate, units and the gaps of each marker of a TRC, C3D or CSV take.");
  command_line.positional("FILE", file, "the take (.trc, .c3d or .csv)");
  command_line.flag("--json", json, "print it as JSON (facewarp-mocap-info)");
  if (auto exit = command_line.parse(words)) return *exit;
  auto take = load_take_file(file);
  if (!take) return report_error(take.error());
  // Gaps: runs of missing samples per marker, before any filling.
  std::vector<Gap> gaps = find_gaps(*take);
  nlohmann::json markers = nlohmann::json::array();
  for (size_t m = 0; m < take->names.size(); ++m) {
    int missing = 0, count = 0, longest = 0;
    nlohmann::json runs = nlohmann::json::array();
    for (const Gap& gap : gaps)
      if (gap.marker == static_cast<int>(m)) {
        missing += gap.frame_count;
        ++count;
        longest = std::max(longest, gap.frame_count);
        runs.push_back({{"first_frame", take->first_frame + gap.first_frame_index}, {"frames", gap.frame_count}});
      }
    markers.push_back({{"name", take->names[m]},
                       {"missing_samples", missing},
                       {"gaps", count},
                       {"longest_gap", longest},
                       {"gap_runs", runs}});
  }
  nlohmann::json report = {{"file", file},
                           {"markers", take->names.size()},
                           {"frames", take->frames.size()},
                           {"first_frame", take->first_frame},
                           {"rate", take->rate},
                           {"units", take->units},
                           {"warnings", take->warnings},
                           {"per_marker", markers}};
  if (json) {
    fmt::print("{}", report_text("mocap-info", report));
    return ok;
  }
  fmt::print("{}: {} markers, {} frames from frame {} at {} Hz ({:.2f} s), units {}\n", file, take->names.size(),
             take->frames.size(), take->first_frame, take->rate,
             take->rate > 0 ? static_cast<double>(take->frames.size()) / take->rate : 0.0, take->units);
  for (const auto& warning : take->warnings) fmt::print("  warning: {}\n", warning);
  for (const auto& marker : markers)
    fmt::print("  {:<24} {:>6} missing samples in {} gap(s), longest {}\n", marker["name"].get<std::string>(),
               marker["missing_samples"].get<int>(), marker["gaps"].get<int>(), marker["longest_gap"].get<int>());
  return ok;
}

int prepare_command(const std::vector<std::string>& words) {
  std::string scene_path;
  std::optional<std::string> report;
  CommandLine command_line(
      "mocap prepare", "The scene's animation stage: gaps filled (and how), head motion removed, markers retargeted.");
  command_line.positional("SCENE", scene_path, "the scene file (.json)");
  command_line
      .option("--report", report,
              "write it all as JSON, with the head transform of every frame "
              "(facewarp-take-report)")
      .value_name("FILE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  auto scene = load_scene(scene_path);
  if (!scene) return report_error(scene.error());
  auto animation = load_scene_animation(*scene);
  if (!animation) return report_error(animation.error());
  fmt::print("{}: {} frames at {} Hz, {} scene markers driven\n", scene->resolve(scene->animation).string(),
             animation->frame_count(), animation->take.rate, animation->take.names.size());
  for (const auto& line : describe_gaps(*animation, *scene)) fmt::print("filled gap: {}\n", line);
  for (const auto& line : describe_clean_up(*animation)) fmt::print("{}\n", line);
  if (!animation->unused.empty())
    fmt::print("take markers that drive no scene marker: {}\n", fmt::join(animation->unused, ", "));
  if (report) {
    auto saved = write_file_atomically(*report, animation_report_json(*animation, *scene));
    if (!saved) return report_error(saved.error());
    fmt::print("wrote {}\n", *report);
  }
  return ok;
}

}  // namespace

std::vector<CliCommand> mocap_commands() {
  return {{"mocap info",
           "  mocap info FILE [--json]\n"
           "      Markers, frames, rate, units and the gaps of each marker of a TRC, C3D or CSV take.\n",
           info_command},
          {"mocap convert",
           "  mocap convert IN OUT.trc|OUT.c3d|OUT.csv\n"
           "      Write a TRC, C3D or CSV take as TRC, C3D or CSV.\n",
           convert_command},
          {"mocap prepare",
           "  mocap prepare SCENE [--report FILE.json]\n"
           "      The scene's animation stage: gaps filled (and how), head motion removed, markers retargeted;\n"
           "      --report writes it all as JSON, with the head transform of every frame.\n",
           prepare_command}};
}

}  // namespace facewarp
