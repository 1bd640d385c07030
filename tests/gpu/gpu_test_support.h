// What the GPU tests share: one headless GL context per test program (EGL; llvmpipe where there is no
// GPU), a scene's pipeline run to its binding, and the angle between two normals.
#pragma once

#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "app/pipeline.h"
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

inline ScenePipeline load_bound(const std::filesystem::path& scene) {
  auto pipeline = run_pipeline(scene, Stage::binding);
  if (!pipeline) throw std::runtime_error(pipeline.error().message);
  return std::move(*pipeline);
}

// In degrees; 0 when either vector is zero. atan2 keeps its precision near 0, where acos does not.
inline double angle_degrees(const glm::dvec3& a, const glm::dvec3& b) {
  return glm::degrees(std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
}

}  // namespace facewarp::test
