#include <string>
#include <vector>

#include "app/cli.h"

int main(int argc, char** argv) {
  std::vector<facewarp::CliCommand> commands = facewarp::app_commands();
  for (auto& command : facewarp::mocap_commands()) commands.push_back(std::move(command));
  return facewarp::run_cli(std::vector<std::string>(argv + 1, argv + argc), commands);
}
