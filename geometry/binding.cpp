#include "geometry/binding.h"

#include <atomic>
#include <map>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>

#include <glm/geometric.hpp>

#include "geometry/bvh.h"
#include "geometry/mesh_setup.h"
#include "geometry/parallel.h"

namespace facewarp {

const char* to_string(BindStatus status) {
  switch (status) {
    case BindStatus::bound:
      return "bound";
    case BindStatus::outside:
      return "outside";
    case BindStatus::singular:
      return "singular";
    case BindStatus::rigid:
      return "rigid";
  }
  return "?";
}

FootFrame foot_frame(const CubicTriangle& patch, double u, double v) {
  PatchSample s = evaluate(patch, u, v);
  FootFrame frame;
  frame.position = s.position;
  frame.normal = s.normal;
  glm::dvec3 t = s.du - glm::dot(s.du, s.normal) * s.normal;
  double length = glm::length(t);
  frame.tangent = length > 0.0 ? t / length : glm::dvec3(1, 0, 0);
  frame.bitangent = glm::cross(frame.normal, frame.tangent);
  return frame;
}

namespace {

bool segments_cross(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c, const glm::dvec2& d) {
  auto side = [](const glm::dvec2& p, const glm::dvec2& q, const glm::dvec2& r) {
    return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
  };
  double d1 = side(c, d, a), d2 = side(c, d, b), d3 = side(a, b, c), d4 = side(a, b, d);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// The `count` markers nearest to each mesh vertex along the mesh's edges inside the region
// (multi-source Dijkstra that keeps up to `count` distinct markers per vertex).
std::vector<std::vector<int>> nearest_markers(const Mesh& mesh, const BindInput& input, int count) {
  size_t n = mesh.positions.size();
  std::vector<std::vector<int>> neighbours(n);
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) {
      int a = t[i], b = t[(i + 1) % 3];
      // The growth stays inside the bound region: outside it (a mouth bag behind the lips, say) the
      // mesh may join what the region keeps apart.
      bool blocked = !input.region.empty() && (!input.region[a] || !input.region[b]);
      if (!input.domain_positions.empty())
        for (const auto& barrier : input.barriers)
          if (segments_cross(input.domain_positions[a], input.domain_positions[b], barrier[0], barrier[1]))
            blocked = true;
      if (blocked) continue;
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
  // UV seams split one surface point into several file vertices: they are one point for the growth
  // (the mesh's pieces along its seams stay joined), inside the region.
  std::optional<WeldMap> welded_here;
  if (!input.weld) welded_here = weld_uv_seams(mesh);
  const WeldMap& weld = input.weld ? *input.weld : *welded_here;
  std::vector<int> first(weld.welded_count(), -1);
  for (size_t v = 0; v < n; ++v) {
    int& f = first[weld.welded_of[v]];
    if (f < 0) {
      f = static_cast<int>(v);
    } else if (input.region.empty() || (input.region[v] && input.region[f])) {
      neighbours[v].push_back(f);
      neighbours[f].push_back(static_cast<int>(v));
    }
  }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  struct Label {
    double distance;
    int vertex, marker;
    bool operator>(const Label& other) const { return distance > other.distance; }
  };
  std::priority_queue<Label, std::vector<Label>, std::greater<>> queue;
  for (size_t m = 0; m < input.marker_points.size(); ++m) {
    const SurfacePoint& p = input.marker_points[m];
    glm::dvec3 x = evaluate(mesh, p);
    for (int v : mesh.triangles[p.triangle]) queue.push({glm::length(mesh.positions[v] - x), v, static_cast<int>(m)});
  }
  std::vector<std::vector<int>> result(n);
  while (!queue.empty()) {
    Label label = queue.top();
    queue.pop();
    auto& found = result[label.vertex];
    if (static_cast<int>(found.size()) >= count || std::find(found.begin(), found.end(), label.marker) != found.end())
      continue;
    found.push_back(label.marker);
    for (int w : neighbours[label.vertex]) {
      const auto& there = result[w];
      if (static_cast<int>(there.size()) >= count || std::find(there.begin(), there.end(), label.marker) != there.end())
        continue;
      queue.push({label.distance + glm::length(mesh.positions[w] - mesh.positions[label.vertex]), w, label.marker});
    }
  }
  return result;
}

struct Foot {
  int patch = -1;
  double u = 0.0, v = 0.0;
  glm::dvec3 position{0.0};
  double distance = std::numeric_limits<double>::infinity();
  bool clamped_to_border = false;
};

// Gauss–Newton on |s(u, v) - q|² over the micro-patch's domain triangle, from the foot on the flat
// triangle of its corners.
Foot project(const CubicTriangle& patch, const glm::dvec3& q, int iterations) {
  glm::dvec3 w = closest_point_barycentric(q, patch[b300], patch[b030], patch[b003]);
  double u = w[0], v = w[1];
  for (int it = 0; it < iterations; ++it) {
    PatchSample s = evaluate(patch, u, v);
    glm::dvec3 r = q - s.position;
    double a = glm::dot(s.du, s.du), b = glm::dot(s.du, s.dv), c = glm::dot(s.dv, s.dv);
    double gu = glm::dot(s.du, r), gv = glm::dot(s.dv, r);
    double det = a * c - b * b;
    if (!(det > 0.0)) break;
    double du = (c * gu - b * gv) / det, dv = (a * gv - b * gu) / det;
    double nu = u + du, nv = v + dv;
    // Keep the iterate in the domain: clamp to the edges, then to the corners.
    if (nu < 0.0) nu = 0.0;
    if (nv < 0.0) nv = 0.0;
    if (nu + nv > 1.0) {
      double excess = 0.5 * (nu + nv - 1.0);
      nu -= excess;
      nv -= excess;
      if (nu < 0.0) nu = 0.0, nv = 1.0;
      if (nv < 0.0) nv = 0.0, nu = 1.0;
    }
    bool converged = std::abs(nu - u) + std::abs(nv - v) < 1e-13;
    u = nu;
    v = nv;
    if (converged) break;
  }
  Foot foot;
  foot.u = u;
  foot.v = v;
  foot.position = evaluate_position(patch, u, v);
  foot.distance = glm::length(q - foot.position);
  return foot;
}

double box_distance(const glm::dvec3& q, const glm::dvec3& lo, const glm::dvec3& hi) {
  glm::dvec3 d = glm::max(glm::max(lo - q, q - hi), glm::dvec3(0.0));
  return glm::length(d);
}

}  // namespace

Binding bind(const Mesh& mesh, const ControlSurface& surface, const BindInput& input, const BindOptions& options) {
  const ControlMesh& control = surface.mesh();
  const auto& patches = surface.micro_patches();
  size_t n = mesh.positions.size();
  Binding binding;
  binding.vertices.assign(n, VertexBinding{});
  binding.rest_markers.assign(surface.positions().begin(), surface.positions().begin() + control.marker_count);

  // Patch bounds from the control points (a Bézier patch lies in their convex hull).
  std::vector<glm::dvec3> lo(patches.size()), hi(patches.size());
  glm::dvec3 all_lo(std::numeric_limits<double>::max()), all_hi(-std::numeric_limits<double>::max());
  for (size_t p = 0; p < patches.size(); ++p) {
    lo[p] = hi[p] = patches[p][0];
    for (const auto& b : patches[p]) {
      lo[p] = glm::min(lo[p], b);
      hi[p] = glm::max(hi[p], b);
    }
    all_lo = glm::min(all_lo, lo[p]);
    all_hi = glm::max(all_hi, hi[p]);
  }
  const double scale = glm::length(all_hi - all_lo);
  const double falloff = options.falloff_distance > 0.0 ? options.falloff_distance : 0.25 * scale;

  // Macro-triangles each marker may bind through: those around it and around the Steiner points of
  // the segments it ends.
  std::vector<int> root_a(control.vertex_count), root_b(control.vertex_count);
  for (int v = 0; v < control.vertex_count; ++v) {
    if (v < control.marker_count) {
      root_a[v] = root_b[v] = v;
    } else {
      const auto& s = control.steiner[v - control.marker_count];
      root_a[v] = root_a[s.a];
      root_b[v] = root_b[s.b];
    }
  }
  std::vector<std::vector<int>> marker_triangles(control.marker_count);
  for (size_t t = 0; t < control.triangles.size(); ++t)
    for (int v : control.triangles[t]) {
      for (int m : {root_a[v], root_b[v]}) {
        auto& list = marker_triangles[m];
        if (list.empty() || list.back() != static_cast<int>(t)) list.push_back(static_cast<int>(t));
      }
    }

  const int nearest_count = std::max(1, options.nearest_markers);
  auto nearest = nearest_markers(mesh, input, nearest_count);
  std::vector<glm::dvec3> normals = vertex_normals(mesh);
  binding.nearest_count = nearest_count;
  binding.extent = scale;
  binding.nearest.assign(n * nearest_count, -1);
  for (size_t v = 0; v < n; ++v)
    for (size_t k = 0; k < nearest[v].size() && k < static_cast<size_t>(nearest_count); ++k)
      binding.nearest[v * nearest_count + k] = nearest[v][k];

  // Reuse of an earlier binding: macro-triangles that did not change map to their earlier index.
  const Binding* previous = input.previous;
  std::vector<int> unchanged_from(control.triangles.size(), -1);
  if (previous && input.previous_surface && previous->vertices.size() == n && previous->extent == scale &&
      previous->nearest_count == nearest_count) {
    const ControlSurface& before = *input.previous_surface;
    std::map<std::array<int, 3>, int> earlier;
    for (size_t t = 0; t < before.mesh().triangles.size(); ++t)
      earlier[before.mesh().triangles[t]] = static_cast<int>(t);
    for (size_t t = 0; t < control.triangles.size(); ++t) {
      auto found = earlier.find(control.triangles[t]);
      if (found == earlier.end()) continue;
      bool same = true;
      for (int k = 0; k < 3 && same; ++k) same = patches[3 * t + k] == before.micro_patches()[3 * found->second + k];
      if (same) unchanged_from[t] = found->second;
    }
  } else {
    previous = nullptr;
  }
  std::vector<int> renumbered;  // earlier macro-triangle → its index now, for the unchanged ones
  std::vector<bool> in_earlier_fold;
  if (previous) {
    renumbered.assign(input.previous_surface->mesh().triangles.size(), -1);
    for (size_t t = 0; t < unchanged_from.size(); ++t)
      if (unchanged_from[t] >= 0) renumbered[unchanged_from[t]] = static_cast<int>(t);
    in_earlier_fold.assign(n, false);
    for (int t : previous->folded_triangles)
      for (int v : mesh.triangles[t]) in_earlier_fold[v] = true;
  }
  std::atomic<int> projected{0};

  ParallelFor parallel(options.threads);
  parallel.run(n, [&](size_t begin, size_t end) {
    std::vector<int> candidates;
    std::vector<std::pair<double, int>> order;
    for (size_t vi = begin; vi < end; ++vi) {
      if (options.progress && (vi - begin) % 512 == 511) options.progress->fetch_add(512, std::memory_order_relaxed);
      VertexBinding& result = binding.vertices[vi];
      if ((!input.region.empty() && !input.region[vi]) || nearest[vi].empty()) continue;  // rigid
      const glm::dvec3& q = mesh.positions[vi];
      candidates.clear();
      int side = 0;
      if (!input.inside_opening.empty() && input.inside_opening[vi] && !input.loop_side.empty())
        for (int m : nearest[vi])
          if (input.loop_side[m] != 0) {
            side = input.loop_side[m];
            break;
          }
      auto other_side = [&](int t) {
        for (int c : control.triangles[t])
          if (input.loop_side[c] != 0 && input.loop_side[c] != side) return true;
        return false;
      };
      for (int m : nearest[vi])
        for (int t : marker_triangles[m])
          if (side == 0 || !other_side(t)) candidates.push_back(t);
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      if (previous &&
          std::equal(previous->nearest.begin() + vi * nearest_count,
                     previous->nearest.begin() + (vi + 1) * nearest_count,
                     binding.nearest.begin() + vi * nearest_count) &&
          std::all_of(candidates.begin(), candidates.end(), [&](int t) { return unchanged_from[t] >= 0; })) {
        // The same candidates with the same patches: the same result (its patch renumbered), before
        // the fold test (which only ever turns bound vertices singular).
        result = previous->vertices[vi];
        if (result.patch >= 0) result.patch = 3 * renumbered[result.patch / 3] + result.patch % 3;
        if (in_earlier_fold[vi]) result.status = BindStatus::bound;
        continue;
      }
      ++projected;
      order.clear();
      for (int t : candidates)
        for (int k = 0; k < 3; ++k) order.push_back({box_distance(q, lo[3 * t + k], hi[3 * t + k]), 3 * t + k});
      std::sort(order.begin(), order.end());
      Foot best, second;
      for (auto [bound, p] : order) {
        if (bound > (1.0 + options.singular_tolerance) * best.distance) break;  // cannot compete, nor be a rival foot
        Foot foot = project(patches[p], q, options.newton_iterations);
        foot.patch = p;
        int macro_edge = control.triangle_edges[p / 3][p % 3];
        foot.clamped_to_border = foot.u + foot.v >= 1.0 - 1e-12 && control.edge_triangles[macro_edge][1] < 0;
        bool distinct_from_best =
            glm::length(foot.position - best.position) > std::max(2.0 * best.distance, 1e-3 * scale);
        if (foot.distance < best.distance) {
          if (glm::length(foot.position - best.position) > std::max(2.0 * foot.distance, 1e-3 * scale)) second = best;
          best = foot;
        } else if (distinct_from_best && foot.distance < second.distance) {
          second = foot;
        }
      }
      if (best.patch < 0) continue;
      FootFrame frame = foot_frame(patches[best.patch], best.u, best.v);
      glm::dvec3 r = q - frame.position;
      result.patch = best.patch;
      result.u = best.u;
      result.v = best.v;
      result.offset = {glm::dot(r, frame.tangent), glm::dot(r, frame.bitangent), glm::dot(r, frame.normal)};
      const glm::dvec3& nv = normals[vi];
      result.normal = {glm::dot(nv, frame.tangent), glm::dot(nv, frame.bitangent), glm::dot(nv, frame.normal)};
      double tangential = std::hypot(result.offset.x, result.offset.y);
      // No normal foot: the closest point is on S's border, or on the border of the patches this
      // vertex may bind to (beyond the mask, where the markers nearest along the mesh are far).
      if (tangential > 1e-9 * scale + 1e-6 * best.distance) {
        result.status = BindStatus::outside;
        const auto& edge = control.edges[control.triangle_edges[best.patch / 3][best.patch % 3]];
        bool opening = best.clamped_to_border && !input.on_opening.empty() && input.on_opening[edge[0]] &&
                       input.on_opening[edge[1]];
        double t = opening ? 0.0 : std::min(1.0, tangential / falloff);
        result.weight = 1.0 - t * t * (3.0 - 2.0 * t);  // smoothstep: C1 at the border and at the falloff distance
      } else {
        // A normal foot: the residual is along N up to the solver's tolerance, and keeping its
        // tangential rounding makes the rest pose come back exactly.
        result.status = BindStatus::bound;
        bool ambiguous = second.patch >= 0 && best.distance > 1e-6 * scale &&
                         second.distance - best.distance < options.singular_tolerance * best.distance;
        if (ambiguous) result.status = BindStatus::singular;
      }
    }
  });

  // Folds: a mesh triangle whose feet turn the other way round than the triangle itself.
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    bool all_bound = true;
    for (int v : tri) all_bound = all_bound && binding.vertices[v].status == BindStatus::bound;
    if (!all_bound) continue;
    glm::dvec3 feet[3];
    glm::dvec3 normal(0.0);
    for (int i = 0; i < 3; ++i) {
      const auto& b = binding.vertices[tri[i]];
      PatchSample s = evaluate(patches[b.patch], b.u, b.v);
      feet[i] = s.position;
      normal += s.normal;
    }
    glm::dvec3 triangle_normal =
        glm::cross(mesh.positions[tri[1]] - mesh.positions[tri[0]], mesh.positions[tri[2]] - mesh.positions[tri[0]]);
    glm::dvec3 feet_normal = glm::cross(feet[1] - feet[0], feet[2] - feet[0]);
    if (glm::dot(triangle_normal, normal) * glm::dot(feet_normal, normal) < 0.0) {
      binding.folded_triangles.push_back(static_cast<int>(t));
      for (int v : tri) binding.vertices[v].status = BindStatus::singular;
    }
  }
  for (const auto& v : binding.vertices) ++binding.counts[static_cast<int>(v.status)];
  binding.projected_vertices = projected;
  return binding;
}

}  // namespace facewarp
