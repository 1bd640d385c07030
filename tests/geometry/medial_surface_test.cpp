// The medial-surface approximation of a spherical cap: below the cap its poles gather at the sphere's
// centre (medial radius 1), above it there is none; vertices bound deeper than the centre are flagged.
#include "geometry/medial_surface.h"

#include <map>

#include <gtest/gtest.h>

namespace facewarp {
namespace {

// The upper hemisphere as an octahedron half refined twice, projected to the unit sphere.
ControlSurface hemisphere() {
  std::vector<glm::dvec3> positions = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  std::vector<std::array<int, 3>> triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  for (int level = 0; level < 2; ++level) {
    std::map<std::pair<int, int>, int> middle;
    auto mid = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto found = middle.find(key);
      if (found != middle.end()) return found->second;
      positions.push_back(glm::normalize(positions[a] + positions[b]));
      return middle[key] = static_cast<int>(positions.size()) - 1;
    };
    std::vector<std::array<int, 3>> refined;
    for (auto [a, b, c] : triangles) {
      int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      refined.insert(refined.end(), {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}});
    }
    triangles = refined;
  }
  ControlTopology topology;
  topology.marker_count = static_cast<int>(positions.size());
  topology.domain_points.resize(positions.size());
  topology.triangles = triangles;
  ControlSurface surface(make_control_mesh(topology));
  surface.update(positions);
  return surface;
}

TEST(MedialSurface, PolesOfAHemisphereAreAtItsCentre) {
  ControlSurface surface = hemisphere();
  MedialSurface medial = approximate_medial_surface(surface, 4);
  int finite_below = 0, near_centre = 0, finite_above = 0;
  for (size_t k = 0; k < medial.samples.size(); ++k) {
    // Outside, the Bézier approximation of the sphere is convex but for the slight creases of its G1
    // defect, so poles above are rare.
    finite_above += !std::isinf(medial.radius_above[k]);
    if (std::isinf(medial.radius_below[k])) continue;
    ++finite_below;
    // Away from the border the inner pole is close to the centre.
    if (medial.samples[k].z > 0.5) near_centre += glm::length(medial.pole_below[k]) < 0.15;
  }
  EXPECT_GT(finite_below, static_cast<int>(medial.samples.size()) / 2);
  EXPECT_LT(finite_above, static_cast<int>(medial.samples.size()) / 5);
  EXPECT_GT(near_centre, 100);

  // Where the medial radius below is about 1, a vertex bound 0.5 below S is fine, one bound 1.5 below
  // it is beyond the centre.
  int patch = -1;
  double u = 0.0, v = 0.0;
  for (int p = 0; p < static_cast<int>(surface.micro_patches().size()) && patch < 0; ++p) {
    double radius = medial.radius(p, 0.25, 0.25, false);
    if (radius > 0.8 && radius < 1.2) patch = p, u = 0.25, v = 0.25;
  }
  ASSERT_GE(patch, 0);
  Binding binding;
  binding.vertices.resize(2);
  for (auto& b : binding.vertices) {
    b.status = BindStatus::bound;
    b.patch = patch;
    b.u = u;
    b.v = v;
  }
  binding.vertices[0].offset = {0, 0, -0.5};
  binding.vertices[1].offset = {0, 0, -1.5};
  EXPECT_EQ(vertices_beyond_medial_surface(binding, medial), std::vector<int>{1});
}

}  // namespace
}  // namespace facewarp
