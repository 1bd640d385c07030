// What the sub-commands of the command-line tool share: option parsing (CLI11, kept out of this
// header), error reporting, progress lines, JSON reports, running the pipeline with its warnings
// printed.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "app/pipeline.h"
#include "geometry/expected.h"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace facewarp::cli {

constexpr int ok = 0, failed = 1, usage_error = 2;

// One option (or positional argument) of a CommandLine, refined in place:
//   line.option("--threads", threads, "worker threads (0: all)").range(0, 1024);
class OptionSpec {
 public:
  explicit OptionSpec(CLI::Option* option) : option_(option) {}
  OptionSpec& required();
  // One of `words`; --help lists them.
  OptionSpec& choices(const std::vector<std::string>& words);
  // A number from `low` to `high`, both included.
  OptionSpec& range(double low, double high);
  // What --help calls the value ("DIR", "WxH", "A:B") instead of its type.
  OptionSpec& value_name(const std::string& name);
  // A check of the text as given: what is wrong with it, or an empty string.
  OptionSpec& check(std::function<std::string(const std::string&)> check);

 private:
  CLI::Option* option_;
};

// The options and positional arguments of one sub-command. Every command has --help (its usage with
// each option's description and type, exit 0); "--name=value" works as "--name value"; values are
// checked for their type ("'abc' is not a whole number"); unknown options, stray arguments and missing
// required ones are usage errors (exit 2) that name them. Values land in the variables given.
//   std::string scene, out;
//   int threads = 0;
//   CommandLine line("bake", "Play the scene's take through the deformer.");
//   line.positional("SCENE", scene, "the scene file (.json)");
//   line.option("--out", out, "output folder").required().value_name("DIR");
//   if (auto exit = line.parse(words)) return *exit;
class CommandLine {
 public:
  CommandLine(const std::string& command, const std::string& description);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  // Positional arguments, in order; required unless told otherwise (.required() is implied).
  OptionSpec positional(const std::string& name, std::string& value, const std::string& description,
                        bool required = true);
  OptionSpec option(const std::string& name, std::string& value, const std::string& description);
  OptionSpec option(const std::string& name, int& value, const std::string& description);
  OptionSpec option(const std::string& name, double& value, const std::string& description);
  // Options without a default: empty unless given.
  OptionSpec option(const std::string& name, std::optional<std::string>& value, const std::string& description);
  OptionSpec option(const std::string& name, std::optional<int>& value, const std::string& description);
  OptionSpec option(const std::string& name, std::optional<double>& value, const std::string& description);
  // One or more values, up to the next option.
  OptionSpec option(const std::string& name, std::vector<std::string>& values, const std::string& description);
  // Any other value: `set` receives the text once it has passed the option's checks.
  OptionSpec option(const std::string& name, std::function<void(const std::string&)> set,
                    const std::string& description, const std::string& value_name);
  void flag(const std::string& name, bool& value, const std::string& description);

  // Parses `words` (what follows the command's name). nullopt: go on with the values set; otherwise
  // the exit code, after printing the help (0) or what is wrong (2).
  std::optional<int> parse(const std::vector<std::string>& words);
  // Whether an option (or positional argument) was given.
  bool given(const std::string& name) const;
  // Prints "facewarp COMMAND: message" and how to get the help; returns usage_error.
  int usage_error(const std::string& message) const;

 private:
  std::string command_;
  std::unique_ptr<CLI::App> app_;
};

int report_error(const Error& error);

// --size WIDTHxHEIGHT (16..16384 each); `size` keeps its value unless given.
void image_size_option(CommandLine& line, std::pair<int, int>& size);

// --deformer (bids, shell or rbf), which overrides the scene's choice of deformer (its parameters kept),
// and --examples on|off, whether the scene's example shapes correct it (on when the scene has any).
struct DeformerOption {
  std::optional<DeformerKind> kind;
  std::optional<bool> examples;
  DeformerSpec apply(DeformerSpec spec) const {
    if (kind) spec.kind = *kind;
    if (examples) spec.examples = *examples;
    return spec;
  }
};
void deformer_option(CommandLine& line, DeformerOption& option);

// --take FILE and --names FILE.json: another take of the scene's marker set and another name table
// (app/scene_animation.h: use_take); empty unless given.
void take_options(CommandLine& line, std::string& take, std::string& names);

// "a,b,,c" → {"a", "b", "c"}.
std::vector<std::string> split_list(const std::string& text);

// A JSON report as written by the commands: "format" ("facewarp-" + `kind`) and "version" first, then
// the members of `body` (an object), two-space indented, with a final newline.
std::string report_text(const std::string& kind, const nlohmann::json& body);

// How far a long operation is, on stderr. On a terminal one line rewritten in place (carriage return);
// elsewhere (a log file, a farm's scheduler) whole lines such as
//   facewarp: baking frame 12/144 (8%)
// when the percentage has grown, at most one a second, and always the last (100%).
class Progress {
 public:
  explicit Progress(std::string what);  // "baking frame"
  void operator()(int done, int total);
  // Ends the terminal's line if the last count was not shown as done.
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

 private:
  std::string what_;
  bool terminal_;
  bool line_open_ = false;
  int shown_percent_ = -1;
  std::chrono::steady_clock::time_point shown_at_{};
};

// Runs the pipeline, printing its warnings; reports the error and returns nullopt on failure.
std::optional<ScenePipeline> pipeline_or_report(const std::string& scene, Stage last, const BindOptions& options = {},
                                                bool examples = true);

}  // namespace facewarp::cli
