#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "app/cli.h"
#include "app/cli_support.h"
#include "app/cli_wrinkles.h"
#include "cli/render_command.h"
#include "cli/wrinkle_compare.h"
#include "ui/studio.h"

int main(int argc, char** argv) {
  std::vector<facewarp::CliCommand> commands = facewarp::app_commands();
  for (auto& command : facewarp::mocap_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::live_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::farm_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::wrinkle_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::render_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::wrinkle_compare_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::studio_commands()) commands.push_back(std::move(command));
  return facewarp::run_cli(std::vector<std::string>(argv + 1, argv + argc), commands);
}
