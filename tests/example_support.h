// Sculpted example shapes of the default head for the tests: each a smooth bump of the skin around one
// marker (the face pushed out, pulled in, sideways), written as OBJ files beside a copy of the default
// scene that names them.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "app/pipeline.h"
#include "app/scene.h"
#include "app/scene_test_support.h"
#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "geometry/trc.h"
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

// A take of mixtures of the shapes' markers (`points` evaluated on each; `rest` the markers at rest), 12
// frames whose weights change over the take, written as `file` (TRC, the scene's `names` and `units`);
// returns the weights per frame.
inline std::vector<std::vector<double>> write_mixture_take(
    const std::filesystem::path& file, const std::vector<Mesh>& shapes, const std::vector<SurfacePoint>& points,
    const std::vector<glm::dvec3>& rest, const std::vector<std::string>& names, const std::string& units) {
  std::vector<std::vector<glm::dvec3>> shape_markers;
  for (const Mesh& shape : shapes) {
    shape_markers.emplace_back();
    for (const auto& p : points) shape_markers.back().push_back(evaluate(shape, p));
  }
  MarkerTake take;
  take.names = names;
  take.rate = 30.0;
  take.units = units;
  std::vector<std::vector<double>> mix;
  for (int f = 0; f < 12; ++f) {
    std::vector<double> w(shapes.size());
    for (size_t k = 0; k < w.size(); ++k)
      w[k] = k == 0 ? 0.8 * f / 11.0 : k == 1 ? 0.5 * std::sin(0.5 * f) : (f % 3 == 0 ? 1.0 : 0.25);
    std::vector<glm::dvec3> frame = rest;
    for (size_t m = 0; m < frame.size(); ++m)
      for (size_t k = 0; k < w.size(); ++k) frame[m] += w[k] * (shape_markers[k][m] - rest[m]);
    take.frames.push_back(frame);
    mix.push_back(w);
  }
  auto saved = save_trc(file, take);
  EXPECT_TRUE(saved) << (saved ? "" : saved.error().message);
  return mix;
}

// The default scene written as `dir`/scene.json with `count` sculpted shapes in `dir`/examples (named by its
// "examples" when `named`) and a take of their mixtures, `dir`/mix.trc, as its animation.
struct ExampleScene {
  std::filesystem::path path;
  std::vector<Mesh> shapes;
  std::vector<std::vector<double>> mix;  // the take's weights per frame
};
inline ExampleScene write_example_scene(const std::filesystem::path& dir, int count, bool named = true) {
  Scene scene = default_scene_in(dir);
  auto rest = run_pipeline(source_dir() / "scenes/default.json", Stage::topology);
  EXPECT_TRUE(rest.ok());
  ExampleScene out;
  if (!rest) return out;
  const SceneTopology& topology = rest->topology;
  out.shapes = sculpt_examples(rest->mesh, topology.markers.positions, count);
  write_examples(dir, out.shapes);
  out.mix = write_mixture_take(dir / "mix.trc", out.shapes, topology.markers.points, topology.markers.positions,
                               topology.markers.names, scene.units);
  if (named) scene.examples.meshes = {"examples"};
  scene.animation = "mix.trc";
  scene.animation_format = "trc";
  scene.animation_options = {};
  out.path = dir / "scene.json";
  EXPECT_TRUE(save_scene(scene, out.path).ok());
  return out;
}

}  // namespace facewarp::test
