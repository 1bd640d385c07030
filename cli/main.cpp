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

namespace facewarp {
namespace {

int studio_command(const std::vector<std::string>& words) {
  using namespace cli;
  std::string scene = FACEWARP_DEFAULT_SCENE;
  std::optional<std::string> script, screenshot, probe;
  std::pair<int, int> size{1600, 900};
  StudioOptions options;
  CommandLine command_line("studio",
                           "The interactive studio: a scene's set-up, markers, boundaries, topology, control surface, "
                           "binding and animation panels over undoable commands; a mesh file starts a new scene of it "
                           "(MESH.json beside it).");
  command_line.positional("SCENE|MESH", scene, "the scene (.json) or mesh to open (default: the default scene)", false);
  command_line.option("--script", script, "studio commands to run after opening (docs/studio.md)").value_name("FILE");
  command_line.option("--screenshot", screenshot, "write a screenshot after the script").value_name("FILE.png");
  command_line.flag("--exit", options.exit_after, "leave after the script and the screenshot");
  command_line.flag("--headless", options.headless, "no window (EGL); implies --exit");
  image_size_option(command_line, size);
  command_line
      .option("--probe", probe,
              "rewrite this JSON file each frame with the screen positions of markers "
              "and buttons (tests)")
      .value_name("FILE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  options.scene = scene;
  if (script) options.script = *script;
  if (screenshot) options.screenshot = *screenshot;
  if (probe) options.probe = *probe;
  options.width = size.first;
  options.height = size.second;
  return run_studio(options);
}

}  // namespace
}  // namespace facewarp

int main(int argc, char** argv) {
  std::vector<facewarp::CliCommand> commands = facewarp::app_commands();
  for (auto& command : facewarp::mocap_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::wrinkle_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::render_commands()) commands.push_back(std::move(command));
  for (auto& command : facewarp::wrinkle_compare_commands()) commands.push_back(std::move(command));
  // The studio's entry of the help text, with the executable's option parsing.
  for (auto& command : facewarp::studio_commands()) {
    command.run = facewarp::studio_command;
    commands.push_back(std::move(command));
  }
  return facewarp::run_cli(std::vector<std::string>(argv + 1, argv + argc), commands);
}
