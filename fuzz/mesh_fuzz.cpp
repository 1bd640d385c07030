// Fuzz target: the mesh reader on arbitrary bytes, through a file since the reader takes paths. The
// first byte picks the format ('o' OBJ, 'p' PLY, 'f' OFF, 's' STL, any other by its value mod 4), the
// rest is the file. A mesh it accepts must hold what the rest of facewarp relies on: finite coordinates
// within ±1e9, triangles of three distinct vertices of its own, a polygon for every triangle, UVs (when
// any) finite and three per triangle, its faces written back whole, and its named groups (OBJ o, g,
// usemtl) valid and read back from what is written.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "geometry/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const extensions[] = {".obj", ".ply", ".off", ".stl"};
  const char* extension = data[0] == 'o'   ? ".obj"
                          : data[0] == 'p' ? ".ply"
                          : data[0] == 'f' ? ".off"
                          : data[0] == 's' ? ".stl"
                                           : extensions[data[0] % 4];
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("facewarp-fuzz-" + std::to_string(getpid()) + extension);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  auto mesh = facewarp::load_mesh(path);
  if (!mesh) return 0;
  for (const auto& p : mesh->positions)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[k]) || std::abs(p[k]) > 1e9) std::abort();
  if (mesh->triangles.empty() || mesh->triangle_polygon.size() != mesh->triangles.size()) std::abort();
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    const auto& triangle = mesh->triangles[t];
    for (int v : triangle)
      if (v < 0 || static_cast<size_t>(v) >= mesh->positions.size()) std::abort();
    if (triangle[0] == triangle[1] || triangle[1] == triangle[2] || triangle[0] == triangle[2]) std::abort();
    if (mesh->triangle_polygon[t] < 0 || mesh->triangle_polygon[t] >= mesh->polygon_count) std::abort();
  }
  if (mesh->has_uvs()) {
    if (mesh->corner_uvs.size() != 3 * mesh->triangles.size()) std::abort();
    for (const auto& uv : mesh->corner_uvs)
      if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) std::abort();
  }
  size_t corners = 0;
  for (const auto& face : facewarp::face_corners(*mesh)) corners += face.size() - 2;
  if (corners != mesh->triangles.size()) std::abort();  // every triangle in exactly one written face
  // Named groups: named, not empty, their polygons ascending and the mesh's; read back from the OBJ text
  // written, the same groups.
  for (const auto& group : mesh->face_groups) {
    if (group.name.empty() || group.polygons.empty()) std::abort();
    for (size_t k = 0; k < group.polygons.size(); ++k)
      if (group.polygons[k] < 0 || group.polygons[k] >= mesh->polygon_count ||
          (k > 0 && group.polygons[k] <= group.polygons[k - 1]))
        std::abort();
  }
  if (!mesh->face_groups.empty()) {
    const std::filesystem::path again = path.string() + ".obj";
    if (!facewarp::save_obj(again, *mesh)) std::abort();
    auto reread = facewarp::load_mesh(again);
    std::filesystem::remove(again);
    if (!reread || reread->face_groups.size() != mesh->face_groups.size()) std::abort();
    for (const auto& group : mesh->face_groups)  // the same groups, perhaps in another order
      if (std::find(reread->face_groups.begin(), reread->face_groups.end(), group) == reread->face_groups.end())
        std::abort();
  }
  return 0;
}
