// Tests of the procedural head: topology and quality of the face shell (manifold, one outer border and three
// openings, outward orientation, angles), its texture coordinates and symmetry, determinism, and the marker
// template (on the surface, mirror pairs, well-formed boundaries as seen from the front).

#include "geometry/procedural_head.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/control_topology.h"

namespace facewarp {
namespace {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;

const ProceduralHead& default_head() {
  static const ProceduralHead head = make_procedural_head();
  return head;
}

double corner_angle(Vec3 at, Vec3 a, Vec3 b) {
  return std::atan2(glm::length(glm::cross(a - at, b - at)), glm::dot(a - at, b - at));
}

double min_angle_degrees(const Mesh& mesh) {
  double smallest = 180.0;
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) {
      double angle = corner_angle(mesh.positions[t[i]], mesh.positions[t[(i + 1) % 3]], mesh.positions[t[(i + 2) % 3]]);
      smallest = std::min(smallest, angle * 180.0 / std::numbers::pi);
    }
  return smallest;
}

// Directed edges with the number of triangles using each.
std::map<std::pair<int, int>, int> directed_edges(const Mesh& mesh) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++edges[{t[i], t[(i + 1) % 3]}];
  return edges;
}

// Boundary loops as vertex sequences, following boundary edges (those without a reverse twin).
std::vector<std::vector<int>> boundary_loops(const Mesh& mesh) {
  std::map<int, int> next;
  auto edges = directed_edges(mesh);
  for (const auto& [edge, count] : edges)
    if (!edges.count({edge.second, edge.first})) next[edge.first] = edge.second;
  std::vector<std::vector<int>> loops;
  std::set<int> visited;
  for (const auto& [start, unused] : next) {
    if (visited.count(start)) continue;
    std::vector<int> loop;
    for (int v = start; !visited.count(v); v = next.at(v)) {
      visited.insert(v);
      loop.push_back(v);
    }
    loops.push_back(loop);
  }
  return loops;
}

double point_segment_distance(Vec3 p, Vec3 a, Vec3 b) {
  Vec3 ab = b - a;
  double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

double point_triangle_distance(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  Vec3 n = glm::cross(b - a, c - a);
  double area2 = glm::dot(n, n);
  if (area2 > 0.0) {
    double u = glm::dot(glm::cross(c - b, p - b), n) / area2;
    double v = glm::dot(glm::cross(a - c, p - c), n) / area2;
    if (u >= 0.0 && v >= 0.0 && u + v <= 1.0) return std::abs(glm::dot(p - a, n)) / std::sqrt(area2);
  }
  return std::min({point_segment_distance(p, a, b), point_segment_distance(p, b, c), point_segment_distance(p, c, a)});
}

double distance_to_mesh(const Mesh& mesh, Vec3 p) {
  double best = INFINITY;
  for (const auto& t : mesh.triangles)
    best = std::min(best, point_triangle_distance(p, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]));
  return best;
}

std::map<std::string, Vec3> markers_by_name(const ProceduralHead& head) {
  std::map<std::string, Vec3> markers;
  for (const auto& marker : head.markers) markers[marker.name] = marker.position;
  return markers;
}

const TemplateBoundary& boundary(const ProceduralHead& head, const std::string& name) {
  for (const auto& b : head.boundaries)
    if (b.name == name) return b;
  throw std::out_of_range("no boundary " + name);
}

// The loop as seen from the front: orthographic onto x-y.
std::vector<Vec2> front_view(const ProceduralHead& head, const TemplateBoundary& loop) {
  auto markers = markers_by_name(head);
  std::vector<Vec2> points;
  for (const auto& name : loop.markers) points.push_back({markers.at(name).x, markers.at(name).y});
  return points;
}

double signed_area(const std::vector<Vec2>& polygon) {
  double area = 0.0;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++)
    area += polygon[j].x * polygon[i].y - polygon[i].x * polygon[j].y;
  return 0.5 * area;
}

double cross(Vec2 a, Vec2 b, Vec2 c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  return cross(a, b, c) * cross(a, b, d) < 0.0 && cross(c, d, a) * cross(c, d, b) < 0.0;
}

double point_segment_distance_2d(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 ab = b - a;
  double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

// ------------------------------------------------------------------------------------------------ mesh

TEST(ProceduralHead, HasAFewThousandVerticesAndOnePolygonPerTriangle) {
  const Mesh& mesh = default_head().mesh;
  EXPECT_GE(mesh.positions.size(), 3000u);
  EXPECT_LE(mesh.positions.size(), 6000u);
  ASSERT_EQ(mesh.triangle_polygon.size(), mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) EXPECT_EQ(mesh.triangle_polygon[t], static_cast<int>(t));
  EXPECT_EQ(mesh.polygon_count, static_cast<int>(mesh.triangles.size()));
}

TEST(ProceduralHead, IsHeadSized) {
  const Mesh& mesh = default_head().mesh;
  Vec3 low(INFINITY), high(-INFINITY);
  for (Vec3 p : mesh.positions) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  EXPECT_NEAR(high.x - low.x, 15.0, 1.5);  // ear to ear
  EXPECT_NEAR(high.y - low.y, 22.0, 1.5);  // top of the forehead to under the chin
  EXPECT_GT(high.z - low.z, 12.0);         // a front mask, open at the back
  EXPECT_LT(high.z - low.z, 18.0);
}

TEST(ProceduralHead, HasNoDuplicateOrUnreferencedVertices) {
  const Mesh& mesh = default_head().mesh;
  std::vector<Vec3> sorted = mesh.positions;
  std::sort(sorted.begin(), sorted.end(), [](Vec3 a, Vec3 b) { return a.x < b.x; });
  // Across the thin mouth opening, near its corners, distinct vertices come within a few tenths of a mm.
  constexpr double kDuplicate = 1e-4;
  double closest = INFINITY;
  for (size_t i = 0; i < sorted.size(); ++i)
    for (size_t j = i + 1; j < sorted.size() && sorted[j].x - sorted[i].x < kDuplicate; ++j)
      closest = std::min(closest, glm::length(sorted[j] - sorted[i]));
  EXPECT_GT(closest, kDuplicate);

  std::vector<bool> used(mesh.positions.size(), false);
  for (const auto& t : mesh.triangles)
    for (int v : t) {
      ASSERT_GE(v, 0);
      ASSERT_LT(v, static_cast<int>(mesh.positions.size()));
      used[v] = true;
    }
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);
  for (const auto& t : mesh.triangles) EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
}

TEST(ProceduralHead, IsAnOrientedManifoldWithFourBoundaryLoops) {
  const Mesh& mesh = default_head().mesh;
  auto edges = directed_edges(mesh);
  // Each directed edge once: interior edges are shared by two triangles with opposite orientation.
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 1) << edge.first << "-" << edge.second;

  // Each vertex's triangles form one fan (a disk or, on the border, a half disk).
  std::vector<std::map<int, int>> fans(mesh.positions.size());
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) fans[t[i]][t[(i + 1) % 3]] = t[(i + 2) % 3];
  for (size_t v = 0; v < fans.size(); ++v) {
    const auto& fan = fans[v];
    std::set<int> targets;
    for (const auto& [from, to] : fan) targets.insert(to);
    int starts = 0, start = fan.begin()->first;
    for (const auto& [from, to] : fan)
      if (!targets.count(from)) {
        ++starts;
        start = from;
      }
    ASSERT_LE(starts, 1) << "vertex " << v << " is not manifold";
    size_t walked = 0;
    for (int w = start; fan.count(w) && walked <= fan.size(); w = fan.at(w)) {
      ++walked;
      if (starts == 0 && fan.at(w) == start) break;
    }
    EXPECT_EQ(walked, fan.size()) << "vertex " << v << " has more than one fan";
  }

  size_t undirected = 0;
  for (const auto& [edge, count] : edges)
    if (edge.first < edge.second || !edges.count({edge.second, edge.first})) ++undirected;
  long euler = static_cast<long>(mesh.positions.size()) - static_cast<long>(undirected) +
               static_cast<long>(mesh.triangles.size());
  EXPECT_EQ(euler, -2);  // genus 0 with four boundary loops: 2 - 0 - 4
  EXPECT_EQ(boundary_loops(mesh).size(), 4u);
}

TEST(ProceduralHead, OpeningsAreSmoothCurvesAndTheBorderHasNoCorners) {
  const Mesh& mesh = default_head().mesh;
  auto loops = boundary_loops(mesh);
  ASSERT_EQ(loops.size(), 4u);
  std::sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  for (size_t l = 0; l < loops.size(); ++l) {
    const auto& loop = loops[l];
    int sharp = 0;
    for (size_t i = 0; i < loop.size(); ++i) {
      Vec3 before = mesh.positions[loop[(i + loop.size() - 1) % loop.size()]];
      Vec3 at = mesh.positions[loop[i]], after = mesh.positions[loop[(i + 1) % loop.size()]];
      double turning = std::numbers::pi - corner_angle(at, before, after);
      if (turning > std::numbers::pi / 4) ++sharp;
    }
    // The outer border is the longest loop; eyes and mouth have exactly their two corners.
    EXPECT_EQ(sharp, l == 0 ? 0 : 2) << "loop " << l << " of " << loop.size() << " vertices";
    EXPECT_GT(loop.size(), 20u);
  }
}

TEST(ProceduralHead, TrianglesFaceOutwards) {
  const Mesh& mesh = default_head().mesh;
  Vec3 low(INFINITY), high(-INFINITY);
  for (Vec3 p : mesh.positions) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  const Vec3 centre = 0.5 * (low + high);
  size_t outward = 0, frontmost = 0;
  double front_z = -INFINITY;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    Vec3 centroid = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0;
    if (glm::dot(mesh.triangle_normal(static_cast<int>(t)), centroid - centre) > 0.0) ++outward;
    if (centroid.z > front_z) {
      front_z = centroid.z;
      frontmost = t;
    }
  }
  EXPECT_GE(outward, mesh.triangles.size() * 99 / 100);
  EXPECT_GT(mesh.triangle_normal(static_cast<int>(frontmost)).z, 0.8);  // the tip of the nose looks forward
}

TEST(ProceduralHead, TrianglesAreWellShaped) {
  const Mesh& mesh = default_head().mesh;
  EXPECT_GT(min_angle_degrees(mesh), 20.0);
  double total = 0.0;
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) total += glm::length(mesh.positions[t[i]] - mesh.positions[t[(i + 1) % 3]]);
  double mean_edge = total / (3.0 * static_cast<double>(mesh.triangles.size()));
  HeadOptions defaults;
  EXPECT_GT(mean_edge, 0.7 * defaults.spacing_cm);
  EXPECT_LT(mean_edge, 1.1 * defaults.spacing_cm);
}

TEST(ProceduralHead, HasSeamlessTextureCoordinatesInTheUnitSquare) {
  const Mesh& mesh = default_head().mesh;
  ASSERT_TRUE(mesh.has_uvs());
  ASSERT_EQ(mesh.corner_uvs.size(), 3 * mesh.triangles.size());
  std::map<int, Vec2> uv_of_vertex;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    Vec2 uv[3];
    for (int i = 0; i < 3; ++i) {
      uv[i] = mesh.corner_uvs[3 * t + i];
      EXPECT_GE(uv[i].x, 0.0);
      EXPECT_LE(uv[i].x, 1.0);
      EXPECT_GE(uv[i].y, 0.0);
      EXPECT_LE(uv[i].y, 1.0);
      auto [it, inserted] = uv_of_vertex.emplace(mesh.triangles[t][i], uv[i]);
      EXPECT_EQ(it->second, uv[i]) << "seam at vertex " << mesh.triangles[t][i];
    }
    EXPECT_GT(cross(uv[0], uv[1], uv[2]), 0.0) << "triangle " << t << " is flipped in texture space";
  }
}

TEST(ProceduralHead, IsMirrorSymmetric) {
  const Mesh& mesh = default_head().mesh;
  auto key = [](Vec3 p) { return std::make_tuple(p.x, p.y, p.z); };
  std::set<std::tuple<double, double, double>> positions;
  for (Vec3 p : mesh.positions) positions.insert(key(p));
  for (Vec3 p : mesh.positions) EXPECT_TRUE(positions.count(key({-p.x, p.y, p.z}))) << p.x << " " << p.y;
}

TEST(ProceduralHead, IsDeterministic) {
  ProceduralHead again = make_procedural_head();
  const ProceduralHead& head = default_head();
  EXPECT_EQ(again.mesh.positions, head.mesh.positions);
  EXPECT_EQ(again.mesh.triangles, head.mesh.triangles);
  EXPECT_EQ(again.mesh.corner_uvs, head.mesh.corner_uvs);
  ASSERT_EQ(again.markers.size(), head.markers.size());
  for (size_t i = 0; i < head.markers.size(); ++i) {
    EXPECT_EQ(again.markers[i].name, head.markers[i].name);
    EXPECT_EQ(again.markers[i].position, head.markers[i].position);
  }
}

TEST(ProceduralHead, OtherOptionsGiveValidMeshes) {
  const HeadOptions coarse{0.7, 0.12}, wide_open{0.45, 0.3};
  for (HeadOptions options : {coarse, wide_open}) {
    ProceduralHead head = make_procedural_head(options);
    if (options.spacing_cm == coarse.spacing_cm) {
      EXPECT_LT(head.mesh.positions.size(), default_head().mesh.positions.size() * 6 / 10);
    }
    auto edges = directed_edges(head.mesh);
    for (const auto& [edge, count] : edges) EXPECT_EQ(count, 1);
    EXPECT_EQ(boundary_loops(head.mesh).size(), 4u);
    EXPECT_GT(min_angle_degrees(head.mesh), 20.0);
    for (const auto& marker : head.markers)
      EXPECT_LT(distance_to_mesh(head.mesh, marker.position), 0.05) << marker.name;
  }
}

TEST(ProceduralHead, RejectsUnusableOptions) {
  EXPECT_THROW(make_procedural_head({0.0, 0.12}), std::invalid_argument);
  EXPECT_THROW(make_procedural_head({0.45, 0.0}), std::invalid_argument);
  EXPECT_THROW(make_procedural_head({0.45, -1.0}), std::invalid_argument);
}

// --------------------------------------------------------------------------------------------- markers

TEST(ProceduralHeadMarkers, AreOnTheMesh) {
  const ProceduralHead& head = default_head();
  for (const auto& marker : head.markers) EXPECT_LT(distance_to_mesh(head.mesh, marker.position), 0.05) << marker.name;
}

TEST(ProceduralHeadMarkers, HaveUniqueNamesAndPlausibleCount) {
  const ProceduralHead& head = default_head();
  EXPECT_GE(head.markers.size(), 70u);
  EXPECT_LE(head.markers.size(), 90u);
  std::set<std::string> names;
  for (const auto& marker : head.markers) EXPECT_TRUE(names.insert(marker.name).second) << marker.name;
}

TEST(ProceduralHeadMarkers, SidesArePairedAtMirroredPositions) {
  auto markers = markers_by_name(default_head());
  auto ends_with = [](const std::string& s, const std::string& suffix) {
    return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  for (const auto& [name, p] : markers) {
    if (ends_with(name, "_L") || ends_with(name, "_R")) {
      std::string stem = name.substr(0, name.size() - 2);
      std::string partner = stem + (ends_with(name, "_L") ? "_R" : "_L");
      ASSERT_TRUE(markers.count(partner)) << name;
      Vec3 q = markers.at(partner);
      EXPECT_LT(std::abs(p.x + q.x), 1e-9) << name;
      EXPECT_LT(std::abs(p.y - q.y), 1e-9) << name;
      EXPECT_LT(std::abs(p.z - q.z), 1e-9) << name;
      EXPECT_GT(ends_with(name, "_L") ? p.x : -p.x, 0.5) << name << ": _L is the performer's left, +x";
    } else {
      EXPECT_LT(std::abs(p.x), 1e-9) << name << " is a midline marker";
    }
  }
}

TEST(ProceduralHeadMarkers, AreNotCrowded) {
  const ProceduralHead& head = default_head();
  std::map<std::string, std::string> tight_loop;  // markers of the lip and eyelid loops
  for (const char* name : {"mouth", "eye_L", "eye_R"})
    for (const auto& marker : boundary(head, name).markers) tight_loop[marker] = name;
  for (size_t i = 0; i < head.markers.size(); ++i)
    for (size_t j = i + 1; j < head.markers.size(); ++j) {
      const auto& a = head.markers[i];
      const auto& b = head.markers[j];
      bool same_loop = tight_loop.count(a.name) && tight_loop.count(b.name) && tight_loop[a.name] == tight_loop[b.name];
      EXPECT_GT(glm::length(a.position - b.position), same_loop ? 0.5 : 0.8) << a.name << " " << b.name;
    }
}

TEST(ProceduralHeadMarkers, BoundariesAreComplete) {
  const ProceduralHead& head = default_head();
  auto markers = markers_by_name(head);
  std::map<std::string, std::string> kinds;
  for (const auto& b : head.boundaries) {
    kinds[b.name] = b.kind;
    for (const auto& name : b.markers) EXPECT_TRUE(markers.count(name)) << b.name << ": " << name;
    EXPECT_EQ(std::set<std::string>(b.markers.begin(), b.markers.end()).size(), b.markers.size()) << b.name;
  }
  EXPECT_EQ(kinds,
            (std::map<std::string, std::string>{
                {"mask", "mask"}, {"mouth", "mouth"}, {"eye_L", "eye"}, {"eye_R", "eye"}, {"midline", "midline"}}));
  const auto& mask = boundary(head, "mask").markers;
  const auto& mouth = boundary(head, "mouth").markers;
  const auto& midline = boundary(head, "midline").markers;
  EXPECT_GE(mask.size(), 20u);
  EXPECT_LE(mask.size(), 24u);
  EXPECT_GE(mouth.size(), 8u);
  EXPECT_LE(mouth.size(), 10u);
  EXPECT_EQ(boundary(head, "eye_L").markers.size(), 6u);
  EXPECT_EQ(boundary(head, "eye_R").markers.size(), 6u);

  // The midline runs from the mask's top to its bottom, through the lip centres, all on x = 0.
  ASSERT_GE(midline.size(), 8u);
  EXPECT_NE(std::find(mask.begin(), mask.end(), midline.front()), mask.end());
  EXPECT_NE(std::find(mask.begin(), mask.end(), midline.back()), mask.end());
  EXPECT_GT(markers.at(midline.front()).y, markers.at(midline.back()).y);
  int on_mouth = 0;
  for (size_t i = 0; i < midline.size(); ++i) {
    EXPECT_LT(std::abs(markers.at(midline[i]).x), 1e-9) << midline[i];
    if (i > 0) {
      EXPECT_LT(markers.at(midline[i]).y, markers.at(midline[i - 1]).y) << midline[i];
    }
    if (std::find(mouth.begin(), mouth.end(), midline[i]) != mouth.end()) ++on_mouth;
  }
  EXPECT_EQ(on_mouth, 2);
  // The top of the mask sits about 1.5 cm inside the shell's border.
  const Mesh& mesh = head.mesh;
  auto loops = boundary_loops(mesh);
  const auto& outer =
      *std::max_element(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
  double top_clearance = INFINITY;
  for (size_t i = 0; i < outer.size(); ++i)
    top_clearance =
        std::min(top_clearance, point_segment_distance(markers.at(midline.front()), mesh.positions[outer[i]],
                                                       mesh.positions[outer[(i + 1) % outer.size()]]));
  EXPECT_NEAR(top_clearance, 1.5, 0.3);
}

TEST(ProceduralHeadMarkers, LoopsAreSimpleCounterClockwiseAndNested) {
  const ProceduralHead& head = default_head();
  std::map<std::string, std::vector<Vec2>> loops;
  for (const char* name : {"mask", "mouth", "eye_L", "eye_R"}) loops[name] = front_view(head, boundary(head, name));
  for (const auto& [name, loop] : loops) {
    EXPECT_GT(signed_area(loop), 0.0) << name << " is not counter-clockwise from the front";
    size_t n = loop.size();
    for (size_t i = 0; i < n; ++i) {
      // No three consecutive markers collinear.
      Vec2 before = loop[(i + n - 1) % n], after = loop[(i + 1) % n];
      EXPECT_GT(point_segment_distance_2d(loop[i], before, after), 0.08) << name << " at " << i;
      for (size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;
        EXPECT_FALSE(segments_cross(loop[i], loop[(i + 1) % n], loop[j], loop[(j + 1) % n]))
            << name << " crosses itself";
      }
    }
  }
  for (const auto& [a, loop_a] : loops)
    for (const auto& [b, loop_b] : loops) {
      if (a >= b) continue;
      for (size_t i = 0; i < loop_a.size(); ++i)
        for (size_t j = 0; j < loop_b.size(); ++j)
          EXPECT_FALSE(
              segments_cross(loop_a[i], loop_a[(i + 1) % loop_a.size()], loop_b[j], loop_b[(j + 1) % loop_b.size()]))
              << a << " crosses " << b;
    }
  for (const char* opening : {"mouth", "eye_L", "eye_R"})
    for (Vec2 p : loops[opening]) EXPECT_TRUE(inside_polygon(loops["mask"], p)) << opening << " outside the mask";

  // No marker lies on a segment of a loop it does not belong to.
  for (const auto& marker : head.markers) {
    Vec2 p(marker.position.x, marker.position.y);
    for (const auto& [name, loop] : loops) {
      const auto& members = boundary(head, name).markers;
      if (std::find(members.begin(), members.end(), marker.name) != members.end()) continue;
      for (size_t i = 0; i < loop.size(); ++i)
        EXPECT_GT(point_segment_distance_2d(p, loop[i], loop[(i + 1) % loop.size()]), 0.1)
            << marker.name << " on " << name;
    }
  }
}

TEST(ProceduralHeadMarkers, LipAndEyelidLoopsEncloseTheirOpeningsClosely) {
  const ProceduralHead& head = default_head();
  const Mesh& mesh = head.mesh;
  auto loops = boundary_loops(mesh);
  std::sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  auto markers = markers_by_name(head);
  for (const char* name : {"mouth", "eye_L", "eye_R"}) {
    const auto& members = boundary(head, name).markers;
    std::vector<Vec2> loop = front_view(head, boundary(head, name));
    // The opening these markers surround: the hole whose vertices lie inside the loop from the front.
    const std::vector<int>* opening = nullptr;
    for (size_t l = 1; l < loops.size(); ++l) {
      Vec3 p = mesh.positions[loops[l][0]];
      if (inside_polygon(loop, {p.x, p.y})) opening = &loops[l];
    }
    ASSERT_NE(opening, nullptr) << name;
    for (int v : *opening) EXPECT_TRUE(inside_polygon(loop, {mesh.positions[v].x, mesh.positions[v].y})) << name;
    for (const auto& member : members) {
      double distance = INFINITY;
      for (size_t i = 0; i < opening->size(); ++i)
        distance = std::min(distance, point_segment_distance(markers.at(member), mesh.positions[(*opening)[i]],
                                                             mesh.positions[(*opening)[(i + 1) % opening->size()]]));
      EXPECT_GT(distance, 0.15) << member;
      EXPECT_LT(distance, 0.45) << member;
    }
  }
}

}  // namespace
}  // namespace facewarp
