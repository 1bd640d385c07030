#include "geometry/mesh_deformer.h"

#include <glm/geometric.hpp>
#include <glm/mat2x2.hpp>
#include <glm/mat3x3.hpp>

namespace facewarp {

std::vector<int> placed_vertices(size_t count, const std::vector<bool>& skipped) {
  std::vector<int> placed;
  placed.reserve(count);
  for (size_t i = 0; i < count; ++i)
    if (i >= skipped.size() || !skipped[i]) placed.push_back(static_cast<int>(i));
  return placed;
}

glm::dvec3 deformed_normal(const glm::dmat3& f, const glm::dvec3& n) {
  glm::dvec3 mapped = n.x * glm::cross(f[1], f[2]) + n.y * glm::cross(f[2], f[0]) + n.z * glm::cross(f[0], f[1]);
  if (glm::dot(f[0], glm::cross(f[1], f[2])) < 0.0) mapped = -mapped;
  double length = glm::length(mapped);
  return length > 0.0 ? mapped / length : n;
}

bool rest_texture_frame(const glm::dvec3& rest_normal, const std::array<glm::dvec3, 2>& derivatives, glm::dvec3& s,
                        glm::dvec3& t) {
  glm::dvec3 axis = derivatives[0] - glm::dot(derivatives[0], rest_normal) * rest_normal;
  const double length = glm::length(axis);
  if (length == 0.0 || glm::length(rest_normal) == 0.0) return false;
  s = axis / length;
  t = glm::cross(rest_normal, s);
  if (glm::dot(t, derivatives[1]) < 0.0) t = -t;
  return true;
}

void gradient_texture_frame(const glm::dmat3& gradient, const glm::dmat3& rotation, const glm::dvec3& rest_normal,
                            const std::array<glm::dvec3, 2>& derivatives, const StrainOptions& options,
                            TextureStrain& strain, std::array<glm::dvec3, 2>& axes) {
  strain = {};
  glm::dvec3 s, t;
  if (!rest_texture_frame(rest_normal, derivatives, s, t)) {
    axes = {gradient * derivatives[0], gradient * derivatives[1]};
    return;
  }
  axes = {gradient * s, gradient * t};
  const glm::dmat3 local = glm::transpose(rotation) * gradient;
  const glm::dvec3 fs = local * s, ft = local * t;
  glm::dmat2 e;
  if (options.measure == StrainMeasure::green) {
    e = glm::dmat2(0.5 * (glm::dot(fs, fs) - 1.0), 0.5 * glm::dot(fs, ft), 0.5 * glm::dot(fs, ft),
                   0.5 * (glm::dot(ft, ft) - 1.0));
  } else {
    const glm::dvec3 gs = fs - s, gt = ft - t;
    double shear = 0.5 * (glm::dot(s, gt) + glm::dot(t, gs));
    e = glm::dmat2(glm::dot(s, gs), shear, shear, glm::dot(t, gt));
  }
  if (options.compression_only) e = clamp_to_compression(e);
  strain = {e[0][0], e[1][1], e[1][0] + e[0][1]};
}

}  // namespace facewarp
