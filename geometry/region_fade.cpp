// Region fade: multi-source Dijkstra over the welded mesh's edges, cut off at the band's width.
#include "geometry/region_fade.h"

#include <functional>
#include <limits>
#include <queue>

#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"

namespace facewarp {

RegionFade fade_beyond_region(const Mesh& mesh, const std::vector<bool>& region, std::span<const SurfacePoint> markers,
                              double width) {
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
  const double infinity = std::numeric_limits<double>::infinity();
  std::vector<double> distance(welded, infinity);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  auto seed = [&](size_t f) {
    const int w = weld.welded_of[f];
    if (distance[w] > 0.0) {
      distance[w] = 0.0;
      queue.emplace(0.0, w);
    }
  };
  for (size_t f = 0; f < n; ++f)
    if (region[f]) seed(f);
  for (const SurfacePoint& p : markers)
    if (p.triangle >= 0 && p.triangle < static_cast<int>(mesh.triangles.size()))
      for (int v : mesh.triangles[p.triangle]) seed(static_cast<size_t>(v));
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > distance[v]) continue;
    for (const auto& [u, length] : edges[v]) {
      const double through = d + length;
      if (through < distance[u] && through <= width) {
        distance[u] = through;
        queue.emplace(through, u);
      }
    }
  }
  fade.covered.assign(n, false);
  fade.keep.assign(n, 0.0);
  for (size_t f = 0; f < n; ++f) {
    const double d = distance[weld.welded_of[f]];
    if (!(d <= width)) continue;
    fade.covered[f] = true;
    const double t = d / width;
    fade.keep[f] = 1.0 - t * t * (3.0 - 2.0 * t);
    if (d > 0.0) ++fade.band_vertices;
  }
  return fade;
}

}  // namespace facewarp
