// Software pictures of a mesh with per-vertex colours (binding status, error maps): an orthographic
// view along a given direction, z-buffered and lit by a head light, written as PNG. Needs no GPU.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

struct MeshView {
  glm::dvec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, 1};  // forward points at the viewer
  int width = 1024;
  std::string title;
  std::vector<std::pair<std::string, std::array<int, 3>>> legend;  // label, RGB
};

// colours: one RGB (0..255) per mesh vertex; triangles with any vertex coloured {-1, -1, -1} are skipped.
Expected<bool> save_mesh_picture(const std::filesystem::path& path, const Mesh& mesh,
                                 const std::vector<std::array<int, 3>>& colours, const MeshView& view);

// A colour ramp for values in [0, 1]: dark blue → cyan → yellow → red.
std::array<int, 3> ramp_colour(double t);

}  // namespace facewarp
