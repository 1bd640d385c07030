// Key taps that last less than a frame: with a software renderer a frame can take 200 ms, and a key pressed
// and released between two frames would never be seen down (Dear ImGui 1.86 reads key state, not events).
// A release that comes before any frame has seen its press is held back until one has.
#pragma once

struct GLFWwindow;

namespace facewarp {

// Put between GLFW's key callback and Dear ImGui's (after ImGui_ImplGlfw_InitForOpenGL installed its own).
void keep_key_taps(GLFWwindow* window);
// After each frame: the releases held back for it reach Dear ImGui now, so the next frame sees them.
void release_held_keys();

}  // namespace facewarp
