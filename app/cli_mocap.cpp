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
#include "geometry/c3d.h"
#include "geometry/file_io.h"
#include "geometry/gap_fill.h"
#include "geometry/mocap_csv.h"
#include "geometry/trc.h"

namespace facewarp {
namespace {

using namespace cli;

std::string lower_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

Expected<MarkerTake> load_take(const std::filesystem::path& path) {
  std::string extension = lower_extension(path);
  if (extension == ".c3d") return load_c3d(path);
  if (extension == ".trc") return load_trc(path);
  if (extension == ".csv") return load_csv_take(path);
  return Error{path.string() + ": unknown take format (expected .trc, .c3d or .csv)"};
}

const char* usage =
    "usage: facewarp mocap info FILE [--json] | facewarp mocap convert IN OUT.trc|OUT.csv | "
    "facewarp mocap prepare SCENE [--report FILE.json]\n";

int convert(const Arguments& arguments) {
  if (arguments.positional.size() != 2) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  const std::filesystem::path out = arguments.positional[1];
  std::string extension = lower_extension(out);
  if (extension != ".trc" && extension != ".csv") {
    fmt::print(stderr, "facewarp: {}: the output must be .trc or .csv\n{}", out.string(), usage);
    return usage_error;
  }
  auto take = load_take(arguments.positional[0]);
  if (!take) return report_error(take.error());
  auto saved = extension == ".trc" ? save_trc(out, *take) : save_csv_take(out, *take);
  if (!saved) return report_error(saved.error());
  fmt::print("wrote {} ({} markers, {} frames)\n", out.string(), take->names.size(), take->frames.size());
  return ok;
}

int info(const Arguments& arguments) {
  auto take = load_take(arguments.positional[0]);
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
  nlohmann::json report = {{"file", arguments.positional[0]},
                           {"markers", take->names.size()},
                           {"frames", take->frames.size()},
                           {"first_frame", take->first_frame},
                           {"rate", take->rate},
                           {"units", take->units},
                           {"warnings", take->warnings},
                           {"per_marker", markers}};
  if (arguments.has("json")) {
    fmt::print("{}\n", report.dump(2));
    return ok;
  }
  fmt::print("{}: {} markers, {} frames from frame {} at {} Hz ({:.2f} s), units {}\n", arguments.positional[0],
             take->names.size(), take->frames.size(), take->first_frame, take->rate,
             take->rate > 0 ? static_cast<double>(take->frames.size()) / take->rate : 0.0, take->units);
  for (const auto& warning : take->warnings) fmt::print("  warning: {}\n", warning);
  for (const auto& marker : markers)
    fmt::print("  {:<24} {:>6} missing samples in {} gap(s), longest {}\n", marker["name"].get<std::string>(),
               marker["missing_samples"].get<int>(), marker["gaps"].get<int>(), marker["longest_gap"].get<int>());
  return ok;
}

int prepare(const Arguments& arguments) {
  auto scene = load_scene(arguments.positional[0]);
  if (!scene) return report_error(scene.error());
  auto animation = load_scene_animation(*scene);
  if (!animation) return report_error(animation.error());
  fmt::print("{}: {} frames at {} Hz, {} scene markers driven\n", scene->resolve(scene->animation).string(),
             animation->frame_count(), animation->take.rate, animation->take.names.size());
  for (const auto& line : describe_gaps(*animation, *scene)) fmt::print("filled gap: {}\n", line);
  for (const auto& line : describe_clean_up(*animation)) fmt::print("{}\n", line);
  if (!animation->unused.empty())
    fmt::print("take markers that drive no scene marker: {}\n", fmt::join(animation->unused, ", "));
  if (arguments.has("report")) {
    auto saved = write_file_atomically(arguments.options.at("report"), animation_report_json(*animation, *scene));
    if (!saved) return report_error(saved.error());
    fmt::print("wrote {}\n", arguments.options.at("report"));
  }
  return ok;
}

int mocap_command(const std::vector<std::string>& words) {
  if (words.empty()) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  std::vector<std::string> rest(words.begin() + 1, words.end());
  auto arguments = parse_arguments(rest, {"report"}, {"json"});
  if (!arguments) return usage_error;
  if (words[0] == "convert") return convert(*arguments);
  if (words[0] == "info" && arguments->positional.size() == 1 && !arguments->has("report")) return info(*arguments);
  if (words[0] == "prepare" && arguments->positional.size() == 1 && !arguments->has("json")) return prepare(*arguments);
  fmt::print(stderr, "{}", usage);
  return usage_error;
}

}  // namespace

std::vector<CliCommand> mocap_commands() {
  return {{"mocap",
           "  mocap info FILE [--json]\n"
           "      Markers, frames, rate, units and the gaps of each marker of a TRC, C3D or CSV take.\n"
           "  mocap convert IN OUT.trc|OUT.csv\n"
           "      Write a TRC, C3D or CSV take as TRC or CSV.\n"
           "  mocap prepare SCENE [--report FILE.json]\n"
           "      The scene's animation stage: gaps filled (and how), head motion removed, markers retargeted;\n"
           "      --report writes it all as JSON, with the head transform of every frame.\n",
           mocap_command}};
}

}  // namespace facewarp
