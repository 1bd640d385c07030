// The control surface: it interpolates the markers, its edge curves lie in the tangent planes, it is
// continuous, G1 at corners and edge midpoints with a small measured defect elsewhere, planar for
// coplanar markers, and moves rigidly with rigidly moved markers.
#include "geometry/control_surface.h"

#include <random>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

namespace facewarp {
namespace {

// The octahedron's upper half refined once, on the unit sphere: a cap of 4 × 4 triangles with a border.
struct Cap {
  std::vector<glm::dvec3> positions;
  ControlTopology topology;
};

Cap sphere_cap() {
  Cap cap;
  std::vector<glm::dvec3> corners = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  cap.positions = corners;
  std::map<std::pair<int, int>, int> middle;
  auto mid = [&](int a, int b) {
    auto key = std::minmax(a, b);
    auto found = middle.find(key);
    if (found != middle.end()) return found->second;
    cap.positions.push_back(glm::normalize(cap.positions[a] + cap.positions[b]));
    return middle[key] = static_cast<int>(cap.positions.size()) - 1;
  };
  for (int k = 0; k < 4; ++k) {
    int a = 0, b = 1 + k, c = 1 + (k + 1) % 4;
    int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    for (auto t : std::vector<std::array<int, 3>>{{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}})
      cap.topology.triangles.push_back(t);
  }
  cap.topology.marker_count = static_cast<int>(cap.positions.size());
  cap.topology.domain_points.resize(cap.positions.size());
  return cap;
}

ControlSurface surface_of(const Cap& cap, const std::vector<glm::dvec3>& positions, const EdgeOffsets& offsets = {}) {
  ControlSurface surface(make_control_mesh(cap.topology));
  surface.update(positions, offsets);
  return surface;
}

TEST(ControlSurface, InterpolatesMarkersAndIsContinuous) {
  Cap cap = sphere_cap();
  ControlSurface surface = surface_of(cap, cap.positions);
  const ControlMesh& mesh = surface.mesh();
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i) {
      glm::dvec3 w(0.0);
      w[i] = 1.0;
      EXPECT_LT(glm::length(surface.evaluate(int(t), w).position - cap.positions[mesh.triangles[t][i]]), 1e-15);
    }
  // Both sides of every macro-edge and split edge give the same points.
  for (size_t e = 0; e < mesh.edges.size(); ++e) {
    auto [t0, t1] = mesh.edge_triangles[e];
    if (t1 < 0) continue;
    for (double s : {0.1, 0.37, 0.5, 0.9}) {
      auto weights = [&](int t) { return weights_on_edge(mesh, t, mesh.edges[e][0], mesh.edges[e][1], s); };
      EXPECT_LT(glm::length(surface.evaluate(t0, weights(t0)).position - surface.evaluate(t1, weights(t1)).position),
                1e-14);
    }
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (double a : {0.05, 0.2, 0.31}) {
      glm::dvec3 on_split(1.0 - 2 * a, a, a);  // on the split edge from corner 0 to the centre
      ControlSurface::MicroPoint m1{int(3 * t + 1), 0.0, 1.0 - 3 * a};
      ControlSurface::MicroPoint m2{int(3 * t + 2), 1.0 - 3 * a, 0.0};
      glm::dvec3 p1 = evaluate(surface.micro_patches()[m1.patch], m1.u, m1.v).position;
      glm::dvec3 p2 = evaluate(surface.micro_patches()[m2.patch], m2.u, m2.v).position;
      EXPECT_LT(glm::length(p1 - p2), 1e-14);
      EXPECT_LT(glm::length(surface.evaluate(int(t), on_split).position - p1), 1e-14);
    }
}

TEST(ControlSurface, EdgeCurvePointsLieInTheTangentPlanes) {
  Cap cap = sphere_cap();
  EdgeOffsets offsets(make_control_mesh(cap.topology).edges.size());
  offsets[3][0] = {0.05, -0.1};
  offsets[7][1] = {-0.02, 0.2};
  for (const EdgeOffsets& o : {EdgeOffsets{}, offsets}) {
    ControlSurface surface = surface_of(cap, cap.positions, o);
    for (size_t e = 0; e < surface.mesh().edges.size(); ++e)
      for (int end = 0; end < 2; ++end) {
        int l = surface.mesh().edges[e][end];
        double off_plane =
            glm::dot(surface.edge_point(int(e), end) - surface.positions()[l], surface.vertex_normals()[l]);
        EXPECT_NEAR(off_plane, 0.0, 1e-15) << "edge " << e << " end " << end;
      }
  }
  // The sign matters: for a chord of the unit sphere, the inner point is pushed outwards.
  glm::dvec3 pl(1, 0, 0), pm(0, 1, 0), n = glm::normalize(pl + pm);
  glm::dvec3 b = edge_curve_point(pl, pm, pl, n);
  EXPECT_NEAR(glm::dot(b - pl, pl), 0.0, 1e-15);
  EXPECT_GT(glm::length(b), glm::length((2.0 * pl + pm) / 3.0));
}

TEST(ControlSurface, OffsetsMoveTheirEdgeOnly) {
  Cap cap = sphere_cap();
  ControlSurface plain = surface_of(cap, cap.positions);
  EdgeOffsets offsets(plain.mesh().edges.size());
  offsets[5][0] = {0.1, 0.1};
  ControlSurface offset = surface_of(cap, cap.positions, offsets);
  for (size_t e = 0; e < plain.mesh().edges.size(); ++e)
    for (int end = 0; end < 2; ++end) {
      double moved = glm::length(offset.edge_point(int(e), end) - plain.edge_point(int(e), end));
      if (e == 5 && end == 0)
        EXPECT_GT(moved, 0.01);
      else
        EXPECT_EQ(moved, 0.0);
    }
}

TEST(ControlSurface, CoplanarMarkersGiveAPlane) {
  Cap cap = sphere_cap();
  std::vector<glm::dvec3> flat;
  glm::dvec3 normal = glm::normalize(glm::dvec3(0.3, -0.2, 1.0));
  for (const auto& p : cap.positions) flat.push_back(p - glm::dot(p, normal) * normal + 2.0 * normal);
  ControlSurface surface = surface_of(cap, flat);
  for (const auto& patch : surface.micro_patches())
    for (const auto& b : patch) EXPECT_NEAR(glm::dot(b, normal), 2.0, 1e-14);
}

TEST(ControlSurface, RigidMotionsMoveItRigidly) {
  Cap cap = sphere_cap();
  ControlSurface rest = surface_of(cap, cap.positions);
  glm::dquat rotation = glm::angleAxis(0.7, glm::normalize(glm::dvec3(1, 2, -0.5)));
  glm::dvec3 shift(3, -1, 2);
  std::vector<glm::dvec3> moved;
  for (const auto& p : cap.positions) moved.push_back(rotation * p + shift);
  ControlSurface surface = surface_of(cap, moved);
  for (size_t k = 0; k < rest.micro_patches().size(); ++k)
    for (int i = 0; i < 10; ++i)
      EXPECT_LT(glm::length(surface.micro_patches()[k][i] - (rotation * rest.micro_patches()[k][i] + shift)), 1e-13);
}

TEST(ControlSurface, G1AtCornersAndMidpointsWithASmallDefect) {
  Cap cap = sphere_cap();
  ControlSurface surface = surface_of(cap, cap.positions);
  const ControlMesh& mesh = surface.mesh();
  for (size_t e = 0; e < mesh.edges.size(); ++e) {
    auto [t0, t1] = mesh.edge_triangles[e];
    if (t1 < 0) continue;
    for (double s : {1e-9, 0.5, 1.0 - 1e-9}) {
      auto weights = [&](int t) { return weights_on_edge(mesh, t, mesh.edges[e][0], mesh.edges[e][1], s); };
      glm::dvec3 n0 = surface.evaluate(t0, weights(t0)).normal, n1 = surface.evaluate(t1, weights(t1)).normal;
      EXPECT_LT(glm::length(glm::cross(n0, n1)), 1e-7) << "edge " << e << " at " << s;
      EXPECT_GT(glm::dot(n0, n1), 0.0);
    }
  }
  G1Defect defect = measure_g1_defect(surface);
  EXPECT_LT(defect.max_split_edge_degrees, 1e-6);
  EXPECT_GT(defect.max_macro_edge_degrees, 0.0);  // the scheme is not exactly G1 in between
  EXPECT_LT(defect.max_macro_edge_degrees, 2.0);
  // Away from the border (whose vertex normals lean inwards), the surface is much closer to the sphere
  // than the flat polyhedron it interpolates. Triangles 0, 4, 8, 12 have interior corners only.
  double surface_error = 0.0, flat_error = 0.0;
  for (int t : {0, 4, 8, 12}) {
    for (glm::dvec3 w : {glm::dvec3(1, 1, 1) / 3.0, glm::dvec3(0.5, 0.25, 0.25), glm::dvec3(0.1, 0.45, 0.45)}) {
      surface_error = std::max(surface_error, std::abs(glm::length(surface.evaluate(t, w).position) - 1.0));
      glm::dvec3 flat = w[0] * cap.positions[mesh.triangles[t][0]] + w[1] * cap.positions[mesh.triangles[t][1]] +
                        w[2] * cap.positions[mesh.triangles[t][2]];
      flat_error = std::max(flat_error, std::abs(glm::length(flat) - 1.0));
    }
  }
  EXPECT_LT(surface_error, 0.2 * flat_error);
}

// Steiner points move onto the edge curve of their parent segment.
TEST(ControlSurface, SteinerPointsLieOnTheirParentCurve) {
  Cap cap = sphere_cap();
  // Split the border edge between corner markers 1 and its midpoint neighbour: take the triangle
  // (ab, b, bc) of the first face and replace b's border edge by two through a Steiner point.
  // Split the interior edge from the top (vertex 0) to its neighbour in triangle 0, in both triangles.
  ControlTopology topology = cap.topology;
  int a = 0, b = topology.triangles[0][1];
  int s = topology.marker_count;
  topology.steiner.push_back({a, b, 0.5});
  topology.domain_points.push_back({0, 0});
  for (size_t t = 0, n = topology.triangles.size(); t < n; ++t) {
    auto tri = topology.triangles[t];
    for (int i = 0; i < 3; ++i) {
      int u = tri[i], v = tri[(i + 1) % 3], w = tri[(i + 2) % 3];
      if ((u == a && v == b) || (u == b && v == a)) {
        topology.triangles[t] = {u, s, w};
        topology.triangles.push_back({s, v, w});
      }
    }
  }
  ControlSurface surface(make_control_mesh(topology));
  surface.update(cap.positions);
  glm::dvec3 p = surface.positions()[s];
  EXPECT_NEAR(glm::length(p), 1.0, 5e-3);  // the parent curve follows the sphere
  glm::dvec3 chord = 0.5 * (cap.positions[a] + cap.positions[b]);
  EXPECT_GT(glm::length(p), glm::length(chord));
}

}  // namespace
}  // namespace facewarp
