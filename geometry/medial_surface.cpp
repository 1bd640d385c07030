#include "geometry/medial_surface.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

namespace facewarp {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;

constexpr double pole_alignment = 0.8;  // cosine of the largest angle between a pole and the normal

int samples_per_patch(int n) {
  return (n + 1) * (n + 2) / 2;
}
int sample_index(int n, int i, int j) {
  return j * (n + 1) - j * (j - 1) / 2 + i;
}  // i + j <= n

}  // namespace

double MedialSurface::radius(int patch, double u, double v, bool above) const {
  int n = subdivisions;
  int j = std::clamp(static_cast<int>(std::lround(v * n)), 0, n);
  int i = std::clamp(static_cast<int>(std::lround(u * n)), 0, n - j);
  size_t k = static_cast<size_t>(patch) * samples_per_patch(n) + sample_index(n, i, j);
  return above ? radius_above[k] : radius_below[k];
}

MedialSurface approximate_medial_surface(const ControlSurface& surface, int subdivisions) {
  MedialSurface medial;
  medial.subdivisions = subdivisions;
  const int n = subdivisions;
  for (const auto& patch : surface.micro_patches())
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i + j <= n; ++i) {
        PatchSample s = evaluate(patch, double(i) / n, double(j) / n);
        medial.samples.push_back(s.position);
        medial.normals.push_back(s.normal);
      }
  size_t count = medial.samples.size();
  const double infinity = std::numeric_limits<double>::infinity();
  medial.radius_above.assign(count, infinity);
  medial.radius_below.assign(count, infinity);
  medial.pole_above.assign(count, glm::dvec3(0.0));
  medial.pole_below.assign(count, glm::dvec3(0.0));

  // Samples shared by neighbouring patches coincide; the triangulation keeps one vertex for them and
  // every copy reads its poles.
  std::vector<std::pair<Kernel::Point_3, int>> points;
  points.reserve(count);
  for (size_t k = 0; k < count; ++k)
    points.push_back({{medial.samples[k].x, medial.samples[k].y, medial.samples[k].z}, static_cast<int>(k)});
  Delaunay delaunay(points.begin(), points.end());
  std::vector<std::vector<int>> copies(count);
  for (const auto& [point, k] : points) {
    auto v = delaunay.nearest_vertex(point);
    copies[v->info()].push_back(k);
  }
  std::vector<Delaunay::Cell_handle> cells;
  for (auto v = delaunay.finite_vertices_begin(); v != delaunay.finite_vertices_end(); ++v) {
    cells.clear();
    delaunay.incident_cells(v, std::back_inserter(cells));
    int k = v->info();
    glm::dvec3 p = medial.samples[k], normal = medial.normals[k];
    double best_above = -1.0, best_below = -1.0;
    glm::dvec3 above(0.0), below(0.0);
    // A sample on the convex hull has an unbounded Voronoi cell: on the side the hull faces, its pole
    // is at infinity, whatever finite vertices near S the cell also has.
    bool unbounded_above = false, unbounded_below = false;
    for (const auto& cell : cells) {
      if (!delaunay.is_infinite(cell)) continue;
      int infinite = cell->index(delaunay.infinite_vertex());
      const auto& a = cell->vertex((infinite + 1) % 4)->point();
      const auto& b = cell->vertex((infinite + 2) % 4)->point();
      const auto& c = cell->vertex((infinite + 3) % 4)->point();
      auto inside = cell->neighbor(infinite);
      const auto& d = inside->vertex(inside->index(cell))->point();
      auto facet_normal = CGAL::cross_product(b - a, c - a);
      if (facet_normal * (d - a) > 0) facet_normal = -facet_normal;  // away from the finite side
      double side = facet_normal.x() * normal.x + facet_normal.y() * normal.y + facet_normal.z() * normal.z;
      (side >= 0.0 ? unbounded_above : unbounded_below) = true;
    }
    for (const auto& cell : cells) {
      if (delaunay.is_infinite(cell)) continue;
      const auto &p0 = cell->vertex(0)->point(), &p1 = cell->vertex(1)->point(), &p2 = cell->vertex(2)->point(),
                 &p3 = cell->vertex(3)->point();
      // A flat cell (four samples in one plane, as on a planar patch, up to rounding) has no circumcentre
      // that a double can hold.
      const auto e1 = p1 - p0, e2 = p2 - p0, e3 = p3 - p0;
      const double scale = std::max({e1.squared_length(), e2.squared_length(), e3.squared_length()});
      if (!(std::abs(CGAL::determinant(e1, e2, e3)) > 1e-9 * scale * std::sqrt(scale))) continue;
      auto c = CGAL::circumcenter(p0, p1, p2, p3);
      glm::dvec3 centre(c.x(), c.y(), c.z());
      double distance = glm::length(centre - p);
      // Poles lie along the normal; Voronoi vertices off to the side, near S, come from the sampling
      // pattern (nearly co-circular neighbours), not from the shape.
      double along = distance > 0.0 ? glm::dot(centre - p, normal) / distance : 0.0;
      if (along > pole_alignment) {
        if (distance > best_above) best_above = distance, above = centre;
      } else if (along < -pole_alignment && distance > best_below) {
        best_below = distance, below = centre;
      }
    }
    for (int copy : copies[k]) {
      if (best_above > 0.0 && !unbounded_above) medial.radius_above[copy] = best_above, medial.pole_above[copy] = above;
      if (best_below > 0.0 && !unbounded_below) medial.radius_below[copy] = best_below, medial.pole_below[copy] = below;
    }
  }
  return medial;
}

std::vector<int> vertices_beyond_medial_surface(const Binding& binding, const MedialSurface& medial) {
  std::vector<int> beyond;
  for (size_t v = 0; v < binding.vertices.size(); ++v) {
    const auto& b = binding.vertices[v];
    if (b.status != BindStatus::bound && b.status != BindStatus::singular) continue;
    double h = b.offset.z;
    if (std::abs(h) > medial.radius(b.patch, b.u, b.v, h >= 0.0)) beyond.push_back(static_cast<int>(v));
  }
  return beyond;
}

}  // namespace facewarp
