// Reading and writing meshes. OBJ, PLY, OFF and STL are read through OpenMesh after a validating scan
// that reports malformed content with file and line; the vertex count and order are exactly the file's
// (STL, which has no shared vertices, numbers them by first appearance).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

Expected<Mesh> load_mesh(const std::filesystem::path& path);

// A polygon's triangles, by corner index: the fan from corner 0 (as files mean their polygons) for a
// triangle, a quad, a convex polygon or one whose edges cross in its plane; for a polygon of five or
// more corners that is not convex, its ears cut off, every triangle turning the polygon's way (a fan
// would fold some over).
std::vector<std::array<int, 3>> polygon_triangles(std::span<const glm::dvec3> points);
// Whether load_mesh reads files of this name (.obj, .ply, .off, .stl, each also gzipped; any case).
bool is_mesh_file(const std::filesystem::path& path);
// The file's name without its mesh extension and .gz: "head.obj.gz" → "head".
std::string mesh_file_stem(const std::filesystem::path& path);

// Writes v (and vt, when the mesh has UVs) and f lines; atomic.
Expected<bool> save_obj(const std::filesystem::path& path, const Mesh& mesh);
std::string obj_text(const Mesh& mesh);

// What a PLY file holds: per vertex its position, then a colour and float properties by name where given;
// the faces as lists of vertex indices (none: a point cloud, with no face element).
struct PlyContent {
  std::span<const glm::dvec3> positions;
  std::span<const std::array<uint8_t, 3>> colours;                      // empty, or one per vertex
  std::vector<std::pair<std::string, std::span<const double>>> values;  // each one per vertex
  std::span<const std::vector<int>> faces;
  std::string comment;  // one line
};
// The PLY file in text (positions to 7 significant digits, values to 6) or binary little-endian (floats,
// colours as uchar, faces as a uchar count and int indices).
std::string ply_bytes(const PlyContent& content, bool binary = false);

}  // namespace facewarp
