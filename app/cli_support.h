// What the sub-commands of the command-line tool share: option parsing, error reporting, running the
// pipeline with its warnings printed.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "geometry/expected.h"

namespace facewarp::cli {

constexpr int ok = 0, failed = 1, usage_error = 2;

// Options of the form --name value after the positional arguments.
struct Arguments {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
  bool has(const std::string& name) const { return options.count(name) != 0; }
};

// `known` options take a value; `flags` stand alone (and read as "yes"). Prints what is wrong and
// returns nullopt on an unknown option or a missing value.
std::optional<Arguments> parse_arguments(const std::vector<std::string>& words, const std::vector<std::string>& known,
                                         const std::vector<std::string>& flags = {});

int report_error(const Error& error);

// The --size option as WIDTHxHEIGHT (16..16384 each), or `fallback` without one; prints what is wrong
// and returns nullopt on a bad value.
std::optional<std::pair<int, int>> image_size_option(const Arguments& arguments, std::pair<int, int> fallback);

// The --deformer option (bids, shell or rbf), which overrides the scene's choice of deformer (its
// parameters kept). `ok` is false, after printing what is wrong, on an unknown name.
struct DeformerOption {
  bool ok = true;
  std::optional<DeformerKind> kind;
  DeformerSpec apply(DeformerSpec spec) const {
    if (kind) spec.kind = *kind;
    return spec;
  }
};
DeformerOption deformer_option(const Arguments& arguments);

// "a,b,,c" → {"a", "b", "c"}.
std::vector<std::string> split_list(const std::string& text);

// Runs the pipeline, printing its warnings; reports the error and returns nullopt on failure.
std::optional<ScenePipeline> pipeline_or_report(const std::string& scene, Stage last, const BindOptions& options = {});

}  // namespace facewarp::cli
