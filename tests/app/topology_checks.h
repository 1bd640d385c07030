// Checks on a scene's topology stage shared by the default-scene and real-data tests.
#pragma once

#include "app/scene_topology.h"
#include "geometry/bvh.h"
#include "geometry/mesh_io.h"
#include "geometry/topology_checks.h"

namespace facewarp::test {

struct BuiltScene {
  Scene scene;
  Mesh mesh;
  SceneTopology topology;
};

inline BuiltScene build_scene(const std::filesystem::path& path, std::optional<bool> mirror = std::nullopt,
                              std::optional<TopologyMode> mode = std::nullopt) {
  BuiltScene built;
  auto scene = load_scene(path);
  EXPECT_TRUE(scene.ok()) << (scene.ok() ? "" : scene.error().message);
  if (!scene.ok()) return built;
  built.scene = *scene;
  if (mirror) built.scene.mirror = *mirror;
  if (mode) built.scene.topology_mode = *mode;
  auto mesh = load_mesh(built.scene.resolve(built.scene.mesh));
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  if (!mesh.ok()) return built;
  built.mesh = *mesh;
  TriangleBvh bvh(built.mesh);
  auto topology = build_scene_topology(built.scene, built.mesh, bvh);
  EXPECT_TRUE(topology.ok()) << (topology.ok() ? "" : topology.error().message);
  if (topology.ok()) built.topology = *topology;
  return built;
}

// The input the topology stage gave to build_control_topology, for the loop checks.
inline TopologyInput boundaries_of(const BuiltScene& built) {
  TopologyInput input;
  for (const auto& spec : built.scene.boundaries) {
    TopologyBoundary boundary{spec.name, spec.kind, {}};
    for (const auto& name : spec.markers) boundary.markers.push_back(built.scene.marker_index(name));
    input.boundaries.push_back(boundary);
  }
  return input;
}

// χ = 2 - 2g - b with g = 0 and one border loop per mask or opening; every loop kept in order.
inline void expect_face_topology(const BuiltScene& built) {
  int loops = 0;
  for (const auto& boundary : built.scene.boundaries) loops += boundary.kind != BoundaryKind::midline;
  const auto& topology = built.topology.topology;
  ASSERT_FALSE(topology.triangles.empty());
  EXPECT_EQ(topology.euler_characteristic(), 2 - loops);
  EXPECT_EQ(topology.boundary_loop_count(), loops);
  expect_loops_kept(topology, boundaries_of(built));
  expect_oriented_manifold(topology);
  if (built.scene.topology_mode == TopologyMode::conforming && !built.scene.mirror)
    expect_empty_circumcircles(topology, topology.domain_points);
  if (built.scene.mirror) expect_mirror_symmetric(topology);
}

}  // namespace facewarp::test
