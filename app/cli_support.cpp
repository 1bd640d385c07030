#include "app/cli_support.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/scene_deformer.h"

namespace facewarp::cli {
namespace {

std::string whole_number_error(const std::string& text) {
  long long value = 0;
  const char* end = text.data() + text.size();
  auto [used, error] = std::from_chars(text.data(), end, value);
  if (error == std::errc::result_out_of_range) return fmt::format("'{}' is too large", text);
  if (text.empty() || error != std::errc() || used != end) return fmt::format("'{}' is not a whole number", text);
  return {};
}

std::string number_error(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) return fmt::format("'{}' is not a number", text);
  return {};
}

CLI::Validator text_check(std::function<std::string(const std::string&)> check) {
  return CLI::Validator([check = std::move(check)](std::string& text) { return check(text); }, "", "");
}

}  // namespace

OptionSpec& OptionSpec::required() {
  option_->required();
  return *this;
}

OptionSpec& OptionSpec::choices(const std::vector<std::string>& words) {
  option_->check(CLI::IsMember(words));
  return *this;
}

OptionSpec& OptionSpec::range(double low, double high) {
  option_->check(CLI::Range(low, high));
  return *this;
}

OptionSpec& OptionSpec::value_name(const std::string& name) {
  option_->type_name(name);
  return *this;
}

OptionSpec& OptionSpec::check(std::function<std::string(const std::string&)> check) {
  option_->check(text_check(std::move(check)));
  return *this;
}

CommandLine::CommandLine(const std::string& command, const std::string& description)
    : command_(command), app_(std::make_unique<CLI::App>(description, "facewarp " + command)) {
  // Unknown words are collected and reported by parse, which names them.
  app_->allow_extras();
}

CommandLine::~CommandLine() = default;

OptionSpec CommandLine::positional(const std::string& name, std::string& value, const std::string& description,
                                   bool required) {
  CLI::Option* option = app_->add_option(name, value, description);
  if (required) option->required();
  return OptionSpec(option);
}

OptionSpec CommandLine::option(const std::string& name, std::string& value, const std::string& description) {
  CLI::Option* option = app_->add_option(name, value, description);
  if (!value.empty()) option->capture_default_str();
  return OptionSpec(option);
}

OptionSpec CommandLine::option(const std::string& name, int& value, const std::string& description) {
  return OptionSpec(
      app_->add_option(name, value, description)->check(text_check(whole_number_error))->capture_default_str());
}

OptionSpec CommandLine::option(const std::string& name, double& value, const std::string& description) {
  return OptionSpec(app_->add_option(name, value, description)->check(text_check(number_error))->capture_default_str());
}

OptionSpec CommandLine::option(const std::string& name, std::optional<std::string>& value,
                               const std::string& description) {
  return OptionSpec(app_->add_option_function<std::string>(
      name, [&value](const std::string& text) { value = text; }, description));
}

OptionSpec CommandLine::option(const std::string& name, std::optional<int>& value, const std::string& description) {
  return OptionSpec(app_->add_option_function<int>(
                            name, [&value](const int& number) { value = number; }, description)
                        ->check(text_check(whole_number_error)));
}

OptionSpec CommandLine::option(const std::string& name, std::optional<double>& value, const std::string& description) {
  return OptionSpec(app_->add_option_function<double>(
                            name, [&value](const double& number) { value = number; }, description)
                        ->check(text_check(number_error)));
}

OptionSpec CommandLine::option(const std::string& name, std::vector<std::string>& values,
                               const std::string& description) {
  return OptionSpec(app_->add_option(name, values, description));
}

OptionSpec CommandLine::option(const std::string& name, std::function<void(const std::string&)> set,
                               const std::string& description, const std::string& value_name) {
  return OptionSpec(app_->add_option_function<std::string>(name, std::move(set), description)->type_name(value_name));
}

void CommandLine::flag(const std::string& name, bool& value, const std::string& description) {
  app_->add_flag(name, value, description);
}

std::optional<int> CommandLine::parse(const std::vector<std::string>& words) {
  std::vector<std::string> reversed(words.rbegin(), words.rend());  // as CLI11 takes them
  try {
    app_->parse(reversed);
  } catch (const CLI::CallForHelp&) {
    fmt::print("{}", app_->help());
    return ok;
  } catch (const CLI::ParseError& error) {
    return usage_error(error.what());
  }
  for (const std::string& extra : app_->remaining()) {
    if (extra.starts_with("-"))
      return usage_error(fmt::format("unknown option '{}'", extra.substr(0, extra.find('='))));
    return usage_error(fmt::format("unexpected argument '{}'", extra));
  }
  return std::nullopt;
}

bool CommandLine::given(const std::string& name) const {
  return app_->count(name) > 0;
}

int CommandLine::usage_error(const std::string& message) const {
  fmt::print(stderr, "facewarp {}: {}\nRun 'facewarp {} --help' for its options.\n", command_, message, command_);
  return cli::usage_error;
}

int report_error(const Error& error) {
  fmt::print(stderr, "facewarp: error: {}\n", error.message);
  return failed;
}

std::optional<ScenePipeline> pipeline_or_report(const std::string& scene, Stage last, const BindOptions& options,
                                                bool examples) {
  if (last == Stage::binding) fmt::print(stderr, "facewarp: binding the mesh to the control surface...\n");
  auto pipeline = run_pipeline(scene, last, options, examples);
  if (!pipeline) {
    report_error(pipeline.error());
    return std::nullopt;
  }
  for (const auto& warning : pipeline->warnings) fmt::print(stderr, "facewarp: warning: {}\n", warning);
  return std::move(*pipeline);
}

namespace {

std::optional<std::pair<int, int>> parse_image_size(const std::string& text) {
  int width = 0, height = 0;
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", &width, &x, &height) != 3 || x != 'x' || width < 16 || height < 16 ||
      width > 16384 || height > 16384)
    return std::nullopt;
  return std::pair{width, height};
}

}  // namespace

void image_size_option(CommandLine& line, std::pair<int, int>& size) {
  line.option(
          "--size", [&size](const std::string& text) { size = *parse_image_size(text); },
          fmt::format("image size in pixels (default {}x{})", size.first, size.second), "WxH")
      .check([](const std::string& text) {
        return parse_image_size(text) ? std::string()
                                      : fmt::format("takes WIDTHxHEIGHT, 16..16384 each (got '{}')", text);
      });
}

void take_options(CommandLine& line, std::string& take, std::string& names) {
  line.option("--take", take,
              "another take of the scene's marker set instead of the scene's (its name table, clean-up and "
              "retargeting kept)")
      .value_name("FILE");
  line.option("--names", names, "the take's name table from this file instead of the scene's").value_name("FILE.json");
}

void deformer_option(CommandLine& line, DeformerOption& option) {
  line.option(
          "--deformer", [&option](const std::string& text) { option.kind = parse_deformer_kind(text); },
          "the deformer instead of the scene's (its parameters kept)", deformer_names("|"))
      .check([](const std::string& text) {
        return parse_deformer_kind(text) ? std::string()
                                         : fmt::format("unknown deformer '{}' (expected {})", text, deformer_names());
      });
  line.option(
          "--examples", [&option](const std::string& text) { option.examples = text == "on"; },
          "whether the scene's example shapes correct the deformer (default: on when it has any)", "on|off")
      .check([](const std::string& text) {
        return text == "on" || text == "off" ? std::string() : fmt::format("takes on or off (got '{}')", text);
      });
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::istringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ','))
    if (!item.empty()) items.push_back(item);
  return items;
}

std::string report_text(const std::string& kind, const nlohmann::json& body) {
  nlohmann::ordered_json report = {{"format", "facewarp-" + kind}, {"version", 1}};
  for (const auto& [key, value] : body.items()) report[key] = value;
  return report.dump(2) + "\n";
}

Progress::Progress(std::string what) : what_(std::move(what)), terminal_(::isatty(::fileno(stderr)) != 0) {}

void Progress::operator()(int done, int total) {
  if (total <= 0) return;
  const int percent = static_cast<int>(100LL * done / total);
  const bool last = done >= total;
  const auto now = std::chrono::steady_clock::now();
  if (terminal_) {
    if (!last && line_open_ && now - shown_at_ < std::chrono::milliseconds(100)) return;
    fmt::print(stderr, "\rfacewarp: {} {}/{} ({}%)\x1b[K{}", what_, done, total, percent, last ? "\n" : "");
    line_open_ = !last;
  } else {
    if (percent <= shown_percent_) return;
    if (!last && shown_percent_ >= 0 && now - shown_at_ < std::chrono::seconds(1)) return;
    fmt::print(stderr, "facewarp: {} {}/{} ({}%)\n", what_, done, total, percent);
  }
  shown_percent_ = percent;
  shown_at_ = now;
}

Progress::~Progress() {
  if (line_open_) fmt::print(stderr, "\n");
}

}  // namespace facewarp::cli
