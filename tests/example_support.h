// Sculpted example shapes of the default head for the tests: each a smooth bump of the skin around one
// marker (the face pushed out, pulled in, sideways), written as OBJ files beside a copy of the default
// scene that names them.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "app/scene.h"
#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "test_support.h"

namespace facewarp::test {

// The default head in `count` sculpted shapes (count ≤ 6), each moving the skin within about a fifth of
// the head's size of marker `markers[k]` (the scene's marker positions at rest).
inline std::vector<Mesh> sculpt_examples(const Mesh& rest, const std::vector<glm::dvec3>& markers, int count) {
  const double size = rest.bounding_diagonal();
  const glm::dvec3 pushes[6] = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, -1, 0.5}, {-1, 0.5, 0}, {0.5, 0.5, -1}};
  const std::vector<glm::dvec3> normals = vertex_normals(rest);
  std::vector<Mesh> shapes;
  for (int k = 0; k < count; ++k) {
    const glm::dvec3 centre = markers[(k * 37 + 11) % markers.size()];
    Mesh shape = rest;
    for (size_t v = 0; v < shape.positions.size(); ++v) {
      const double d = glm::distance(rest.positions[v], centre) / (0.12 * size);
      const double fall = std::exp(-d * d);
      // A push of the region, and a ripple the deformer cannot make from the markers alone.
      shape.positions[v] += 0.03 * size * fall * (glm::normalize(pushes[k]) + 0.3 * std::sin(9.0 * d) * normals[v]);
    }
    shapes.push_back(std::move(shape));
  }
  return shapes;
}

// Writes the shapes as DIR/examples/sculpt_K.obj and returns the folder.
inline std::filesystem::path write_examples(const std::filesystem::path& dir, const std::vector<Mesh>& shapes) {
  const std::filesystem::path folder = dir / "examples";
  std::filesystem::create_directories(folder);
  for (size_t k = 0; k < shapes.size(); ++k) {
    auto saved = save_obj(folder / ("sculpt_" + std::to_string(k) + ".obj"), shapes[k]);
    EXPECT_TRUE(saved) << (saved ? "" : saved.error().message);
  }
  return folder;
}

}  // namespace facewarp::test
