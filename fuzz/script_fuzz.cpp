// Fuzz target: studio scripts (one command per line, as `facewarp studio --script` reads them) applied
// to the default scene through the scene commands. Every command either applies or is refused; a scene
// it leaves must be written and read back as the same scene, and undo must give back the one before.
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

#include "app/commands.h"
#include "app/scene.h"

namespace {

const facewarp::Scene& default_scene() {
  static const facewarp::Scene scene = [] {
    auto loaded = facewarp::load_scene(FACEWARP_DEFAULT_SCENE);
    if (!loaded) std::abort();
    return *loaded;
  }();
  return scene;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  facewarp::CommandStack stack(default_scene());
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::string line;
  for (int count = 0; std::getline(lines, line) && count < 64; ++count) {
    size_t space = line.find(' ');
    facewarp::Command command{line.substr(0, space), space == std::string::npos ? "{}" : line.substr(space + 1)};
    if (!facewarp::is_scene_command(command.name)) continue;
    const facewarp::Scene before = stack.scene();
    if (!stack.run(command)) {
      if (!(stack.scene() == before)) std::abort();  // a refused command changes nothing
      continue;
    }
    auto again = facewarp::parse_scene(facewarp::scene_json(stack.scene()), "script.json");
    if (!again) std::abort();
    again->path = stack.scene().path;
    if (!(*again == stack.scene())) std::abort();
    stack.undo();
    if (!(stack.scene() == before)) std::abort();
    stack.redo();
  }
  return 0;
}
