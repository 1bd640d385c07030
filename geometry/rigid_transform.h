// The rigid motion that best maps one point set onto another in the least-squares sense (Kabsch):
// used for the part of a performance that moves the whole head.
#pragma once

#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace facewarp {

struct RigidTransform {
  glm::dmat3 rotation{1.0};
  glm::dvec3 translation{0.0};
  glm::dvec3 apply(const glm::dvec3& p) const { return rotation * p + translation; }
};

// Proper rotation (det = +1) minimising Σ |R from_i + t - to_i|²; identity for fewer than 3 points.
RigidTransform best_rigid_transform(std::span<const glm::dvec3> from, std::span<const glm::dvec3> to);
// The same over the points `subset` names (every point when it is empty), gathered into the scratch
// buffers (resized: no allocation once they are large enough).
RigidTransform best_rigid_transform(std::span<const glm::dvec3> from, std::span<const glm::dvec3> to,
                                    std::span<const int> subset, std::vector<glm::dvec3>& from_scratch,
                                    std::vector<glm::dvec3>& to_scratch);

}  // namespace facewarp
