// Openings inside marker loops: detection by projecting boundary loops onto the marker loop's plane, and a
// cut along the loop's midline that opens a closed mouth or eye.

#include "geometry/openings.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <queue>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <glm/geometric.hpp>

#include "geometry/control_topology.h"
#include "geometry/disjoint_sets.h"
#include "geometry/mesh_setup.h"

namespace facewarp {
namespace {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;

// The marker loop in its best-fit plane.
struct LoopFrame {
  Vec3 centre{0.0}, axis_u{1, 0, 0}, axis_v{0, 1, 0}, normal{0, 0, 1};
  std::vector<Vec2> polygon;       // the loop's points projected, in order
  double diameter = 0.0;           // largest distance between two loop points
  int corner_a = 0, corner_b = 0;  // the two loop points farthest apart, corner_a < corner_b

  Vec2 project(const Vec3& p) const { return {glm::dot(p - centre, axis_u), glm::dot(p - centre, axis_v)}; }
  double height(const Vec3& p) const { return glm::dot(p - centre, normal); }
};

LoopFrame loop_frame(const std::vector<Vec3>& loop) {
  LoopFrame frame;
  for (const Vec3& p : loop) frame.centre += p;
  frame.centre /= static_cast<double>(loop.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3& p : loop) {
    Eigen::Vector3d d(p.x - frame.centre.x, p.y - frame.centre.y, p.z - frame.centre.z);
    covariance += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);  // eigenvalues ascending
  auto column = [&](int i) {
    Eigen::Vector3d c = solver.eigenvectors().col(i);
    return Vec3(c.x(), c.y(), c.z());
  };
  // The normal of the loop's vector area (Newell): for a loop that curves around the face, as a mouth does,
  // the direction of least variance may lie in the face, but the projection along this normal has the
  // largest area. The least-variance direction serves when the loop encloses no area.
  Vec3 area(0.0);
  for (size_t i = 0; i < loop.size(); ++i)
    area += glm::cross(loop[i] - frame.centre, loop[(i + 1) % loop.size()] - frame.centre);
  frame.normal = glm::length(area) > 0.0 ? glm::normalize(area) : column(0);
  Vec3 widest = column(2) - glm::dot(column(2), frame.normal) * frame.normal;
  if (glm::length(widest) < 1e-9) widest = column(1) - glm::dot(column(1), frame.normal) * frame.normal;
  frame.axis_u = glm::normalize(widest);
  frame.axis_v = glm::cross(frame.normal, frame.axis_u);
  for (const Vec3& p : loop) frame.polygon.push_back(frame.project(p));
  for (size_t i = 0; i < loop.size(); ++i)
    for (size_t j = i + 1; j < loop.size(); ++j) {
      double d = glm::length(loop[i] - loop[j]);
      if (d > frame.diameter) {
        frame.diameter = d;
        frame.corner_a = static_cast<int>(i);
        frame.corner_b = static_cast<int>(j);
      }
    }
  return frame;
}

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 ab = b - a;
  double length2 = glm::dot(ab, ab);
  double t = length2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

double distance_to_polyline(Vec2 p, const std::vector<Vec2>& line) {
  double best = INFINITY;
  for (size_t i = 0; i + 1 < line.size(); ++i) best = std::min(best, distance_to_segment(p, line[i], line[i + 1]));
  return best;
}

// A polyline resampled at `count` points evenly spaced along its length.
std::vector<Vec2> resample(const std::vector<Vec2>& line, int count) {
  std::vector<double> cumulative{0.0};
  for (size_t i = 1; i < line.size(); ++i) cumulative.push_back(cumulative.back() + glm::length(line[i] - line[i - 1]));
  std::vector<Vec2> points;
  size_t segment = 1;
  for (int k = 0; k < count; ++k) {
    double target = cumulative.back() * k / (count - 1);
    while (segment + 1 < line.size() && cumulative[segment] < target) ++segment;
    double span = cumulative[segment] - cumulative[segment - 1];
    double t = span > 0.0 ? std::clamp((target - cumulative[segment - 1]) / span, 0.0, 1.0) : 0.0;
    points.push_back(line[segment - 1] + t * (line[segment] - line[segment - 1]));
  }
  return points;
}

// The curve halfway between the loop's two chains from corner a to corner b, in the plane.
std::vector<Vec2> chain_midline(const LoopFrame& frame) {
  const int n = static_cast<int>(frame.polygon.size());
  std::vector<Vec2> forward, backward;
  for (int i = frame.corner_a; i != frame.corner_b; i = (i + 1) % n) forward.push_back(frame.polygon[i]);
  forward.push_back(frame.polygon[frame.corner_b]);
  for (int i = frame.corner_a; i != frame.corner_b; i = (i + n - 1) % n) backward.push_back(frame.polygon[i]);
  backward.push_back(frame.polygon[frame.corner_b]);
  constexpr int kSamples = 129;
  std::vector<Vec2> a = resample(forward, kSamples), b = resample(backward, kSamples), midline;
  for (int k = 0; k < kSamples; ++k) midline.push_back(0.5 * (a[k] + b[k]));
  return midline;
}

struct Welded {
  WeldMap weld;
  Mesh mesh;
  std::vector<std::vector<int>> loops;
};

Welded weld(const Mesh& mesh) {
  Welded welded;
  welded.weld = weld_uv_seams(mesh);
  welded.mesh = welded_mesh(mesh, welded.weld);
  welded.loops = boundary_loops(welded.mesh);
  return welded;
}

std::optional<int> opening_inside(const Welded& welded, const LoopFrame& frame) {
  std::optional<int> best;
  int best_inside = 0;
  for (size_t k = 0; k < welded.loops.size(); ++k) {
    int inside = 0;
    for (int v : welded.loops[k]) {
      const Vec3& p = welded.mesh.positions[v];
      inside += std::abs(frame.height(p)) <= 0.5 * frame.diameter && inside_polygon(frame.polygon, frame.project(p));
    }
    if (2 * inside >= static_cast<int>(welded.loops[k].size()) && inside > best_inside) {
      best = static_cast<int>(k);
      best_inside = inside;
    }
  }
  return best;
}

int nearest_vertex(const Mesh& mesh, const Vec3& p) {
  int best = -1;
  double best_distance = INFINITY;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    double d = glm::length(mesh.positions[v] - p);
    if (d < best_distance) {
      best_distance = d;
      best = static_cast<int>(v);
    }
  }
  return best;
}

// The cheapest path of welded edges from `from` to `to` whose inner vertices are allowed; empty when none.
std::vector<int> cheapest_path(const std::vector<std::vector<std::pair<int, double>>>& neighbours,
                               const std::vector<char>& allowed, int from, int to) {
  std::vector<double> cost(neighbours.size(), INFINITY);
  std::vector<int> previous(neighbours.size(), -1);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  cost[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    auto [c, v] = queue.top();
    queue.pop();
    if (c > cost[v]) continue;
    if (v == to) break;
    for (auto [w, step] : neighbours[v]) {
      if (w != to && !allowed[w]) continue;
      if (v == from && w == to) continue;  // a path needs an inner vertex to open anything
      if (c + step < cost[w]) {
        cost[w] = c + step;
        previous[w] = v;
        queue.push({cost[w], w});
      }
    }
  }
  if (previous[to] < 0) return {};
  std::vector<int> path;
  for (int v = to; v >= 0; v = previous[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

std::optional<int> opening_inside(const Mesh& mesh, const std::vector<Vec3>& loop) {
  if (loop.size() < 3) return std::nullopt;
  return opening_inside(weld(mesh), loop_frame(loop));
}

Expected<CutOpening> cut_opening(const Mesh& mesh, const std::vector<Vec3>& loop) {
  if (loop.size() < 3)
    return Error{fmt::format("cut_opening: the loop has {} point(s); a closed loop needs at least 3", loop.size())};
  const Welded welded = weld(mesh);
  const LoopFrame frame = loop_frame(loop);
  if (auto existing = opening_inside(welded, frame))
    return Error{fmt::format(
        "cut_opening: the mesh already has an opening inside the loop (a boundary loop of {} vertices); nothing to cut",
        welded.loops[*existing].size())};
  const Mesh& surface = welded.mesh;
  const int count = static_cast<int>(surface.positions.size());
  const int start = nearest_vertex(surface, loop[frame.corner_a]);
  const int end = nearest_vertex(surface, loop[frame.corner_b]);
  if (start < 0 || start == end)
    return Error{
        "cut_opening: both corners of the loop are nearest to the same mesh vertex; the loop is too small for "
        "the mesh"};

  // Edges, without those on the surface's border and the inner diagonals of polygons (a cut there would tear
  // a polygon apart).
  std::unordered_map<std::uint64_t, std::pair<int, int>> edge_uses;  // uses, polygon of the first use (-2: mixed)
  for (size_t t = 0; t < surface.triangles.size(); ++t) {
    const auto& tri = surface.triangles[t];
    int polygon = t < surface.triangle_polygon.size() ? surface.triangle_polygon[t] : -1;
    for (int i = 0; i < 3; ++i) {
      auto [it, added] = edge_uses.try_emplace(edge_key(tri[i], tri[(i + 1) % 3]), 0, polygon);
      ++it->second.first;
      if (!added && (polygon < 0 || it->second.second != polygon)) it->second.second = -2;
    }
  }
  std::vector<char> on_border(count, 0);
  for (const auto& border : welded.loops)
    for (int v : border) on_border[v] = 1;

  const std::vector<Vec2> midline = chain_midline(frame);
  const double width = 0.02 * frame.diameter;  // distance from the midline that doubles an edge's cost
  std::vector<char> allowed(count, 0);
  std::vector<double> penalty(count, 0.0);
  const Vec2 corner_a = frame.polygon[frame.corner_a], corner_b = frame.polygon[frame.corner_b];
  for (int v = 0; v < count; ++v) {
    const Vec3& p = surface.positions[v];
    Vec2 q = frame.project(p);
    bool near_corner = std::min(glm::length(q - corner_a), glm::length(q - corner_b)) < 0.1 * frame.diameter;
    allowed[v] = !on_border[v] && std::abs(frame.height(p)) <= 0.5 * frame.diameter &&
                 (inside_polygon(frame.polygon, q) || near_corner);
    double d = distance_to_polyline(q, midline) / width;
    penalty[v] = d * d;
  }
  std::vector<std::vector<std::pair<int, double>>> neighbours(count);
  for (const auto& [key, use] : edge_uses) {
    if (use.first != 2 || use.second >= 0) continue;  // border, non-manifold, or inside one polygon
    int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    double step = glm::length(surface.positions[a] - surface.positions[b]) * (1.0 + 0.5 * (penalty[a] + penalty[b]));
    neighbours[a].emplace_back(b, step);
    neighbours[b].emplace_back(a, step);
  }
  for (auto& list : neighbours) std::sort(list.begin(), list.end());  // deterministic ties
  const std::vector<int> path = cheapest_path(neighbours, allowed, start, end);
  if (path.empty())
    return Error{
        fmt::format("cut_opening: no path of mesh edges runs inside the loop from vertex {} to vertex {} (its corners, "
                    "loop points {} "
                    "and {})",
                    welded.weld.first_of[start], welded.weld.first_of[end], frame.corner_a, frame.corner_b)};

  // Sides of the path: the triangles around its inner vertices, connected across edges that touch an inner
  // vertex and are not path edges, fall into groups; groups reached from the right of a path edge get copies.
  std::vector<char> inner(count, 0);
  for (size_t i = 1; i + 1 < path.size(); ++i) inner[path[i]] = 1;
  std::set<std::uint64_t> path_edges;
  std::unordered_map<std::uint64_t, int> forward_of_edge;  // path edge → direction (a → b of the path)
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    path_edges.insert(edge_key(path[i], path[i + 1]));
    forward_of_edge[edge_key(path[i], path[i + 1])] = path[i];
  }
  std::vector<int> band;  // triangle indices (of the input, same as the welded ones before dropping) touching inner
  std::vector<std::array<int, 3>> welded_corners;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    std::array<int, 3> tri;
    for (int i = 0; i < 3; ++i) tri[i] = welded.weld.welded_of[mesh.triangles[t][i]];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) continue;
    if (inner[tri[0]] || inner[tri[1]] || inner[tri[2]]) {
      band.push_back(static_cast<int>(t));
      welded_corners.push_back(tri);
    }
  }
  std::vector<int> group(band.size());
  std::iota(group.begin(), group.end(), 0);
  auto root = [&](int g) {
    while (group[g] != g) g = group[g] = group[group[g]];
    return g;
  };
  std::unordered_map<std::uint64_t, int> first_across;
  for (size_t k = 0; k < band.size(); ++k)
    for (int i = 0; i < 3; ++i) {
      int a = welded_corners[k][i], b = welded_corners[k][(i + 1) % 3];
      std::uint64_t key = edge_key(a, b);
      if (!(inner[a] || inner[b]) || path_edges.count(key)) continue;
      auto [it, added] = first_across.try_emplace(key, static_cast<int>(k));
      if (!added) {
        int ra = root(it->second), rb = root(static_cast<int>(k));
        if (ra != rb) group[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  std::unordered_map<int, int> right_votes;  // group root → (right uses − left uses) of path edges
  for (size_t k = 0; k < band.size(); ++k)
    for (int i = 0; i < 3; ++i) {
      int a = welded_corners[k][i], b = welded_corners[k][(i + 1) % 3];
      auto it = forward_of_edge.find(edge_key(a, b));
      if (it == forward_of_edge.end()) continue;
      right_votes[root(static_cast<int>(k))] += it->second == a ? -1 : 1;  // the triangle runs a → b: it is left
    }

  CutOpening cut;
  cut.mesh = mesh;
  for (int v : path) cut.cut_path.push_back(welded.weld.first_of[v]);
  std::vector<int> copy_of(mesh.positions.size(), -1);
  std::vector<std::vector<int>> files_of(count);
  for (size_t v = 0; v < mesh.positions.size(); ++v) files_of[welded.weld.welded_of[v]].push_back(static_cast<int>(v));
  for (size_t i = 1; i + 1 < path.size(); ++i)
    for (int v : files_of[path[i]]) {
      copy_of[v] = static_cast<int>(cut.mesh.positions.size());
      cut.mesh.positions.push_back(mesh.positions[v]);
      cut.duplicated_from.push_back(v);
    }
  int moved = 0;
  for (size_t k = 0; k < band.size(); ++k) {
    auto vote = right_votes.find(root(static_cast<int>(k)));
    if (vote == right_votes.end() || vote->second <= 0) continue;
    ++moved;
    for (int& v : cut.mesh.triangles[band[k]])
      if (copy_of[v] >= 0) v = copy_of[v];
  }
  if (moved == 0 || !opening_inside(cut.mesh, loop))
    return Error{fmt::format(
        "cut_opening: the cut along {} mesh edges inside the loop does not separate the two sides (is the surface "
        "non-manifold there?)",
        path.size() - 1)};
  return cut;
}

}  // namespace facewarp
