// Strain of a deformed Bézier patch: zero for rigid motions, the exact values of uniform stretches and
// compressions of a flat patch, eigenvalue clamping, and texture directions that follow the UVs.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/strain.h"
#include "geometry/texture_space.h"

namespace facewarp {
namespace {

// A linear net over the triangle (p0, p1, p2): control point b_ijk at (i p0 + j p1 + k p2) / 3.
CubicTriangle flat_patch(glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2) {
  auto at = [&](double i, double j, double k) { return (i * p0 + j * p1 + k * p2) / 3.0; };
  return {at(3, 0, 0), at(0, 3, 0), at(0, 0, 3), at(2, 1, 0), at(1, 2, 0),
          at(0, 2, 1), at(0, 1, 2), at(1, 0, 2), at(2, 0, 1), at(1, 1, 1)};
}

CubicTriangle curved_patch() {
  CubicTriangle b = flat_patch({1, 0, 0}, {0, 1, 0}, {0, 0, 0});
  b[b111].z += 0.3;
  b[b210].z += 0.1;
  b[b021].z -= 0.05;
  b[b102].z += 0.08;
  return b;
}

template <class F>
CubicTriangle mapped(const CubicTriangle& b, F f) {
  CubicTriangle out;
  for (size_t i = 0; i < b.size(); ++i) out[i] = f(b[i]);
  return out;
}

// Texture axes along x and y: UV = (x, y) on the plane z = 0.
TextureDirections xy_directions(const CubicTriangle& rest, double u, double v) {
  return texture_directions(rest, u, v, {1, 0, 0}, {0, 1, 0});
}

TEST(Strain, ZeroForRigidMotions) {
  CubicTriangle rest = curved_patch();
  std::mt19937 random(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), shift(-5.0, 5.0);
  for (int trial = 0; trial < 20; ++trial) {
    glm::dmat4 motion = glm::translate(glm::dmat4(1.0), {shift(random), shift(random), shift(random)}) *
                        glm::rotate(glm::dmat4(1.0), angle(random), glm::normalize(glm::dvec3(0.3, -1.0, 2.0 + trial)));
    CubicTriangle moved = mapped(rest, [&](const glm::dvec3& p) { return glm::dvec3(motion * glm::dvec4(p, 1.0)); });
    for (auto [u, v] : {std::pair{0.2, 0.3}, std::pair{0.6, 0.1}, std::pair{0.0, 0.0}, std::pair{0.33, 0.33}}) {
      TextureDirections d = texture_directions(rest, u, v, {1, 0.2, 0}, {-0.1, 1, 0});
      for (bool clamp : {true, false}) {
        TextureStrain s = texture_strain(rest, moved, u, v, d, {StrainMeasure::green, clamp});
        EXPECT_NEAR(s.ss, 0.0, 1e-12);
        EXPECT_NEAR(s.tt, 0.0, 1e-12);
        EXPECT_NEAR(s.st, 0.0, 1e-12);
      }
    }
  }
  // The report's linear strain is zero for translations, and reads a finite turn as compression.
  CubicTriangle shifted = mapped(rest, [](const glm::dvec3& p) { return p + glm::dvec3(1, -2, 3); });
  TextureStrain s =
      texture_strain(rest, shifted, 0.3, 0.3, xy_directions(rest, 0.3, 0.3), {StrainMeasure::linear, false});
  EXPECT_NEAR(s.ss, 0.0, 1e-14);
  EXPECT_NEAR(s.tt, 0.0, 1e-14);
  EXPECT_NEAR(s.st, 0.0, 1e-14);
  CubicTriangle flat = flat_patch({1, 0, 0}, {0, 1, 0}, {0, 0, 0});
  glm::dmat4 turn = glm::rotate(glm::dmat4(1.0), 0.5, glm::dvec3(0, 0, 1));
  CubicTriangle turned = mapped(flat, [&](const glm::dvec3& p) { return glm::dvec3(turn * glm::dvec4(p, 1.0)); });
  s = texture_strain(flat, turned, 0.3, 0.3, xy_directions(flat, 0.3, 0.3), {StrainMeasure::linear, false});
  EXPECT_NEAR(s.ss, std::cos(0.5) - 1.0, 1e-12);
  EXPECT_NEAR(s.tt, std::cos(0.5) - 1.0, 1e-12);
}

TEST(Strain, UniformStretchAndCompressionOfAFlatPatch) {
  // A triangle in z = 0 with its own orientation, independent of the texture axes.
  CubicTriangle rest = flat_patch({0.2, 0.1, 0}, {1.3, 0.4, 0}, {0.5, 1.2, 0});
  const double ex = -0.1, ey = 0.25;
  CubicTriangle deformed =
      mapped(rest, [&](const glm::dvec3& p) { return glm::dvec3((1 + ex) * p.x, (1 + ey) * p.y, 0); });
  for (auto [u, v] : {std::pair{0.2, 0.3}, std::pair{0.7, 0.1}, std::pair{1.0, 0.0}}) {
    TextureDirections d = xy_directions(rest, u, v);
    TextureStrain linear = texture_strain(rest, deformed, u, v, d, {StrainMeasure::linear, false});
    EXPECT_NEAR(linear.ss, ex, 1e-13);
    EXPECT_NEAR(linear.tt, ey, 1e-13);
    EXPECT_NEAR(linear.st, 0.0, 1e-13);
    TextureStrain green = texture_strain(rest, deformed, u, v, d, {StrainMeasure::green, false});
    EXPECT_NEAR(green.ss, ex + 0.5 * ex * ex, 1e-13);
    EXPECT_NEAR(green.tt, ey + 0.5 * ey * ey, 1e-13);
    EXPECT_NEAR(green.st, 0.0, 1e-13);
    // Clamped: the stretch along y is gone, the compression along x stays.
    TextureStrain clamped = texture_strain(rest, deformed, u, v, d, {StrainMeasure::linear, true});
    EXPECT_NEAR(clamped.ss, ex, 1e-13);
    EXPECT_NEAR(clamped.tt, 0.0, 1e-13);
    EXPECT_NEAR(clamped.st, 0.0, 1e-13);
    // Texture axes mirrored in t: the same normal strains, the same (zero) shear.
    TextureDirections mirrored = texture_directions(rest, u, v, {1, 0, 0}, {0, -1, 0});
    TextureStrain m = texture_strain(rest, deformed, u, v, mirrored, {StrainMeasure::linear, false});
    EXPECT_NEAR(m.ss, ex, 1e-13);
    EXPECT_NEAR(m.tt, ey, 1e-13);
  }
}

TEST(Strain, ClampingInRotatedAxes) {
  // Compression −0.1 along (1, 1)/√2, stretch 0.2 along (−1, 1)/√2; texture axes x, y.
  CubicTriangle rest = flat_patch({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const glm::dvec3 a = glm::normalize(glm::dvec3(1, 1, 0)), b = glm::normalize(glm::dvec3(-1, 1, 0));
  CubicTriangle deformed =
      mapped(rest, [&](const glm::dvec3& p) { return p + -0.1 * glm::dot(p, a) * a + 0.2 * glm::dot(p, b) * b; });
  TextureDirections d = xy_directions(rest, 0.25, 0.25);
  TextureStrain full = texture_strain(rest, deformed, 0.25, 0.25, d, {StrainMeasure::linear, false});
  EXPECT_NEAR(full.ss, 0.05, 1e-13);
  EXPECT_NEAR(full.tt, 0.05, 1e-13);
  EXPECT_NEAR(full.st, -0.3, 1e-13);  // 2 ε_st
  TextureStrain clamped = texture_strain(rest, deformed, 0.25, 0.25, d, {StrainMeasure::linear, true});
  EXPECT_NEAR(clamped.ss, -0.05, 1e-13);
  EXPECT_NEAR(clamped.tt, -0.05, 1e-13);
  EXPECT_NEAR(clamped.st, -0.1, 1e-13);
  // Pure stretch clamps to zero; pure compression is unchanged.
  glm::dmat2 stretch(0.3, 0.1, 0.1, 0.2), squeeze(-0.3, 0.1, 0.1, -0.2);
  glm::dmat2 c = clamp_to_compression(stretch), k = clamp_to_compression(squeeze);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(c[i][j], 0.0, 1e-15);
      EXPECT_NEAR(k[i][j], squeeze[i][j], 1e-15);
    }
}

TEST(Strain, TextureDirectionsAreOrthonormalOnTheSurface) {
  CubicTriangle rest = curved_patch();
  TextureDirections d = texture_directions(rest, 0.3, 0.2, {1, 0.1, 0.2}, {0.2, 1, 0});
  auto axes = texture_axes(rest, 0.3, 0.2, d);
  EXPECT_NEAR(glm::length(axes[0]), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(axes[1]), 1.0, 1e-12);
  EXPECT_NEAR(glm::dot(axes[0], axes[1]), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(axes[0], evaluate(rest, 0.3, 0.2).normal), 0.0, 1e-12);
}

TEST(TextureSpace, RasterizesAndDifferentiatesAQuad) {
  // Two triangles of the unit square at z = 0, UV = (x / 2, y): ∂x/∂s = (2, 0, 0), ∂x/∂t = (0, 1, 0).
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (const auto& t : mesh.triangles)
    for (int k : t) mesh.corner_uvs.push_back({mesh.positions[k].x / 2, mesh.positions[k].y});
  auto derivatives = vertex_texture_derivatives(mesh);
  for (const auto& d : derivatives) {
    EXPECT_NEAR(glm::length(d[0] - glm::dvec3(2, 0, 0)), 0.0, 1e-14);
    EXPECT_NEAR(glm::length(d[1] - glm::dvec3(0, 1, 0)), 0.0, 1e-14);
  }
  TexelCoverage coverage = rasterize_uvs(mesh, 8, 4, 0);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) {
      const SurfacePoint& p = coverage.texels[static_cast<size_t>(y * 8 + x)];
      ASSERT_GE(p.triangle, 0);
      glm::dvec3 q = evaluate(mesh, p);
      EXPECT_NEAR(q.x, 2.0 * (x + 0.5) / 8, 1e-12);
      EXPECT_NEAR(q.y, 1.0 - (y + 0.5) / 4, 1e-12);  // row 0 at the top
    }
}

TEST(TextureSpace, ProjectionUvsForAMeshWithout) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  Mesh textured = with_projection_uvs(mesh, Projection{});  // planar, x right, y up
  ASSERT_EQ(textured.corner_uvs.size(), 6u);
  // The wider side spans [0, 1]; the other is centred with the same scale.
  EXPECT_NEAR(glm::length(textured.corner_uvs[1] - glm::dvec2(1.0, 0.25)), 0.0, 1e-15);
  EXPECT_NEAR(glm::length(textured.corner_uvs[5] - glm::dvec2(0.0, 0.75)), 0.0, 1e-15);
  auto derivatives = vertex_texture_derivatives(textured);
  EXPECT_NEAR(glm::length(derivatives[0][0] - glm::dvec3(2, 0, 0)), 0.0, 1e-14);
  EXPECT_NEAR(glm::length(derivatives[0][1] - glm::dvec3(0, 2, 0)), 0.0, 1e-14);
}

}  // namespace
}  // namespace facewarp
