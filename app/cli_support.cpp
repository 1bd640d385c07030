#include "app/cli_support.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include <fmt/format.h>

#include "app/scene_deformer.h"

namespace facewarp::cli {

std::optional<Arguments> parse_arguments(const std::vector<std::string>& words, const std::vector<std::string>& known,
                                         const std::vector<std::string>& flags) {
  Arguments result;
  for (size_t i = 0; i < words.size(); ++i) {
    if (words[i].starts_with("--")) {
      std::string name = words[i].substr(2);
      if (std::find(flags.begin(), flags.end(), name) != flags.end()) {
        result.options[name] = "yes";
        continue;
      }
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        fmt::print(stderr, "facewarp: unknown option '{}'\n", words[i]);
        return std::nullopt;
      }
      if (i + 1 >= words.size()) {
        fmt::print(stderr, "facewarp: option '{}' needs a value\n", words[i]);
        return std::nullopt;
      }
      result.options[name] = words[++i];
    } else {
      result.positional.push_back(words[i]);
    }
  }
  return result;
}

int report_error(const Error& error) {
  fmt::print(stderr, "facewarp: error: {}\n", error.message);
  return failed;
}

std::optional<ScenePipeline> pipeline_or_report(const std::string& scene, Stage last, const BindOptions& options) {
  if (last == Stage::binding) fmt::print(stderr, "facewarp: binding the mesh to the control surface...\n");
  auto pipeline = run_pipeline(scene, last, options);
  if (!pipeline) {
    report_error(pipeline.error());
    return std::nullopt;
  }
  for (const auto& warning : pipeline->warnings) fmt::print(stderr, "facewarp: warning: {}\n", warning);
  return std::move(*pipeline);
}

std::optional<std::pair<int, int>> image_size_option(const Arguments& arguments, std::pair<int, int> fallback) {
  if (!arguments.has("size")) return fallback;
  const std::string& text = arguments.options.at("size");
  int width = 0, height = 0;
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", &width, &x, &height) != 3 || x != 'x' || width < 16 || height < 16 ||
      width > 16384 || height > 16384) {
    fmt::print(stderr, "facewarp: --size takes WIDTHxHEIGHT, 16..16384 each (got '{}')\n", text);
    return std::nullopt;
  }
  return std::pair{width, height};
}

DeformerOption deformer_option(const Arguments& arguments) {
  DeformerOption option;
  if (!arguments.has("deformer")) return option;
  option.kind = parse_deformer_kind(arguments.options.at("deformer"));
  if (!option.kind) {
    fmt::print(stderr, "facewarp: unknown deformer '{}' (expected bids, shell or rbf)\n", arguments.options.at("deformer"));
    option.ok = false;
  }
  return option;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::istringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ','))
    if (!item.empty()) items.push_back(item);
  return items;
}

}  // namespace facewarp::cli
