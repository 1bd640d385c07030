// The topology stage on the embedded default scene: it is what `make-default` generates, its control
// topology has the face's holes, mirroring is exact, and marker problems are named.
#include "app/scene_topology.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "app/default_scene.h"
#include "app/scene_surface.h"
#include "app/topology_checks.h"
#include "app/topology_picture.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

const std::filesystem::path default_scene_path() {
  return test::source_dir() / "scenes/default.json";
}

TEST(DefaultScene, CommittedFilesAreWhatTheGeneratorWrites) {
  auto dir = test::temporary_dir();
  ASSERT_TRUE(write_default_scenes(dir).ok());
  for (const char* name : {"default.json", "default_mirrored.json", "default_head.obj", "default_take.trc"})
    EXPECT_TRUE(*read_file(dir / name) == *read_file(test::source_dir() / "scenes" / name))
        << name << " differs from the generator's output; run: facewarp make-default scenes";
}

TEST(DefaultScene, TopologyHasTheFaceOpenings) {
  for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
    auto built = test::build_scene(default_scene_path(), false, mode);
    test::expect_face_topology(built);
    EXPECT_EQ(built.topology.topology.euler_characteristic(), -2);  // mask, mouth, two eyes
    for (const auto& warning : built.topology.warnings) ADD_FAILURE() << warning;
  }
}

TEST(DefaultScene, MirroredTopologyIsExactlySymmetric) {
  for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
    auto built = test::build_scene(default_scene_path(), true, mode);
    test::expect_face_topology(built);
    // Pairs map to each other by name, too.
    const auto& topology = built.topology.topology;
    for (int m = 0; m < topology.marker_count; ++m) {
      std::string name = built.topology.markers.names[m], image = built.topology.markers.names[topology.mirror[m]];
      std::string expected = name.ends_with("_L")   ? name.substr(0, name.size() - 2) + "_R"
                             : name.ends_with("_R") ? name.substr(0, name.size() - 2) + "_L"
                                                    : name;
      EXPECT_EQ(image, expected);
    }
  }
}

TEST(DefaultScene, ControlPolyhedronObjListsMarkersThenInsertedPoints) {
  auto built = test::build_scene(default_scene_path());
  std::string obj = control_obj_text(built.topology);
  size_t v = 0, f = 0;
  for (size_t at = 0; (at = obj.find('\n', at)) != std::string::npos; ++at) {
    if (obj.compare(at + 1, 2, "v ") == 0) ++v;
    if (obj.compare(at + 1, 2, "f ") == 0) ++f;
  }
  EXPECT_EQ(v, built.topology.positions.size());
  EXPECT_EQ(f, built.topology.topology.triangles.size());
  for (size_t m = 0; m < built.scene.markers.size(); ++m)
    EXPECT_NEAR(glm::length(built.topology.positions[m] - *built.scene.markers[m].position), 0.0, 0.05);
}

TEST(DefaultScene, PicturesAreWritten) {
  auto built = test::build_scene(default_scene_path());
  auto dir = test::temporary_dir();
  auto picture = domain_picture(built.topology, built.scene);
  ASSERT_TRUE(save_domain_picture(dir / "t.png", picture).ok());
  ASSERT_TRUE(save_domain_picture(dir / "t.svg", picture).ok());
  EXPECT_GT(std::filesystem::file_size(dir / "t.png"), 10000u);
  EXPECT_NE(read_file(dir / "t.svg")->find(">nose_tip<"), std::string::npos);
  EXPECT_FALSE(save_domain_picture(dir / "t.bmp", picture).ok());
}

// Marker problems found when placing markers on the mesh.
TEST(SceneTopology, MarkerErrorsAreNamed) {
  auto built = test::build_scene(default_scene_path());
  TriangleBvh bvh(built.mesh);
  auto fails_with = [&](Scene scene, const std::string& message) {
    auto result = build_scene_topology(scene, built.mesh, bvh);
    ASSERT_FALSE(result.ok());
    EXPECT_NE(result.error().message.find(message), std::string::npos) << result.error().message;
  };
  Scene out_of_range = built.scene;
  out_of_range.markers[3].position.reset();
  out_of_range.markers[3].vertex = 1 << 30;
  fails_with(out_of_range,
             fmt::format("marker '{}': vertex {} is out of range", out_of_range.markers[3].name, 1 << 30));
  Scene coincident = built.scene;
  coincident.markers[5].position = coincident.markers[2].position;
  fails_with(coincident, fmt::format("markers '{}' and '{}' are at the same place", coincident.markers[2].name,
                                     coincident.markers[5].name));
  Scene unpaired = built.scene;
  unpaired.mirror = true;
  unpaired.markers.push_back({"lonely", -1, glm::dvec3(3, 1, 8)});
  fails_with(unpaired, "marker 'lonely' has no mirror partner");
}

}  // namespace
}  // namespace facewarp

namespace facewarp {
namespace {

// Edge offsets from the scene reach the surface, and round-trip through the scene file.
TEST(DefaultScene, EdgeOffsetsFromTheScene) {
  auto built = test::build_scene(default_scene_path());
  auto plain = build_scene_surface(built.scene, built.topology);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  const ControlMesh& mesh = plain->surface.mesh();
  int from = built.scene.marker_index("cheek_L"), to = -1;
  for (const auto& edge : mesh.edges)
    if (edge[0] == from || edge[1] == from) to = edge[0] == from ? edge[1] : edge[0];
  ASSERT_GE(to, 0);
  Scene scene = built.scene;
  scene.edge_offsets.push_back({"cheek_L", scene.markers[to].name, 0.1, -0.05});
  auto again = parse_scene(scene_json(scene), scene.path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  ASSERT_EQ(again->edge_offsets.size(), 1u);
  EXPECT_EQ(again->edge_offsets[0].across, -0.05);
  auto offset = build_scene_surface(*again, built.topology);
  ASSERT_TRUE(offset.ok()) << offset.error().message;
  int moved = 0;
  for (size_t e = 0; e < mesh.edges.size(); ++e)
    for (int end = 0; end < 2; ++end)
      moved += glm::length(offset->surface.edge_point(int(e), end) - plain->surface.edge_point(int(e), end)) > 1e-9;
  EXPECT_EQ(moved, 1);
  scene.edge_offsets = {{"cheek_L", "forehead_top", 0.1, 0.0}};
  auto missing = build_scene_surface(scene, built.topology);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("edge offset cheek_L–forehead_top: the control topology has no such edge"),
            std::string::npos);
}

}  // namespace
}  // namespace facewarp
