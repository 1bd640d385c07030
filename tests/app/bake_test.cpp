// Baking the default scene's take, and the take's problems: names that do not match, missing samples.
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <glm/geometric.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "geometry/c3d.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "scene_test_support.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::default_scene_in;

TEST(Animation, DefaultTakeMatchesTheScene) {
  auto scene = load_scene(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(scene.ok());
  auto animation = load_scene_animation(*scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  EXPECT_EQ(animation->frame_count(), 144);
  EXPECT_EQ(animation->take.rate, 30.0);
  EXPECT_TRUE(animation->filled.empty());
  EXPECT_TRUE(animation->unused.empty());
}

TEST(Animation, MissingNamesAreListedAndGapsFilled) {
  auto dir = test::temporary_dir();
  Scene scene = default_scene_in(dir);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok());
  MarkerTake renamed = *take;
  renamed.names[0] = "forehead_top_typo";
  renamed.names[3] = "nose_bridge_typo";
  ASSERT_TRUE(save_trc(dir / "renamed.trc", renamed).ok());
  scene.animation = "renamed.trc";
  auto animation = load_scene_animation(scene);
  ASSERT_FALSE(animation.ok());
  EXPECT_NE(
      animation.error().message.find("2 scene marker(s) have no trajectory in the take: forehead_top, nose_bridge"),
      std::string::npos)
      << animation.error().message;

  // A frame of NaNs and a millimetre take: the frame is interpolated and reported, units converted.
  MarkerTake holes = *take;
  for (auto& p : holes.frames[10]) p = glm::dvec3(std::nan(""));
  holes.units = "mm";
  for (auto& frame : holes.frames)
    for (auto& p : frame) p *= 10.0;
  ASSERT_TRUE(save_trc(dir / "holes.trc", holes).ok());
  scene.animation = "holes.trc";
  animation = load_scene_animation(scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  EXPECT_EQ(animation->filled.size(), take->names.size());
  EXPECT_NEAR(animation->take.frames[20][5].x, take->frames[20][5].x, 1e-12);
  EXPECT_NEAR(glm::length(animation->take.frames[10][5] - take->frames[10][5]), 0.0, 0.01);
  auto lines = describe_gaps(*animation, scene);
  EXPECT_EQ(lines[0], "marker 'forehead_top': frame 11 spline");
}

TEST(Bake, ObjFramesAndPointCache) {
  auto dir = test::temporary_dir();
  auto scene = load_scene(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(scene.ok());
  auto animation = load_scene_animation(*scene);
  ASSERT_TRUE(animation.ok());
  auto mesh = load_mesh(scene->resolve(scene->mesh));
  ASSERT_TRUE(mesh.ok());
  // A stand-in deformer that moves everything by the first marker's displacement.
  std::vector<glm::dvec3> out;
  FrameDeform shift = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    out = mesh->positions;
    for (auto& p : out) p += markers[0] - animation->take.frames[0][0];
    return out;
  };
  auto range = parse_frame_range("5:7", *animation);
  ASSERT_TRUE(range.ok());
  auto baked = bake(*mesh, *animation, shift, dir / "obj", BakeFormat::obj, *range);
  ASSERT_TRUE(baked.ok());
  EXPECT_EQ(*baked, 3);
  auto frame = load_mesh(dir / "obj/frame_0006.obj");
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  EXPECT_EQ(frame->positions.size(), mesh->positions.size());
  EXPECT_EQ(frame->triangles, mesh->triangles);
  EXPECT_EQ(frame->corner_uvs.size(), mesh->corner_uvs.size());
  EXPECT_FALSE(std::filesystem::exists(dir / "obj/frame_0008.obj"));

  ASSERT_TRUE(bake(*mesh, *animation, shift, dir / "pc2", BakeFormat::pc2, {}).ok());
  auto cache = read_file(dir / "pc2/take.pc2");
  ASSERT_TRUE(cache.ok());
  EXPECT_EQ(cache->substr(0, 11), "POINTCACHE2");
  int32_t points, samples;
  std::memcpy(&points, cache->data() + 16, 4);
  std::memcpy(&samples, cache->data() + 28, 4);
  EXPECT_EQ(points, static_cast<int32_t>(mesh->positions.size()));
  EXPECT_EQ(samples, 144);
  EXPECT_EQ(cache->size(), 32u + 144u * mesh->positions.size() * 12u);

  // A second bake into the same folder replaces the first: its frames, manifest and a killed write's
  // temporary file go, other files stay; the manifest says what the folder holds, and that it is complete.
  ASSERT_TRUE(write_file_atomically(dir / "obj/notes.txt", "keep me").ok());
  ASSERT_TRUE(write_file_atomically(dir / "obj/frame_0100.obj.tmp-12345", "half").ok());
  auto later = parse_frame_range("10:11", *animation);
  ASSERT_TRUE(later.ok());
  ASSERT_TRUE(bake(*mesh, *animation, shift, dir / "obj", BakeFormat::obj, *later, {}, R"({"deformer": "bids"})").ok());
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "obj"))
    files.insert(entry.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"bake.json", "frame_0010.obj", "frame_0011.obj", "notes.txt"}));
  auto manifest = read_file(dir / "obj/bake.json");
  ASSERT_TRUE(manifest.ok());
  auto json = nlohmann::json::parse(*manifest);
  EXPECT_EQ(json["complete"], true);
  EXPECT_EQ(json["frames"], nlohmann::json({10, 11}));
  EXPECT_EQ(json["count"], 2);
  EXPECT_EQ(json["deformer"], "bids");
  EXPECT_EQ(json["mesh_format"], "obj");

  EXPECT_FALSE(parse_frame_range("0:500", *animation).ok());
  EXPECT_FALSE(parse_frame_range("x:3", *animation).ok());
  EXPECT_FALSE(parse_frame_range("9:3", *animation).ok());
}

}  // namespace
}  // namespace facewarp

namespace facewarp {
namespace {

// A C3D take through the scene: names matched, millimetres converted to the scene's centimetres,
// the markers the scene does not name listed.
TEST(Animation, C3dTake) {
  FACEWARP_REQUIRE_DATA("c3d/btkdata/Input/C3DSamples/c3d.org/sample01/Eb015pr.c3d");
  auto path = test::data_dir() / "c3d/btkdata/Input/C3DSamples/c3d.org/sample01/Eb015pr.c3d";
  auto take = load_c3d(path);
  ASSERT_TRUE(take.ok()) << take.error().message;
  auto dir = test::temporary_dir();
  Scene scene;
  scene.path = dir / "scene.json";
  scene.units = "cm";
  scene.mesh = "head.obj";
  for (int m : {3, 0, 5}) scene.markers.push_back({take->names[m], -1, glm::dvec3(0.0)});
  scene.animation = path.string();
  scene.animation_format = "c3d";
  auto reparsed = parse_scene(scene_json(scene), scene.path);
  ASSERT_TRUE(reparsed.ok()) << reparsed.error().message;
  EXPECT_EQ(reparsed->animation_format, "c3d");
  auto animation = load_scene_animation(*reparsed);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  EXPECT_EQ(animation->frame_count(), 450);
  EXPECT_EQ(animation->take.rate, 50.0);
  EXPECT_EQ(animation->unused.size(), take->names.size() - 3);
  const auto& original = take->frames[200][3];
  ASSERT_FALSE(std::isnan(original.x));
  EXPECT_NEAR(animation->take.frames[200][0].x, 0.1 * original.x, 1e-9);
}

}  // namespace
}  // namespace facewarp
