// Region fade: multi-source Dijkstra over the welded mesh's edges, cut off at the band's width.
#include "geometry/region_fade.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>

#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"

namespace facewarp {

namespace {

// The distance from p to the closed polyline `loop`.
double distance_to_loop(const glm::dvec3& p, const std::vector<glm::dvec3>& loop) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < loop.size(); ++k) {
    const glm::dvec3 a = loop[k], b = loop[(k + 1) % loop.size()];
    const glm::dvec3 ab = b - a;
    const double length2 = glm::dot(ab, ab);
    const double t = length2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, glm::distance(p, a + t * ab));
  }
  return best;
}

// A loop's size: the largest distance between two of its points.
double loop_size(const std::vector<glm::dvec3>& loop) {
  double size = 0.0;
  for (size_t i = 0; i < loop.size(); ++i)
    for (size_t j = i + 1; j < loop.size(); ++j) size = std::max(size, glm::distance(loop[i], loop[j]));
  return size;
}

}  // namespace

RegionFade fade_beyond_region(const Mesh& mesh, const std::vector<bool>& region, std::span<const SurfacePoint> markers,
                              double width, std::span<const std::vector<glm::dvec3>> openings) {
  const size_t n = mesh.positions.size();
  RegionFade fade;
  if (region.empty()) {
    fade.covered.assign(n, true);
    fade.keep.assign(n, 1.0);
    return fade;
  }
  const WeldMap weld = weld_uv_seams(mesh);
  const int welded = weld.welded_count();
  std::vector<std::vector<std::pair<int, double>>> edges(welded);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = weld.welded_of[t[k]], b = weld.welded_of[t[(k + 1) % 3]];
      if (a == b) continue;
      const double length = glm::distance(mesh.positions[t[k]], mesh.positions[t[(k + 1) % 3]]);
      edges[a].emplace_back(b, length);
      edges[b].emplace_back(a, length);
    }
  // Each source's band width: an opening's for the region's vertices within it of that loop, `width`
  // for the others. The search runs on the distance as a share of its source's width.
  std::vector<double> opening_width;
  for (const auto& loop : openings) opening_width.push_back(std::min(width, 0.25 * loop_size(loop)));
  auto source_width = [&](size_t f) {
    double w = width;
    for (size_t k = 0; k < openings.size(); ++k)
      if (!openings[k].empty() && distance_to_loop(mesh.positions[f], openings[k]) <= opening_width[k])
        w = std::min(w, opening_width[k]);
    return w;
  };
  const double infinity = std::numeric_limits<double>::infinity();
  std::vector<double> share(welded, infinity), scale(welded, 1.0 / width);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  auto seed = [&](size_t f, double w) {
    const int v = weld.welded_of[f];
    if (share[v] > 0.0) {
      share[v] = 0.0;
      scale[v] = 1.0 / w;
      queue.emplace(0.0, v);
    } else {
      scale[v] = std::max(scale[v], 1.0 / w);
    }
  };
  // Only the region's vertices with an edge out of it start the band; a vertex deeper in it starts none.
  std::vector<char> in_region(welded, 0);
  for (size_t f = 0; f < n; ++f)
    if (region[f]) in_region[weld.welded_of[f]] = 1;
  for (size_t f = 0; f < n; ++f) {
    if (!region[f]) continue;
    const int v = weld.welded_of[f];
    const bool border =
        std::any_of(edges[v].begin(), edges[v].end(), [&](const auto& e) { return !in_region[e.first]; });
    seed(f, border ? source_width(f) : width);
  }
  for (const SurfacePoint& p : markers)
    if (p.triangle >= 0 && p.triangle < static_cast<int>(mesh.triangles.size()))
      for (int v : mesh.triangles[p.triangle]) seed(static_cast<size_t>(v), source_width(static_cast<size_t>(v)));
  while (!queue.empty()) {
    const auto [t, v] = queue.top();
    queue.pop();
    if (t > share[v]) continue;
    for (const auto& [u, length] : edges[v]) {
      const double through = t + length * scale[v];
      if (through < share[u] && through <= 1.0) {
        share[u] = through;
        scale[u] = scale[v];
        queue.emplace(through, u);
      }
    }
  }
  fade.covered.assign(n, false);
  fade.keep.assign(n, 0.0);
  for (size_t f = 0; f < n; ++f) {
    const double t = share[weld.welded_of[f]];
    if (!(t <= 1.0)) continue;
    fade.covered[f] = true;
    fade.keep[f] = 1.0 - t * t * (3.0 - 2.0 * t);
    if (t > 0.0) ++fade.band_vertices;
  }
  return fade;
}

}  // namespace facewarp
