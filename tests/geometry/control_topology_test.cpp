// Control topologies of small hand-drawn layouts with exact expected triangles, random layouts checked
// for the Delaunay, boundary and Euler properties, mirroring, and every kind of bad layout.
#include "geometry/control_topology.h"

#include <random>

#include <gtest/gtest.h>

#include "geometry/topology_checks.h"

namespace facewarp {
namespace {

using test::triangle_set;
using Triangles = std::set<std::array<int, 3>>;

TopologyInput layout(std::vector<glm::dvec2> points, std::vector<TopologyBoundary> boundaries,
                     TopologyMode mode = TopologyMode::conforming) {
  TopologyInput input;
  input.points = std::move(points);
  for (size_t i = 0; i < input.points.size(); ++i) input.names.push_back("m" + std::to_string(i));
  input.boundaries = std::move(boundaries);
  input.mode = mode;
  return input;
}

ControlTopology build(const TopologyInput& input) {
  auto result = build_control_topology(input);
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  return result.ok() ? *result : ControlTopology{};
}

std::string error_of(const TopologyInput& input) {
  auto result = build_control_topology(input);
  EXPECT_FALSE(result.ok());
  return result.ok() ? "" : result.error().message;
}

//   3-------2
//   | \   / |
//   |   4   |      a square with a marker in the middle: four triangles around it
//   | /   \ |
//   0-------1
TEST(ControlTopology, SquareWithCentre) {
  auto input = layout({{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 1}}, {{"mask", BoundaryKind::mask, {0, 1, 2, 3}}});
  auto topology = build(input);
  EXPECT_EQ(triangle_set(topology.triangles), (Triangles{{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {0, 4, 3}}));
  EXPECT_TRUE(topology.steiner.empty());
  EXPECT_EQ(topology.euler_characteristic(), 1);  // a disc: 2 - 2g - b with b = 1
  test::expect_loops_kept(topology, input);
}

//            2
//          /   \          the mask's bottom segment 0-1 passes between 4 (inside, just above it)
//        /   4   \        and 5 (outside, just below it), so the Delaunay triangulation has the edge
//      0 ---s--- 1        4-5 across it. Conforming mode inserts its midpoint s (parent 0-1, t = 1/2);
//           5             constrained mode keeps 0-1 without new points.
TEST(ControlTopology, ConformingInsertsTheMidpointOfABrokenSegment) {
  // 3 = the marker drawn as 4 above, 4 = the one drawn as 5.
  auto input = layout({{0, 0}, {4, 0}, {2, 3}, {2, 0.3}, {2, -0.3}}, {{"mask", BoundaryKind::mask, {0, 1, 2}}});
  auto topology = build(input);
  ASSERT_EQ(topology.steiner.size(), 1u);
  EXPECT_EQ(topology.steiner[0].a, 0);
  EXPECT_EQ(topology.steiner[0].b, 1);
  EXPECT_EQ(topology.steiner[0].t, 0.5);
  const int s = 5;
  EXPECT_EQ(topology.domain_points[s], glm::dvec2(2, 0));
  EXPECT_EQ(triangle_set(topology.triangles), (Triangles{{0, s, 3}, {1, 3, s}, {1, 2, 3}, {0, 3, 2}}));
  EXPECT_EQ(topology.boundary_vertices[0], (std::vector<int>{0, s, 1, 2}));
  ASSERT_EQ(topology.warnings.size(), 1u);  // marker m4 lies outside the mask
  EXPECT_NE(topology.warnings[0].find("m4"), std::string::npos);
  test::expect_empty_circumcircles(topology, topology.domain_points);
  test::expect_loops_kept(topology, input);

  input.mode = TopologyMode::constrained;
  auto constrained = build(input);
  EXPECT_TRUE(constrained.steiner.empty());
  EXPECT_EQ(triangle_set(constrained.triangles), (Triangles{{0, 1, 3}, {1, 2, 3}, {0, 3, 2}}));
  test::expect_loops_kept(constrained, input);
}

//   3-----------------2
//   |   7---------6   |      an eye opening inside the mask: the ring between them stays, the
//   |   |  (hole) |   |      inside of 4-5-6-7 goes; the trapezoids are not isosceles, so every
//   |   4---------5   |      diagonal is decided by the empty-circle test.
//   0-----------------1
TEST(ControlTopology, OpeningLeavesAHole) {
  auto input = layout({{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1.2, 1}, {3.2, 1}, {3.0, 3.1}, {1.1, 2.8}},
                      {{"mask", BoundaryKind::mask, {0, 1, 2, 3}}, {"eye", BoundaryKind::eye, {4, 5, 6, 7}}});
  auto topology = build(input);
  EXPECT_EQ(topology.triangles.size(), 8u);
  EXPECT_EQ(topology.euler_characteristic(), 0);  // b = 2
  EXPECT_EQ(topology.boundary_loop_count(), 2);
  // Bottom trapezoid 0-1-5-4: the angles at 1 and 4 sum past 180°, so the diagonal is 1-4... checked
  // directly: the diagonal 0-5 would leave 4 inside the circle through 0, 1, 5.
  auto set = triangle_set(topology.triangles);
  EXPECT_TRUE(set.count(test::canonical({0, 1, 4})));
  EXPECT_TRUE(set.count(test::canonical({1, 5, 4})));
  for (const auto& t : topology.triangles)
    EXPECT_FALSE(t[0] >= 4 && t[1] >= 4 && t[2] >= 4) << "a triangle inside the opening survived";
  test::expect_empty_circumcircles(topology, topology.domain_points);
  test::expect_loops_kept(topology, input);
  test::expect_oriented_manifold(topology);
}

// A loop given clockwise is kept just the same, in its own order.
TEST(ControlTopology, LoopOrientationDoesNotMatter) {
  auto input = layout({{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1.2, 1}, {3.2, 1}, {3.0, 3.1}, {1.1, 2.8}},
                      {{"mask", BoundaryKind::mask, {3, 2, 1, 0}}, {"eye", BoundaryKind::eye, {7, 6, 5, 4}}});
  auto topology = build(input);
  EXPECT_EQ(topology.triangles.size(), 8u);
  test::expect_loops_kept(topology, input);
  test::expect_oriented_manifold(topology);
}

// Random faces: a mask on an ellipse, a thin mouth, two eyes, interior markers. Both modes must keep
// every loop, have χ = 2 - 2g - b = -2, and conforming results must be Delaunay.
TEST(ControlTopology, RandomLayoutsKeepLoopsAndAreDelaunay) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<glm::dvec2> points;
    std::vector<TopologyBoundary> boundaries;
    auto ring = [&](const std::string& name, BoundaryKind kind, glm::dvec2 centre, glm::dvec2 radius, int n) {
      TopologyBoundary boundary{name, kind, {}};
      double phase = unit(random);
      for (int i = 0; i < n; ++i) {
        double angle = 2 * M_PI * (i + 0.3 * phase) / n;
        boundary.markers.push_back(static_cast<int>(points.size()));
        points.push_back(centre + radius * glm::dvec2(std::cos(angle), std::sin(angle)) * (0.95 + 0.1 * unit(random)));
      }
      boundaries.push_back(boundary);
    };
    ring("mask", BoundaryKind::mask, {0, 0}, {7, 9}, 14 + trial % 7);
    ring("mouth", BoundaryKind::mouth, {0, -4}, {2.5, 0.25 + 0.5 * unit(random)}, 8);
    ring("eye_L", BoundaryKind::eye, {2.6, 2}, {1.2, 0.5}, 6);
    ring("eye_R", BoundaryKind::eye, {-2.6, 2}, {1.2, 0.5}, 6);
    // Interior markers away from the openings.
    while (points.size() < 80) {
      glm::dvec2 p(14 * unit(random) - 7, 18 * unit(random) - 9);
      if ((p.x * p.x) / 40.0 + (p.y * p.y) / 70.0 > 1.0) continue;
      auto near = [&](glm::dvec2 c, glm::dvec2 r) { return glm::length((p - c) / r) < 1.5; };
      if (near({0, -4}, {2.5, 0.8}) || near({2.6, 2}, {1.2, 0.6}) || near({-2.6, 2}, {1.2, 0.6})) continue;
      points.push_back(p);
    }
    for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
      auto input = layout(points, boundaries, mode);
      auto topology = build(input);
      EXPECT_EQ(topology.euler_characteristic(), -2) << "trial " << trial;
      EXPECT_EQ(topology.boundary_loop_count(), 4) << "trial " << trial;
      test::expect_loops_kept(topology, input);
      test::expect_oriented_manifold(topology);
      if (mode == TopologyMode::conforming)
        test::expect_empty_circumcircles(topology, topology.domain_points);
      else
        EXPECT_TRUE(topology.steiner.empty());
    }
  }
}

// A steep mask edge next to a marker forces several levels of splits: each inserted point names its
// parent piece, and parents come before children.
TEST(ControlTopology, SteinerHierarchyIsTopDown) {
  auto input = layout({{0, 0}, {8, 0}, {4, 6}, {4, 0.15}, {2, 0.1}, {6, -0.1}, {3, -0.12}},
                      {{"mask", BoundaryKind::mask, {0, 1, 2}}});
  auto topology = build(input);
  ASSERT_GE(topology.steiner.size(), 2u);
  for (size_t k = 0; k < topology.steiner.size(); ++k) {
    const auto& s = topology.steiner[k];
    int self = topology.marker_count + static_cast<int>(k);
    EXPECT_LT(s.a, self);
    EXPECT_LT(s.b, self);
    EXPECT_EQ(topology.domain_points[self], 0.5 * (topology.domain_points[s.a] + topology.domain_points[s.b]));
  }
  test::expect_empty_circumcircles(topology, topology.domain_points);
  test::expect_loops_kept(topology, input);
}

//        7 (top, midline)
//    6 /   \ 8             a symmetric face: midline 7-4-3-1-0, pairs (8,6), (5,2)... left side
//   |  5 4 2  |            is x > 0. The right side markers are moved a little: the connectivity is
//    9 \ 3  / 10           still the exact mirror of the left half.
//        1
//        0
TEST(ControlTopology, MirroredTopologyIsExactlySymmetric) {
  std::vector<glm::dvec2> left = {{3, 4}, {1.4, 1.6}, {3.3, 0.2}, {1.2, -1.5}, {2.8, -3}, {0.9, -4.1}};
  std::vector<glm::dvec2> midline = {{0, 6}, {0, 2.2}, {0, -0.4}, {0, -2.5}, {0, -5.5}};
  std::vector<glm::dvec2> points = midline;
  for (auto p : left) points.push_back(p);
  for (auto p : left) points.push_back({-p.x + 0.05 * p.y, p.y + 0.03});
  // Indices: midline 0..4, left 5..10, right 11..16. Mask: top, left outer ring, bottom, right ring.
  auto input = layout(points, {{"mask", BoundaryKind::mask, {4, 9, 7, 5, 0, 11, 13, 15}},
                               {"midline", BoundaryKind::midline, {0, 1, 2, 3, 4}}});
  input.mirror = true;
  input.partner.resize(points.size());
  input.mirror_left.assign(points.size(), false);
  for (int m = 0; m < 5; ++m) input.partner[m] = m;
  for (int k = 0; k < 6; ++k) {
    input.partner[5 + k] = 11 + k;
    input.partner[11 + k] = 5 + k;
    input.mirror_left[5 + k] = true;
  }
  for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
    input.mode = mode;
    auto topology = build(input);
    test::expect_mirror_symmetric(topology);
    test::expect_oriented_manifold(topology);
    test::expect_loops_kept(topology, input);
    EXPECT_EQ(topology.euler_characteristic(), 1);
    // The midline is inside the face: each of its segments has a triangle on both sides.
    int interior_edges = 0;
    for (const auto& t : topology.triangles)
      for (int i = 0; i < 3; ++i)
        interior_edges += (t[i] < 5 && t[(i + 1) % 3] < 5 && std::abs(t[i] - t[(i + 1) % 3]) == 1);
    EXPECT_EQ(interior_edges, 8);
  }
}

TEST(ControlTopology, MirrorNeedsPartners) {
  auto input = layout({{0, 2}, {0, -2}, {1, 0}, {-1, 0}, {0.4, 0.5}},
                      {{"mask", BoundaryKind::mask, {1, 2, 0, 3}}, {"midline", BoundaryKind::midline, {0, 1}}});
  input.mirror = true;
  input.partner = {0, 1, 3, 2, -1};
  input.mirror_left = {false, false, true, false, false};
  EXPECT_NE(error_of(input).find("'m4' has no mirror partner"), std::string::npos);
  input.boundaries.pop_back();
  input.partner[4] = 4;
  EXPECT_NE(error_of(input).find("needs a boundary of kind 'midline'"), std::string::npos);
}

TEST(ControlTopology, BadLayoutsAreNamed) {
  const std::vector<glm::dvec2> square = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 1}, {3, 1}, {3, 3}, {1, 3}};
  auto mask = TopologyBoundary{"mask", BoundaryKind::mask, {0, 1, 2, 3}};
  // Self-crossing (bow-tie) loop.
  std::vector<glm::dvec2> corners(square.begin(), square.begin() + 4);
  EXPECT_NE(error_of(layout(corners, {{"mask", BoundaryKind::mask, {0, 1, 3, 2}}})).find("crosses itself"),
            std::string::npos);
  // Two loops crossing: the mouth's first segment runs through the eye's bottom segment.
  auto crossing = square;
  crossing.push_back({2, 0.5});
  crossing.push_back({2.5, 2});
  crossing.push_back({1.5, 2});
  EXPECT_NE(error_of(layout(crossing,
                            {mask, {"eye", BoundaryKind::eye, {4, 5, 6}}, {"mouth", BoundaryKind::mouth, {8, 9, 10}}}))
                .find("boundaries cross"),
            std::string::npos);
  // An opening outside the mask.
  auto outside = square;
  outside.push_back({6, 6});
  outside.push_back({7, 6});
  outside.push_back({6.5, 7});
  EXPECT_NE(error_of(layout(outside, {mask, {"eye", BoundaryKind::eye, {8, 9, 10}}})).find("not inside the mask"),
            std::string::npos);
  // Too short a loop.
  EXPECT_NE(error_of(layout(square, {{"eye", BoundaryKind::eye, {4, 5}}})).find("at least 3"), std::string::npos);
  // Coincident markers.
  auto doubled = square;
  doubled.push_back({1, 1});
  EXPECT_NE(error_of(layout(doubled, {mask})).find("'m4' and 'm8' coincide"), std::string::npos);
  // Collinear markers.
  EXPECT_NE(error_of(layout({{0, 0}, {1, 1}, {2, 2}, {3, 3}}, {})).find("collinear"), std::string::npos);
  // All markers in one point.
  EXPECT_NE(error_of(layout({{1, 1}, {1, 1}, {1, 1}}, {})).find("same point"), std::string::npos);
  // A marker on a boundary segment.
  auto on_segment = square;
  on_segment.push_back({2, 0});
  EXPECT_NE(error_of(layout(on_segment, {mask})).find("'m8' lies on segment m0–m1"), std::string::npos);
  // Nested openings.
  auto nested = square;
  nested.push_back({1.8, 1.8});
  nested.push_back({2.2, 1.8});
  nested.push_back({2, 2.2});
  EXPECT_NE(
      error_of(
          layout(nested, {mask, {"eye", BoundaryKind::eye, {4, 5, 6, 7}}, {"mouth", BoundaryKind::mouth, {8, 9, 10}}}))
          .find("inside opening"),
      std::string::npos);
  // A marker twice in one loop.
  EXPECT_NE(error_of(layout(square, {{"mask", BoundaryKind::mask, {0, 1, 2, 1}}})).find("twice"), std::string::npos);
}

}  // namespace
}  // namespace facewarp
