#include "gpu/gl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
// GLFW after epoxy, which must come before any GL header.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <fmt/format.h>

namespace facewarp {
namespace {

constexpr int required_major = 4, required_minor = 3;

std::string gl_string(GLenum name) {
  const GLubyte* text = glGetString(name);
  return text ? reinterpret_cast<const char*>(text) : "?";
}

std::string egl_error_name(EGLint error) {
  switch (error) {
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    default:
      return fmt::format("EGL error 0x{:x}", error);
  }
}

// The surfaceless platform first (no display, no GPU needed), then the first EGL device, then the
// default display.
EGLDisplay open_egl_display(std::string& tried) {
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) return display;
    tried += "surfaceless platform failed; ";
  } else {
    tried += "no EGL_MESA_platform_surfaceless; ";
  }
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint count = 0;
    if (eglQueryDevicesEXT(8, devices, &count) && count > 0) {
      EGLDisplay display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
      if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) return display;
    }
    tried += "device platform failed; ";
  }
  EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) return display;
  tried += "default display failed";
  return EGL_NO_DISPLAY;
}

}  // namespace

Expected<std::unique_ptr<GlContext>> GlContext::headless() {
  std::unique_ptr<GlContext> context(new GlContext);
  std::string tried;
  EGLDisplay display = open_egl_display(tried);
  if (display == EGL_NO_DISPLAY) return Error{"no EGL display for headless OpenGL: " + tried};
  context->egl_display_ = display;
  if (!eglBindAPI(EGL_OPENGL_API))
    return Error{"EGL has no desktop OpenGL API (" + egl_error_name(eglGetError()) + ")"};
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                               required_major,
                               EGL_CONTEXT_MINOR_VERSION,
                               required_minor,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  EGLContext egl_context = eglCreateContext(display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
  if (egl_context == EGL_NO_CONTEXT)
    return Error{fmt::format("EGL ({} {}) cannot create an OpenGL {}.{} core context: {}",
                             eglQueryString(display, EGL_VENDOR), eglQueryString(display, EGL_VERSION), required_major,
                             required_minor, egl_error_name(eglGetError()))};
  context->egl_context_ = egl_context;
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context))
    return Error{"EGL cannot make a context current without a surface: " + egl_error_name(eglGetError())};
  if (auto checked = context->check_version("headless EGL"); !checked) return checked.error();
  return context;
}

Expected<std::unique_ptr<GlContext>> GlContext::window(const std::string& title, int width, int height, bool visible) {
  if (!glfwInit()) {
    const char* description = nullptr;
    glfwGetError(&description);
    return Error{fmt::format("cannot open a window: {}", description ? description : "GLFW failed to start")};
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, required_major);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, required_minor);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  std::unique_ptr<GlContext> context(new GlContext);
  context->window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!context->window_) {
    const char* description = nullptr;
    glfwGetError(&description);
    return Error{fmt::format("cannot open a window with an OpenGL {}.{} core context: {}", required_major,
                             required_minor, description ? description : "unknown GLFW error")};
  }
  glfwMakeContextCurrent(context->window_);
  glfwSwapInterval(1);
  if (auto checked = context->check_version("GLFW window"); !checked) return checked.error();
  return context;
}

GlContext::~GlContext() {
  if (window_) {
    glfwDestroyWindow(window_);
    glfwTerminate();
  }
  if (egl_display_) {
    eglMakeCurrent(egl_display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (egl_context_) eglDestroyContext(egl_display_, egl_context_);
    eglTerminate(egl_display_);
  }
}

void GlContext::finish() {
  glFinish();
}

bool GlContext::software() const {
  return description_.find("llvmpipe") != std::string::npos || description_.find("softpipe") != std::string::npos ||
         description_.find("swrast") != std::string::npos;
}

Expected<bool> GlContext::check_version(const std::string& how) {
  description_ = gl_string(GL_VENDOR) + " | " + gl_string(GL_RENDERER) + " | " + gl_string(GL_VERSION);
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < required_major * 10 + required_minor)
    return Error{fmt::format("{} gave OpenGL {}.{} ({}); facewarp needs {}.{} core", how, major, minor, description_,
                             required_major, required_minor)};
  return true;
}

void GlContext::poll_events() {
  if (window_) glfwPollEvents();
}

void GlContext::swap_buffers() {
  if (window_) glfwSwapBuffers(window_);
}

bool GlContext::should_close() const {
  return window_ && glfwWindowShouldClose(window_);
}

void GlContext::framebuffer_size(int& width, int& height) const {
  if (window_) glfwGetFramebufferSize(window_, &width, &height);
}

}  // namespace facewarp
