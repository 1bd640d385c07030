// Property checks on control topologies, shared by the hand-drawn, random and real-data tests.
#pragma once

#include <algorithm>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "geometry/control_topology.h"

namespace facewarp::test {

inline std::array<int, 3> canonical(std::array<int, 3> t) {
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return t;
}

inline std::set<std::array<int, 3>> triangle_set(const std::vector<std::array<int, 3>>& triangles) {
  std::set<std::array<int, 3>> result;
  for (const auto& t : triangles) result.insert(canonical(t));
  return result;
}

// No point of `points` strictly inside any triangle's circumcircle (relative tolerance for
// floating-point, well below any real violation).
inline void expect_empty_circumcircles(const ControlTopology& topology, const std::vector<glm::dvec2>& points) {
  for (const auto& t : topology.triangles) {
    const auto &a = topology.domain_points[t[0]], &b = topology.domain_points[t[1]], &c = topology.domain_points[t[2]];
    double scale = glm::length(b - a) + glm::length(c - a);
    for (size_t i = 0; i < points.size(); ++i) {
      glm::dvec2 p = points[i];
      glm::dvec2 ap = a - p, bp = b - p, cp = c - p;
      double det = (ap.x * ap.x + ap.y * ap.y) * (bp.x * cp.y - cp.x * bp.y) -
                   (bp.x * bp.x + bp.y * bp.y) * (ap.x * cp.y - cp.x * ap.y) +
                   (cp.x * cp.x + cp.y * cp.y) * (ap.x * bp.y - bp.x * ap.y);
      EXPECT_LE(det, 1e-9 * scale * scale * scale * scale)
          << "point " << i << " is inside the circumcircle of triangle " << t[0] << " " << t[1] << " " << t[2];
    }
  }
}

// Triangles counter-clockwise, every edge shared by at most two consistently oriented triangles.
inline void expect_oriented_manifold(const ControlTopology& topology) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : topology.triangles) {
    const auto &a = topology.domain_points[t[0]], &b = topology.domain_points[t[1]], &c = topology.domain_points[t[2]];
    EXPECT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0.0) << "clockwise triangle";
    for (int i = 0; i < 3; ++i) {
      int uses = ++directed[std::pair{t[i], t[(i + 1) % 3]}];
      EXPECT_EQ(uses, 1) << "edge used twice the same way";
    }
  }
}

// The edges with one triangle are exactly the pieces of the loops (mask and openings), each loop's
// vertex list visits its markers in the given order, and every inserted point of a segment lies
// strictly inside that segment.
inline void expect_loops_kept(const ControlTopology& topology, const TopologyInput& input) {
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : topology.triangles)
    for (int i = 0; i < 3; ++i) ++count[std::minmax(t[i], t[(i + 1) % 3])];
  std::set<std::pair<int, int>> border, loop_pieces;
  for (const auto& [edge, n] : count)
    if (n == 1) border.insert(edge);
  for (size_t k = 0; k < input.boundaries.size(); ++k) {
    const auto& boundary = input.boundaries[k];
    const auto& vertices = topology.boundary_vertices[k];
    std::vector<int> markers;
    for (int v : vertices)
      if (v < topology.marker_count) markers.push_back(v);
    EXPECT_EQ(markers, boundary.markers) << "boundary " << boundary.name << " lost its order";
    bool loop = boundary.kind != BoundaryKind::midline;
    for (size_t i = 0; i + (loop ? 0 : 1) < vertices.size(); ++i) {
      int a = vertices[i], b = vertices[(i + 1) % vertices.size()];
      if (loop) loop_pieces.insert(std::minmax(a, b));
      if (loop)
        EXPECT_EQ(count[std::minmax(a, b)], 1)
            << boundary.name << " piece " << a << "-" << b << " is not a border edge";
      else
        EXPECT_GE(count[std::minmax(a, b)], 0);
    }
    // Inserted points lie strictly between the two markers of their segment.
    for (size_t i = 0; i < vertices.size();) {
      size_t j = i + 1;
      while (j < vertices.size() && vertices[j] >= topology.marker_count) ++j;
      if (j >= vertices.size() && !loop) break;
      glm::dvec2 a = topology.domain_points[vertices[i]];
      glm::dvec2 b = topology.domain_points[vertices[j % vertices.size()]];
      for (size_t k2 = i + 1; k2 < j; ++k2) {
        glm::dvec2 p = topology.domain_points[vertices[k2]];
        double t = glm::dot(p - a, b - a) / glm::dot(b - a, b - a);
        EXPECT_GT(t, 0.0);
        EXPECT_LT(t, 1.0);
        EXPECT_NEAR(glm::length(a + t * (b - a) - p), 0.0, 1e-9 * glm::length(b - a));
      }
      i = j;
    }
  }
  EXPECT_EQ(border, loop_pieces) << "the border of the triangulation is not exactly the loops";
}

// Mirror-symmetric: the image of every triangle, with its orientation reversed, is a triangle.
inline void expect_mirror_symmetric(const ControlTopology& topology) {
  auto triangles = triangle_set(topology.triangles);
  for (const auto& t : topology.triangles) {
    std::array<int, 3> image = {topology.mirror[t[0]], topology.mirror[t[2]], topology.mirror[t[1]]};
    EXPECT_TRUE(triangles.count(canonical(image)))
        << "triangle " << t[0] << " " << t[1] << " " << t[2] << " has no mirror image";
  }
  for (size_t v = 0; v < topology.mirror.size(); ++v) EXPECT_EQ(topology.mirror[topology.mirror[v]], int(v));
}

}  // namespace facewarp::test
