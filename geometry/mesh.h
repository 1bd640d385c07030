// A triangle mesh as the rest of facewarp sees it: positions in the file's vertex order, triangles
// (polygons fan-triangulated), optional per-corner texture coordinates. Plain data, no OpenMesh types,
// so that every stage can include it cheaply.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace facewarp {

// A named set of the file's polygons: in OBJ the polygons after an `o`, `g` or `usemtl` line up to the
// next line of that kind. A polygon is in at most one group of each kind (its object, group, material).
struct FaceGroup {
  enum class Kind { object, group, material };
  Kind kind = Kind::group;
  std::string name;
  std::vector<int> polygons;  // ascending
  bool operator==(const FaceGroup&) const = default;
};
const char* face_group_keyword(FaceGroup::Kind kind);  // "o", "g", "usemtl"

struct Mesh {
  // positions: one per file vertex, in file order, scene units.
  std::vector<glm::dvec3> positions;
  // triangles: vertex indices, counter-clockwise seen from outside. Polygon k of the file becomes
  // consecutive triangles; triangle_polygon[t] names the polygon triangle t came from.
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_polygon;
  // corner_uvs: empty, or 3 per triangle (corner i of triangle t at 3 t + i).
  std::vector<glm::dvec2> corner_uvs;
  int polygon_count = 0;
  // face_groups: the file's named groups, in the order they first appear; empty when it names none.
  std::vector<FaceGroup> face_groups;

  bool has_uvs() const { return !corner_uvs.empty(); }
  glm::dvec3 triangle_normal(int t) const;  // unit; zero for a degenerate triangle
  double bounding_diagonal() const;
};

// The file's faces again, for writing: per face its corners, as indices 3 t + i into the triangles'
// corners (vertex triangles[c / 3][c % 3], UV corner_uvs[c]). A polygon that was fanned from its first
// corner comes back whole; triangles that do not form one polygon's fan stay triangles.
std::vector<std::vector<int>> face_corners(const Mesh& mesh);

// Per polygon, its group of each kind: an index into face_groups, at [FaceGroup::Kind]; -1 for none.
std::vector<std::array<int, 3>> polygon_groups(const Mesh& mesh);

// The file's groups by name: the vertices of the polygons in its groups of that name (of any kind),
// ascending, one entry per distinct name in the order they first appear.
struct VertexGroup {
  std::string name;
  std::vector<int> vertices;
};
std::vector<VertexGroup> vertex_groups(const Mesh& mesh);
// One name's vertices (empty when the file has no group of that name), and the names alone.
std::vector<int> group_vertices(const Mesh& mesh, std::string_view name);
std::vector<std::string> group_names(const Mesh& mesh);

// Each triangle split into four at its edge midpoints (shared midpoints, corner UVs interpolated):
// the original vertices keep their indices, new ones follow. Used to benchmark large meshes.
Mesh subdivide_midpoint(const Mesh& mesh);

// Area-weighted vertex normals (unit; zero for isolated vertices). The file vertices that a UV seam
// splits share one normal (geometry/mesh_setup.h: weld_uv_seams).
std::vector<glm::dvec3> vertex_normals(const Mesh& mesh);

// A point on the surface: a triangle and barycentric coordinates (weights of its three corners).
struct SurfacePoint {
  int triangle = -1;
  glm::dvec3 barycentric{0.0};
};

glm::dvec3 evaluate(const Mesh& mesh, const SurfacePoint& point);

}  // namespace facewarp
