// Key taps: the press goes through at once; a release of a key pressed since the last frame waits for the
// frame to end.
#include "ui/key_taps.h"

#include <vector>

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>

namespace facewarp {
namespace {

struct HeldRelease {
  GLFWwindow* window;
  int key, scancode, mods;
};
std::vector<int> pressed_this_frame;
std::vector<HeldRelease> held;

void key_callback(GLFWwindow* window, int key, int scancode, int action, int mods) {
  if (action == GLFW_PRESS) pressed_this_frame.push_back(key);
  if (action == GLFW_RELEASE) {
    for (int pressed : pressed_this_frame)
      if (pressed == key) {
        held.push_back({window, key, scancode, mods});
        return;
      }
  }
  ImGui_ImplGlfw_KeyCallback(window, key, scancode, action, mods);
}

}  // namespace

void keep_key_taps(GLFWwindow* window) {
  glfwSetKeyCallback(window, key_callback);
}

void release_held_keys() {
  pressed_this_frame.clear();
  std::vector<HeldRelease> releases;
  releases.swap(held);
  for (const auto& r : releases) ImGui_ImplGlfw_KeyCallback(r.window, r.key, r.scancode, GLFW_RELEASE, r.mods);
}

}  // namespace facewarp
