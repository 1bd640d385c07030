#include "geometry/mesh.h"

#include <algorithm>
#include <map>

#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"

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

const char* face_group_keyword(FaceGroup::Kind kind) {
  return kind == FaceGroup::Kind::object ? "o" : kind == FaceGroup::Kind::group ? "g" : "usemtl";
}

std::vector<std::array<int, 3>> polygon_groups(const Mesh& mesh) {
  std::vector<std::array<int, 3>> groups(static_cast<size_t>(std::max(mesh.polygon_count, 0)), {-1, -1, -1});
  for (size_t g = 0; g < mesh.face_groups.size(); ++g)
    for (int p : mesh.face_groups[g].polygons)
      if (p >= 0 && p < mesh.polygon_count)
        groups[p][static_cast<size_t>(mesh.face_groups[g].kind)] = static_cast<int>(g);
  return groups;
}

std::vector<VertexGroup> vertex_groups(const Mesh& mesh) {
  std::vector<VertexGroup> named;
  std::map<std::string_view, int> index_of_name;
  std::vector<int> name_of(mesh.face_groups.size());
  for (size_t g = 0; g < mesh.face_groups.size(); ++g) {
    auto [found, added] = index_of_name.try_emplace(mesh.face_groups[g].name, static_cast<int>(named.size()));
    if (added) named.push_back({mesh.face_groups[g].name, {}});
    name_of[g] = found->second;
  }
  if (mesh.triangle_polygon.size() != mesh.triangles.size()) return named;
  const std::vector<std::array<int, 3>> of_polygon = polygon_groups(mesh);
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int g : of_polygon[mesh.triangle_polygon[t]])
      if (g >= 0)
        for (int v : mesh.triangles[t]) named[name_of[g]].vertices.push_back(v);
  for (VertexGroup& group : named) {
    std::sort(group.vertices.begin(), group.vertices.end());
    group.vertices.erase(std::unique(group.vertices.begin(), group.vertices.end()), group.vertices.end());
  }
  return named;
}

std::vector<int> group_vertices(const Mesh& mesh, std::string_view name) {
  for (VertexGroup& group : vertex_groups(mesh))
    if (group.name == name) return std::move(group.vertices);
  return {};
}

std::vector<std::string> group_names(const Mesh& mesh) {
  std::vector<std::string> names;
  for (const VertexGroup& group : vertex_groups(mesh)) names.push_back(group.name);
  return names;
}

std::vector<glm::dvec3> vertex_normals(const Mesh& mesh) {
  return vertex_normals(mesh, weld_uv_seams(mesh));
}

std::vector<glm::dvec3> vertex_normals(const Mesh& mesh, const WeldMap& weld) {
  std::vector<glm::dvec3> normals(mesh.positions.size(), glm::dvec3(0.0));
  for (const auto& tri : mesh.triangles) {
    const auto& p = mesh.positions;
    glm::dvec3 n = glm::cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]]);  // |n| = 2 area
    for (int v : tri) normals[v] += n;
  }
  // The file vertices of one surface point (split by a UV seam) get one normal: no crease along seams.
  if (weld.duplicates() > 0) {
    std::vector<glm::dvec3> welded(weld.welded_count(), glm::dvec3(0.0));
    for (size_t v = 0; v < normals.size(); ++v) welded[weld.welded_of[v]] += normals[v];
    for (size_t v = 0; v < normals.size(); ++v) normals[v] = welded[weld.welded_of[v]];
  }
  for (auto& n : normals) {
    double length = glm::length(n);
    if (length > 0.0) n /= length;
  }
  return normals;
}

std::vector<std::vector<int>> face_corners(const Mesh& mesh) {
  std::vector<std::vector<int>> faces;
  const int count = static_cast<int>(mesh.triangles.size());
  const bool polygons = mesh.triangle_polygon.size() == mesh.triangles.size();
  auto same_corner = [&](int a, int b) {
    return mesh.triangles[a / 3][a % 3] == mesh.triangles[b / 3][b % 3] &&
           (!mesh.has_uvs() || mesh.corner_uvs[a] == mesh.corner_uvs[b]);
  };
  for (int t = 0; t < count;) {
    // The run of triangles from one polygon, taken whole when it is the fan (c0, ck, ck+1).
    int end = t + 1;
    if (polygons)
      while (end < count && mesh.triangle_polygon[end] == mesh.triangle_polygon[t] && same_corner(3 * end, 3 * t) &&
             same_corner(3 * end + 1, 3 * (end - 1) + 2))
        ++end;
    std::vector<int> face{3 * t, 3 * t + 1, 3 * t + 2};
    for (int k = t + 1; k < end; ++k) face.push_back(3 * k + 2);
    faces.push_back(std::move(face));
    t = end;
  }
  return faces;
}

Mesh subdivide_midpoint(const Mesh& mesh) {
  Mesh result;
  result.positions = mesh.positions;
  std::map<std::pair<int, int>, int> midpoint;
  auto middle = [&](int a, int b) {
    auto key = std::minmax(a, b);
    auto [it, inserted] = midpoint.try_emplace(key, static_cast<int>(result.positions.size()));
    if (inserted) result.positions.push_back(0.5 * (mesh.positions[a] + mesh.positions[b]));
    return it->second;
  };
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    int a = mesh.triangles[t][0], b = mesh.triangles[t][1], c = mesh.triangles[t][2];
    int ab = middle(a, b);
    int bc = middle(b, c);
    int ca = middle(c, a);
    std::array<std::array<int, 3>, 4> children = {{{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}}};
    for (const auto& child : children) {
      result.triangles.push_back(child);
      result.triangle_polygon.push_back(mesh.triangle_polygon.empty() ? static_cast<int>(t) : mesh.triangle_polygon[t]);
    }
    if (mesh.has_uvs()) {
      glm::dvec2 ua = mesh.corner_uvs[3 * t], ub = mesh.corner_uvs[3 * t + 1], uc = mesh.corner_uvs[3 * t + 2];
      glm::dvec2 uab = 0.5 * (ua + ub), ubc = 0.5 * (ub + uc), uca = 0.5 * (uc + ua);
      for (const auto& uv : {ua, uab, uca, uab, ub, ubc, uca, ubc, uc, uab, ubc, uca}) result.corner_uvs.push_back(uv);
    }
  }
  result.polygon_count = mesh.polygon_count;
  result.face_groups = mesh.face_groups;
  return result;
}

glm::dvec3 evaluate(const Mesh& mesh, const SurfacePoint& point) {
  const auto& tri = mesh.triangles[point.triangle];
  return point.barycentric[0] * mesh.positions[tri[0]] + point.barycentric[1] * mesh.positions[tri[1]] +
         point.barycentric[2] * mesh.positions[tri[2]];
}

}  // namespace facewarp
