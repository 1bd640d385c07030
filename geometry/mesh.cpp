#include "geometry/mesh.h"

#include <glm/geometric.hpp>

namespace facewarp {

glm::dvec3 Mesh::triangle_normal(int t) const {
  const auto& tri = triangles[t];
  glm::dvec3 n = glm::cross(positions[tri[1]] - positions[tri[0]], positions[tri[2]] - positions[tri[0]]);
  double length = glm::length(n);
  return length > 0.0 ? n / length : glm::dvec3(0.0);
}

double Mesh::bounding_diagonal() const {
  if (positions.empty()) return 0.0;
  glm::dvec3 lo = positions[0], hi = positions[0];
  for (const auto& p : positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return glm::length(hi - lo);
}

std::vector<glm::dvec3> vertex_normals(const Mesh& mesh) {
  std::vector<glm::dvec3> normals(mesh.positions.size(), glm::dvec3(0.0));
  for (const auto& tri : mesh.triangles) {
    const auto& p = mesh.positions;
    glm::dvec3 n = glm::cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]]);  // |n| = 2 area
    for (int v : tri) normals[v] += n;
  }
  for (auto& n : normals) {
    double length = glm::length(n);
    if (length > 0.0) n /= length;
  }
  return normals;
}

glm::dvec3 evaluate(const Mesh& mesh, const SurfacePoint& point) {
  const auto& tri = mesh.triangles[point.triangle];
  return point.barycentric[0] * mesh.positions[tri[0]] + point.barycentric[1] * mesh.positions[tri[1]] +
         point.barycentric[2] * mesh.positions[tri[2]];
}

}  // namespace facewarp
