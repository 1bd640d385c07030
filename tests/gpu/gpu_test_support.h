// One headless GL context for the GPU tests of a test program (EGL; llvmpipe where there is no GPU).
#pragma once

#include <memory>
#include <stdexcept>

#include "gpu/gl_context.h"

namespace facewarp::test {

inline GlContext& gl_context() {
  static std::unique_ptr<GlContext> context = [] {
    auto created = GlContext::headless();
    if (!created) throw std::runtime_error(created.error().message);
    return std::move(*created);
  }();
  return *context;
}

}  // namespace facewarp::test
