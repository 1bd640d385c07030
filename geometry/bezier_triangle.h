// Cubic Bézier triangles: ten control points over barycentric coordinates (u, v, w = 1 - u - v).
// Header-only and allocation-free, so that the CPU deformer (and its GPU twin) evaluate them cheaply.
#pragma once

#include <array>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace facewarp {

// Control point order: the corners b300, b030, b003; then around the border b210, b120 (edge u-v),
// b021, b012 (edge v-w), b102, b201 (edge w-u); then the centre b111.
enum BezierIndex { b300, b030, b003, b210, b120, b021, b012, b102, b201, b111 };

using CubicTriangle = std::array<glm::dvec3, 10>;

struct PatchSample {
  glm::dvec3 position{0.0};
  glm::dvec3 du{0.0}, dv{0.0};  // derivatives along the domain directions (1,0,-1) and (0,1,-1)
  glm::dvec3 normal{0.0};       // unit (du × dv); zero where the patch is singular
};

// The cubic Bézier curve with control points p0..p3 at t ∈ [0, 1] (an edge curve of the surface).
inline glm::dvec3 cubic_bezier(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3,
                               double t) {
  double s = 1.0 - t;
  return s * s * s * p0 + 3.0 * s * s * t * p1 + 3.0 * s * t * t * p2 + t * t * t * p3;
}

inline glm::dvec3 evaluate_position(const CubicTriangle& b, double u, double v) {
  double w = 1.0 - u - v;
  return u * u * u * b[b300] + v * v * v * b[b030] + w * w * w * b[b003] + 3.0 * u * u * v * b[b210] +
         3.0 * u * v * v * b[b120] + 3.0 * v * v * w * b[b021] + 3.0 * v * w * w * b[b012] + 3.0 * u * w * w * b[b102] +
         3.0 * u * u * w * b[b201] + 6.0 * u * v * w * b[b111];
}

inline PatchSample evaluate(const CubicTriangle& b, double u, double v) {
  double w = 1.0 - u - v;
  // Partial derivatives in u, v and w as independent variables.
  glm::dvec3 pu = 3.0 * (u * u * b[b300] + 2.0 * u * v * b[b210] + v * v * b[b120] + w * w * b[b102] +
                         2.0 * u * w * b[b201] + 2.0 * v * w * b[b111]);
  glm::dvec3 pv = 3.0 * (v * v * b[b030] + 2.0 * u * v * b[b120] + u * u * b[b210] + w * w * b[b012] +
                         2.0 * v * w * b[b021] + 2.0 * u * w * b[b111]);
  glm::dvec3 pw = 3.0 * (w * w * b[b003] + 2.0 * v * w * b[b012] + v * v * b[b021] + u * u * b[b201] +
                         2.0 * u * w * b[b102] + 2.0 * u * v * b[b111]);
  PatchSample sample;
  sample.position = evaluate_position(b, u, v);
  sample.du = pu - pw;
  sample.dv = pv - pw;
  glm::dvec3 n = glm::cross(sample.du, sample.dv);
  double length = glm::length(n);
  sample.normal = length > 0.0 ? n / length : glm::dvec3(0.0);
  return sample;
}

}  // namespace facewarp
