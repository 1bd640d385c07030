// Closest points and ray casts through the BVH agree with brute force.
#include "geometry/bvh.h"

#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace facewarp {
namespace {

// A bumpy grid surface, so that the closest triangle is not trivially the one below.
Mesh bumpy_grid(int n) {
  Mesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      mesh.positions.push_back({x, y, 0.1 * std::sin(9 * x) * std::cos(7 * y)});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int a = j * (n + 1) + i;
      mesh.triangles.push_back({a, a + 1, a + n + 2});
      mesh.triangles.push_back({a, a + n + 2, a + n + 1});
    }
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
  return mesh;
}

TEST(TriangleBvh, ClosestPointMatchesBruteForce) {
  Mesh mesh = bumpy_grid(30);
  TriangleBvh bvh(mesh);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> coordinate(-0.3, 1.3);
  for (int k = 0; k < 300; ++k) {
    glm::dvec3 q(coordinate(random), coordinate(random), 0.5 * coordinate(random));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : mesh.triangles) {
      glm::dvec3 w = closest_point_barycentric(q, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]);
      glm::dvec3 x = w[0] * mesh.positions[t[0]] + w[1] * mesh.positions[t[1]] + w[2] * mesh.positions[t[2]];
      best = std::min(best, glm::length(x - q));
    }
    ClosestPoint found = bvh.closest_point(q);
    EXPECT_NEAR(found.distance, best, 1e-12);
    EXPECT_NEAR(glm::length(evaluate(mesh, found.point) - q), best, 1e-12);
    EXPECT_NEAR(found.point.barycentric[0] + found.point.barycentric[1] + found.point.barycentric[2], 1.0, 1e-12);
  }
}

TEST(TriangleBvh, RayCastHitsTheFirstSurface) {
  Mesh mesh = bumpy_grid(20);
  TriangleBvh bvh(mesh);
  auto hit = bvh.ray_cast({0.37, 0.61, 5.0}, {0, 0, -1});
  ASSERT_TRUE(hit.has_value());
  glm::dvec3 p = evaluate(mesh, hit->point);
  EXPECT_NEAR(p.x, 0.37, 1e-12);
  EXPECT_NEAR(p.y, 0.61, 1e-12);
  EXPECT_NEAR(hit->t, 5.0 - p.z, 1e-12);
  EXPECT_FALSE(bvh.ray_cast({2.0, 2.0, 5.0}, {0, 0, -1}).has_value());
  EXPECT_FALSE(bvh.ray_cast({0.5, 0.5, 5.0}, {0, 0, 1}).has_value());  // pointing away
}

}  // namespace
}  // namespace facewarp
