// Fuzz target: the mesh reader on arbitrary bytes, through a file since the reader takes paths. The
// first byte picks the format ('o' OBJ, 'p' PLY, 'f' OFF, 's' STL, any other by its value mod 4), the
// rest is the file. A mesh it accepts must index only its own vertices.
#include <unistd.h>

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
  if (mesh)
    for (const auto& triangle : mesh->triangles)
      for (int v : triangle)
        if (v < 0 || static_cast<size_t>(v) >= mesh->positions.size()) std::abort();
  return 0;
}
