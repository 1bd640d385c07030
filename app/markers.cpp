#include "app/markers.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "geometry/bvh.h"
#include "geometry/trc.h"

namespace facewarp {

std::vector<std::pair<int, int>> find_mirror_pairs(const Scene& scene) {
  std::vector<std::pair<int, int>> pairs;
  std::set<int> paired;
  for (const auto& [left, right] : scene.mirror_pairs) {
    int l = scene.marker_index(left), r = scene.marker_index(right);
    if (l < 0 || r < 0) continue;  // rejected when the scene was read
    pairs.push_back({l, r});
    paired.insert(l);
    paired.insert(r);
  }
  for (size_t l = 0; l < scene.markers.size(); ++l) {
    const std::string& name = scene.markers[l].name;
    if (name.size() < 3 || !name.ends_with("_L") || paired.count(int(l))) continue;
    int r = scene.marker_index(name.substr(0, name.size() - 2) + "_R");
    if (r < 0 || paired.count(r)) continue;
    pairs.push_back({static_cast<int>(l), r});
    paired.insert(static_cast<int>(l));
    paired.insert(r);
  }
  return pairs;
}

namespace {

MarkerSet place_or_throw(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh) {
  MarkerSet set;
  std::vector<glm::dvec3> vertex_normal = vertex_normals(mesh);
  // A triangle that uses each vertex, and the corner it has there.
  std::vector<std::pair<int, int>> corner_of(mesh.positions.size(), {-1, -1});
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i)
      if (corner_of[mesh.triangles[t][i]].first < 0) corner_of[mesh.triangles[t][i]] = {static_cast<int>(t), i};
  const double diagonal = mesh.bounding_diagonal();
  for (const auto& marker : scene.markers) {
    SurfacePoint point;
    double snap = 0.0;
    if (marker.position) {
      ClosestPoint closest = bvh.closest_point(*marker.position);
      // Positions so far out that distances overflow find no triangle; far beyond the head, they are a
      // mistake, not a marker to snap.
      if (closest.point.triangle < 0 || closest.distance > 10.0 * diagonal)
        throw DataError(
            fmt::format("marker '{}': its position ({:.6g}, {:.6g}, {:.6g}) is too far from the mesh "
                        "(which is {} across) to be placed on it",
                        marker.name, marker.position->x, marker.position->y, marker.position->z,
                        length_text(diagonal, scene.units)));
      point = closest.point;
      snap = closest.distance;
      if (snap > 0.05 * diagonal)
        set.warnings.push_back(fmt::format("marker '{}' is {} from the surface; it was moved onto it", marker.name,
                                           length_text(snap, scene.units)));
    } else {
      if (marker.vertex >= static_cast<int>(mesh.positions.size()))
        throw DataError(fmt::format("marker '{}': vertex {} is out of range (the mesh has {} vertices)", marker.name,
                                    marker.vertex, mesh.positions.size()));
      auto [triangle, corner] = corner_of[marker.vertex];
      if (triangle < 0)
        throw DataError(fmt::format("marker '{}': vertex {} belongs to no face", marker.name, marker.vertex));
      point.triangle = triangle;
      point.barycentric = glm::dvec3(0.0);
      point.barycentric[corner] = 1.0;
    }
    const auto& tri = mesh.triangles[point.triangle];
    glm::dvec3 normal = point.barycentric[0] * vertex_normal[tri[0]] + point.barycentric[1] * vertex_normal[tri[1]] +
                        point.barycentric[2] * vertex_normal[tri[2]];
    if (glm::length(normal) <= 0.0) normal = mesh.triangle_normal(point.triangle);
    set.names.push_back(marker.name);
    set.points.push_back(point);
    set.positions.push_back(evaluate(mesh, point));
    set.normals.push_back(glm::length(normal) > 0.0 ? glm::normalize(normal) : normal);
    set.snap_distances.push_back(snap);
  }
  // Coincident markers, by sorting along x.
  const double tolerance = 1e-6 * diagonal;
  std::vector<int> order(set.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return set.positions[a].x < set.positions[b].x; });
  for (size_t i = 0; i < order.size(); ++i)
    for (size_t j = i + 1; j < order.size() && set.positions[order[j]].x - set.positions[order[i]].x <= tolerance; ++j)
      if (glm::length(set.positions[order[j]] - set.positions[order[i]]) <= tolerance)
        throw DataError(fmt::format("markers '{}' and '{}' are at the same place on the surface",
                                    set.names[std::min(order[i], order[j])], set.names[std::max(order[i], order[j])]));
  set.mirror_pairs = find_mirror_pairs(scene);
  return set;
}

}  // namespace

Expected<MarkerSet> place_markers(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh) {
  return catch_data_errors([&] { return place_or_throw(scene, mesh, bvh); });
}

}  // namespace facewarp
