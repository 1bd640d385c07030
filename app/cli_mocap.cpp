// facewarp mocap: inspect and convert motion-capture takes.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/cli_support.h"
#include "geometry/c3d.h"
#include "geometry/trc.h"

namespace facewarp {
namespace {

using namespace cli;

Expected<MarkerTake> load_take(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension == ".c3d") return load_c3d(path);
  if (extension == ".trc") return load_trc(path);
  return Error{path.string() + ": unknown take format (expected .trc or .c3d)"};
}

int mocap_command(const std::vector<std::string>& words) {
  const char* usage = "usage: facewarp mocap info FILE [--json] | facewarp mocap convert IN OUT.trc\n";
  if (words.empty()) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  std::vector<std::string> rest(words.begin() + 1, words.end());
  auto arguments = parse_arguments(rest, {}, {"json"});
  if (!arguments) return usage_error;
  if (words[0] == "convert") {
    if (arguments->positional.size() != 2) {
      fmt::print(stderr, "{}", usage);
      return usage_error;
    }
    auto take = load_take(arguments->positional[0]);
    if (!take) return report_error(take.error());
    if (auto saved = save_trc(arguments->positional[1], *take); !saved) return report_error(saved.error());
    fmt::print("wrote {} ({} markers, {} frames)\n", arguments->positional[1], take->names.size(), take->frames.size());
    return ok;
  }
  if (words[0] != "info" || arguments->positional.size() != 1) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  auto take = load_take(arguments->positional[0]);
  if (!take) return report_error(take.error());
  // Gaps: runs of missing samples per marker, before any filling.
  nlohmann::json markers = nlohmann::json::array();
  for (size_t m = 0; m < take->names.size(); ++m) {
    int missing = 0, gaps = 0, longest = 0, run = 0;
    for (const auto& frame : take->frames) {
      if (std::isnan(frame[m].x)) {
        ++missing;
        gaps += run == 0;
        longest = std::max(longest, ++run);
      } else {
        run = 0;
      }
    }
    markers.push_back(
        {{"name", take->names[m]}, {"missing_samples", missing}, {"gaps", gaps}, {"longest_gap", longest}});
  }
  nlohmann::json info = {{"file", arguments->positional[0]},
                         {"markers", take->names.size()},
                         {"frames", take->frames.size()},
                         {"first_frame", take->first_frame},
                         {"rate", take->rate},
                         {"units", take->units},
                         {"per_marker", markers}};
  if (arguments->options.count("json")) {
    fmt::print("{}\n", info.dump(2));
    return ok;
  }
  fmt::print("{}: {} markers, {} frames from frame {} at {} Hz ({:.2f} s), units {}\n", arguments->positional[0],
             take->names.size(), take->frames.size(), take->first_frame, take->rate,
             take->rate > 0 ? static_cast<double>(take->frames.size()) / take->rate : 0.0, take->units);
  for (const auto& marker : markers)
    fmt::print("  {:<24} {:>6} missing samples in {} gap(s), longest {}\n", marker["name"].get<std::string>(),
               marker["missing_samples"].get<int>(), marker["gaps"].get<int>(), marker["longest_gap"].get<int>());
  return ok;
}

}  // namespace

std::vector<CliCommand> mocap_commands() {
  return {{"mocap",
           "  mocap info FILE [--json]\n"
           "      Markers, frames, rate, units and the gaps of each marker of a TRC or C3D take.\n"
           "  mocap convert IN OUT.trc\n"
           "      Write a TRC or C3D take as TRC.\n",
           mocap_command}};
}

}  // namespace facewarp
