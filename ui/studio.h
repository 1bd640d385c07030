// `facewarp studio`: the rigger's workbench (Dear ImGui on GLFW, or headless on EGL for scripts and
// tests). Panels read the session every frame and change it only through named commands, so every
// edit can be undone and a script can replay it (docs/studio.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/cli.h"

namespace facewarp {

struct StudioOptions {
  std::filesystem::path scene;
  std::filesystem::path script;      // commands run after opening, before the first frame is shown
  std::filesystem::path screenshot;  // written after the script (and once more when it says so)
  bool exit_after = false;           // leave after the script and the screenshot
  bool headless = false;             // EGL, no window; implies exit_after
  int width = 1600, height = 900;
  // Tests: a JSON file rewritten each frame with the screen positions of markers and buttons.
  std::filesystem::path probe;
  std::string listen;  // a live OSC stream to drive the scene (osc.udp://:PORT), empty: none
};

int run_studio(const StudioOptions& options);

std::vector<CliCommand> studio_commands();

}  // namespace facewarp
