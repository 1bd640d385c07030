// The facewarp command-line tool: one function per sub-command, each returning the process exit code
// (0 success, 1 bad input or failed stage, 2 wrong usage).
#pragma once

#include <string>
#include <vector>

namespace facewarp {

int run_cli(const std::vector<std::string>& arguments);

}  // namespace facewarp
