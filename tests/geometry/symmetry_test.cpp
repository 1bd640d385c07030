// The mirror plane of the procedural head (symmetric about x = 0): found as it is, after an arbitrary rigid
// motion and at ten times the size, to well within 0.5° and 1e-3 of the size; the same result on every run;
// a head made asymmetric reports a clearly larger residual.
#include "geometry/symmetry.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "geometry/procedural_head.h"

namespace facewarp {
namespace {

const Mesh& head() {
  static const Mesh mesh = make_procedural_head().mesh;
  return mesh;
}

double angle_degrees(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), std::abs(glm::dot(a, b))) * 180.0 / std::numbers::pi;
}

// The fitted plane agrees with the true plane (point, unit normal): normals within 0.5°, and each plane's
// point within 1e-3 × size of the other plane.
void expect_plane(const SymmetryPlane& fitted, const glm::dvec3& point, const glm::dvec3& normal, double size) {
  EXPECT_NEAR(glm::length(fitted.normal), 1.0, 1e-12);
  EXPECT_LT(angle_degrees(fitted.normal, normal), 0.5);
  EXPECT_LT(std::abs(glm::dot(fitted.point - point, normal)), 1e-3 * size);
  EXPECT_LT(std::abs(glm::dot(point - fitted.point, fitted.normal)), 1e-3 * size);
  EXPECT_LT(fitted.rms_distance, 1e-3 * size);
}

Mesh transformed(const Mesh& mesh, double scale, const glm::dmat3& rotation, const glm::dvec3& translation) {
  Mesh result = mesh;
  for (auto& p : result.positions) p = scale * (rotation * p) + translation;
  return result;
}

TEST(Symmetry, ReflectIsAnInvolutionAboutThePlane) {
  SymmetryPlane plane{.point = {1, 2, 3}, .normal = glm::normalize(glm::dvec3(1, 1, 0))};
  glm::dvec3 p(4, -1, 7);
  glm::dvec3 q = plane.reflect(p);
  EXPECT_NEAR(glm::length(plane.reflect(q) - p), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(0.5 * (p + q) - plane.point, plane.normal), 0.0, 1e-12);
  EXPECT_NEAR(glm::length(glm::cross(p - q, plane.normal)), 0.0, 1e-12);
}

TEST(Symmetry, HeadPlaneIsXEqualsZero) {
  const double size = head().bounding_diagonal();
  const auto start = std::chrono::steady_clock::now();
  const SymmetryPlane plane = fit_symmetry_plane(head());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  expect_plane(plane, {0, 0, 0}, {1, 0, 0}, size);
  EXPECT_GE(plane.normal.x, 0.0);  // the sign convention
  std::printf("head: %zu triangles, normal (%.3g, %.3g, %.3g), point.x %.3g, rms %.3g (size %.3g), %.3f s\n",
              head().triangles.size(), plane.normal.x, plane.normal.y, plane.normal.z, plane.point.x,
              plane.rms_distance, size, seconds);
}

TEST(Symmetry, Deterministic) {
  const SymmetryPlane a = fit_symmetry_plane(head()), b = fit_symmetry_plane(head(), 4000);
  EXPECT_EQ(a.point, b.point);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.rms_distance, b.rms_distance);
}

TEST(Symmetry, FollowsARigidMotion) {
  const glm::dmat3 rotation = glm::mat3_cast(glm::angleAxis(0.9, glm::normalize(glm::dvec3(0.3, -1.0, 0.6))));
  const glm::dvec3 translation(12.0, -4.5, 30.0);
  const Mesh moved = transformed(head(), 1.0, rotation, translation);
  const SymmetryPlane plane = fit_symmetry_plane(moved);
  expect_plane(plane, translation, rotation * glm::dvec3(1, 0, 0), moved.bounding_diagonal());
}

TEST(Symmetry, DoesNotDependOnUnits) {
  const Mesh scaled = transformed(head(), 10.0, glm::dmat3(1.0), glm::dvec3(0.0));
  const SymmetryPlane plane = fit_symmetry_plane(scaled), unit = fit_symmetry_plane(head());
  expect_plane(plane, {0, 0, 0}, {1, 0, 0}, scaled.bounding_diagonal());
  EXPECT_NEAR(plane.rms_distance, 10.0 * unit.rms_distance, 1e-3 * scaled.bounding_diagonal());
}

TEST(Symmetry, AsymmetricHeadReportsALargerResidual) {
  // One cheek pushed out by up to 1 cm (a smooth bump centred on the left cheek).
  Mesh bumped = head();
  for (auto& p : bumped.positions) {
    const glm::dvec3 d = p - glm::dvec3(4.0, -3.0, 8.0);
    p.z += 1.0 * std::exp(-glm::dot(d, d) / (2.0 * 2.5 * 2.5));
  }
  const SymmetryPlane symmetric = fit_symmetry_plane(head()), asymmetric = fit_symmetry_plane(bumped);
  std::printf("rms symmetric %.3g, with a 1 cm bump %.3g (plane turned by %.3g°, moved by %.3g)\n",
              symmetric.rms_distance, asymmetric.rms_distance, angle_degrees(asymmetric.normal, {1, 0, 0}),
              asymmetric.point.x);
  // Measured: 9e-16 cm for the head, 0.14 cm with the bump.
  EXPECT_GT(asymmetric.rms_distance, 0.05);
  EXPECT_GT(asymmetric.rms_distance, 1e6 * symmetric.rms_distance);
}

}  // namespace
}  // namespace facewarp
