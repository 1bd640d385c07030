// The facewarp command-line tool: one function per sub-command, each returning the process exit code
// (0 success, 1 bad input or failed stage, 2 wrong usage). Commands that need more than the app layer
// (the GPU renderer, the studio) come from the executable as extra commands.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace facewarp {

struct CliCommand {
  std::string name;   // one word, or two ("wrinkles compare": matched before "wrinkles")
  std::string usage;  // the lines of the help text, indented by two spaces
  std::function<int(const std::vector<std::string>& arguments)> run;
};

// Commands of the app layer, in the order of the help text.
std::vector<CliCommand> app_commands();
std::vector<CliCommand> mocap_commands();
std::vector<CliCommand> live_commands();  // stream, record (app/cli_live.cpp)
std::vector<CliCommand> farm_commands();  // farm submit, status, task, collect (app/cli_farm.cpp)

int run_cli(const std::vector<std::string>& arguments, const std::vector<CliCommand>& commands);

}  // namespace facewarp
