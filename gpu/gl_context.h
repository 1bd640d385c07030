// OpenGL 4.3 core contexts: headless through EGL (Mesa's surfaceless platform works without a GPU or
// a display, on llvmpipe) and in a GLFW window. Creating one makes it current on the calling thread.
// When no 4.3 context can be had, the error says what was found.
#pragma once

#include <memory>
#include <string>

#include "geometry/expected.h"

struct GLFWwindow;

namespace facewarp {

class GlContext {
 public:
  static Expected<std::unique_ptr<GlContext>> headless();
  static Expected<std::unique_ptr<GlContext>> window(const std::string& title, int width, int height,
                                                     bool visible = true);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void finish();  // waits until the GPU has done all the work given so far (for timing)
  GLFWwindow* glfw_window() const { return window_; }  // null for a headless context
  // The window's events, buffers and size (a headless context has none: no-ops, never closes).
  void poll_events();
  void swap_buffers();
  bool should_close() const;
  void framebuffer_size(int& width, int& height) const;
  // "vendor | renderer | version", as the driver reports them.
  const std::string& description() const { return description_; }
  bool software() const;  // llvmpipe, softpipe or swrast

 private:
  GlContext() = default;
  Expected<bool> check_version(const std::string& how);

  void* egl_display_ = nullptr;
  void* egl_context_ = nullptr;
  GLFWwindow* window_ = nullptr;
  std::string description_;
};

}  // namespace facewarp
