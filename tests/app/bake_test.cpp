// Baking the default scene's take, and the take's problems: names that do not match, missing samples.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <fmt/format.h>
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
  auto options = [](BakeFormat format, BakeRange frames) {
    BakeOptions result;
    result.format = format;
    result.range = frames;
    return result;
  };
  auto baked = bake(*mesh, *animation, shift, dir / "obj", options(BakeFormat::obj, *range));
  ASSERT_TRUE(baked.ok());
  EXPECT_EQ(baked->frames, 3);
  auto frame = load_mesh(dir / "obj/frame_0006.obj");
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  EXPECT_EQ(frame->positions.size(), mesh->positions.size());
  EXPECT_EQ(frame->triangles, mesh->triangles);
  EXPECT_EQ(frame->corner_uvs.size(), mesh->corner_uvs.size());
  EXPECT_FALSE(std::filesystem::exists(dir / "obj/frame_0008.obj"));

  ASSERT_TRUE(bake(*mesh, *animation, shift, dir / "pc2", options(BakeFormat::pc2, {})).ok());
  auto cache = read_file(dir / "pc2/take.pc2");
  ASSERT_TRUE(cache.ok());
  EXPECT_EQ(cache->substr(0, 11), "POINTCACHE2");
  int32_t points, samples;
  std::memcpy(&points, cache->data() + 16, 4);
  std::memcpy(&samples, cache->data() + 28, 4);
  EXPECT_EQ(points, static_cast<int32_t>(mesh->positions.size()));
  EXPECT_EQ(samples, 144);
  EXPECT_EQ(cache->size(), 32u + 144u * mesh->positions.size() * 12u);

  // A second bake into the same folder replaces the first: its frames and manifest go, and a write of one of
  // its files that a killed process left; the manifest says what the folder holds, and that it is complete.
  ASSERT_TRUE(write_file_atomically(dir / "obj/frame_0006.obj.tmp-999999999", "half").ok());
  auto later = parse_frame_range("10:11", *animation);
  ASSERT_TRUE(later.ok());
  ASSERT_TRUE(
      bake(*mesh, *animation, shift, dir / "obj", options(BakeFormat::obj, *later), {}, R"({"deformer": "bids"})")
          .ok());
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "obj"))
    files.insert(entry.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"bake.json", "frame_0010.obj", "frame_0011.obj"}));
  auto manifest = read_file(dir / "obj/bake.json");
  ASSERT_TRUE(manifest.ok());
  auto json = nlohmann::json::parse(*manifest);
  EXPECT_EQ(json["complete"], true);
  EXPECT_EQ(json["frames"], nlohmann::json({10, 11}));
  EXPECT_EQ(json["count"], 2);
  EXPECT_EQ(json["deformer"], "bids");
  EXPECT_EQ(json["mesh_format"], "obj");
  EXPECT_EQ(json["files"], nlohmann::json({"frame_0010.obj", "frame_0011.obj"}));

  EXPECT_FALSE(parse_frame_range("0:500", *animation).ok());
  EXPECT_FALSE(parse_frame_range("x:3", *animation).ok());
  EXPECT_FALSE(parse_frame_range("9:3", *animation).ok());
}

// Reads `count` values of T at `offset`, big-endian when `big`.
template <class T>
std::vector<T> read_values(const std::string& bytes, size_t offset, size_t count, bool big) {
  std::vector<T> values(count);
  for (size_t i = 0; i < count; ++i) {
    char raw[sizeof(T)];
    std::memcpy(raw, bytes.data() + offset + i * sizeof(T), sizeof(T));
    if (big) std::reverse(raw, raw + sizeof(T));
    std::memcpy(&values[i], raw, sizeof(T));
  }
  return values;
}

struct BakeFixture {
  Scene scene;
  SceneAnimation animation;
  Mesh mesh;
  std::vector<glm::dvec3> out;
  FrameDeform deform;
  // The positions the deformer gives for take frame index f.
  std::vector<glm::dvec3> expected(int f) { return deform(animation.take.frames[static_cast<size_t>(f)]); }
};

// The default scene with a stand-in deformer: every vertex moves by the first marker's displacement and
// the mesh bends a little with the frame (so that frames differ in shape, not only in place).
BakeFixture default_bake() {
  BakeFixture fixture;
  fixture.scene = *load_scene(test::source_dir() / "scenes/default.json");
  fixture.animation = *load_scene_animation(fixture.scene);
  fixture.mesh = *load_mesh(fixture.scene.resolve(fixture.scene.mesh));
  fixture.deform = [&fixture](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    const glm::dvec3 shift = markers[0] - fixture.animation.take.frames[0][0];
    fixture.out = fixture.mesh.positions;
    for (auto& p : fixture.out) p += shift + glm::dvec3(0.0, 0.1 * shift.x * p.x, 0.0);
    return fixture.out;
  };
  return fixture;
}

// PC2 and MDD: headers as the formats define them, the frames written as they came, the rate where the
// format has room for it.
TEST(Bake, Pc2AndMddCachesHoldEveryFrame) {
  auto dir = test::temporary_dir();
  BakeFixture f = default_bake();
  const size_t n = f.mesh.positions.size();
  BakeOptions options;
  options.range = *parse_frame_range("3:12", f.animation);
  options.frame = *export_frame(f.scene, "", "");
  options.format = BakeFormat::pc2;
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  auto pc2 = read_file(dir / "take.pc2");
  ASSERT_TRUE(pc2.ok());
  ASSERT_EQ(pc2->size(), 32u + 10u * n * 12u);
  EXPECT_EQ(read_values<int32_t>(*pc2, 12, 2, false), (std::vector<int32_t>{1, static_cast<int32_t>(n)}));
  EXPECT_EQ(read_values<float>(*pc2, 20, 2, false), (std::vector<float>{3.0f, 1.0f}));  // start frame, step
  EXPECT_EQ(read_values<int32_t>(*pc2, 28, 1, false)[0], 10);
  options.format = BakeFormat::mdd;
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "take.pc2")) << "a re-bake removes the earlier cache";
  auto mdd = read_file(dir / "take.mdd");
  ASSERT_TRUE(mdd.ok());
  ASSERT_EQ(mdd->size(), 8u + 10u * 4u + 10u * n * 12u);
  EXPECT_EQ(read_values<int32_t>(*mdd, 0, 2, true), (std::vector<int32_t>{10, static_cast<int32_t>(n)}));
  auto times = read_values<float>(*mdd, 8, 10, true);
  EXPECT_FLOAT_EQ(times[1], static_cast<float>(1.0 / f.animation.take.rate));
  for (int frame : {0, 4, 9}) {
    auto expected = f.expected(2 + frame);  // frame 3 is index 2
    auto from_pc2 = read_values<float>(*pc2, 32 + static_cast<size_t>(frame) * n * 12, 3 * n, false);
    auto from_mdd = read_values<float>(*mdd, 48 + static_cast<size_t>(frame) * n * 12, 3 * n, true);
    for (size_t v = 0; v < n; v += 97)
      for (int k = 0; k < 3; ++k) {
        EXPECT_FLOAT_EQ(from_pc2[3 * v + k], static_cast<float>(expected[v][k]));
        EXPECT_FLOAT_EQ(from_mdd[3 * v + k], static_cast<float>(expected[v][k]));
      }
  }
  auto manifest = nlohmann::json::parse(*read_file(dir / "bake.json"));
  EXPECT_EQ(manifest["mesh_format"], "mdd");
  EXPECT_EQ(manifest["rate"], f.animation.take.rate);
  EXPECT_EQ(manifest["axes"], nlohmann::json({{"up", "y"}, {"forward", "z"}}));
  EXPECT_EQ(manifest["units"], "cm");
}

// Binary PLY frames read back through facewarp's own reader; polygons stay polygons.
// A bake owns only what its manifest lists: a folder of the user's files is refused by name and left as it
// was; with force the bake goes beside them, and still never writes over one.
TEST(Bake, FilesNoBakeWroteAreNeverRemovedNorWrittenOver) {
  auto dir = test::temporary_dir();
  BakeFixture f = default_bake();
  BakeOptions options;
  options.range = *parse_frame_range("1:2", f.animation);
  options.frame = *export_frame(f.scene, "", "");
  for (const char* name : {"frame_0500.obj", "frame_12345.obj"})
    ASSERT_TRUE(write_file_atomically(dir / name, "the user's").ok());
  auto refused = bake(f.mesh, f.animation, f.deform, dir, options);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("holds files no bake wrote (frame_0500.obj, frame_12345.obj)"),
            std::string::npos)
      << refused.error().message;
  EXPECT_NE(refused.error().message.find("--force"), std::string::npos);
  options.force = true;
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  for (const char* name : {"frame_0500.obj", "frame_12345.obj"}) EXPECT_EQ(*read_file(dir / name), "the user's");
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_0001.obj"));
  // A re-bake of other frames removes only its own earlier frames.
  options.range = *parse_frame_range("5:5", f.animation);
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "frame_0001.obj"));
  for (const char* name : {"frame_0500.obj", "frame_12345.obj"}) EXPECT_EQ(*read_file(dir / name), "the user's");

  // A PC2 bake where the user keeps a PLY frame, a take.pc2 and a take report of their own.
  auto other = test::temporary_dir() / "pc2";
  std::filesystem::create_directories(other);
  for (const char* name : {"frame_0001.ply", "take.pc2", "take_report.json"})
    ASSERT_TRUE(write_file_atomically(other / name, "the user's").ok());
  options.format = BakeFormat::pc2;
  options.force = false;
  EXPECT_FALSE(bake(f.mesh, f.animation, f.deform, other, options).ok());
  options.force = true;
  options.extra_files = {{"take_report.json", "{}"}};
  auto clash = bake(f.mesh, f.animation, f.deform, other, options);
  ASSERT_FALSE(clash.ok());
  EXPECT_NE(clash.error().message.find("would write over files no bake wrote (take.pc2, take_report.json)"),
            std::string::npos)
      << clash.error().message;
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(other)) files.insert(entry.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"frame_0001.ply", "take.pc2", "take_report.json"}));
  for (const auto& name : files) EXPECT_EQ(*read_file(other / name), "the user's");
}

// A re-bake that dies part way leaves the previous bake complete and as it was; the next bake clears what
// the dead one left.
TEST(Bake, ABakeThatDiesLeavesThePreviousOneComplete) {
  auto dir = test::temporary_dir();
  BakeFixture f = default_bake();
  BakeOptions options;
  options.range = *parse_frame_range("1:4", f.animation);
  options.frame = *export_frame(f.scene, "", "");
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  const std::string first_frame = *read_file(dir / "frame_0001.obj");
  const std::string first_manifest = *read_file(dir / "bake.json");
  // The same frames again, by a deformer that fails at the third.
  int calls = 0;
  FrameDeform failing = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    if (++calls == 3) throw std::runtime_error("killed");
    f.deform(markers);
    for (auto& p : f.out) p.z += 1.0;
    return f.out;
  };
  EXPECT_THROW((void)bake(f.mesh, f.animation, failing, dir, options), std::runtime_error);
  EXPECT_EQ(*read_file(dir / "bake.json"), first_manifest);
  EXPECT_EQ(*read_file(dir / "frame_0001.obj"), first_frame);
  for (int k = 1; k <= 4; ++k) EXPECT_TRUE(std::filesystem::exists(dir / fmt::format("frame_{:04d}.obj", k)));
  // The next bake completes, and nothing of the dead one stays.
  calls = 0;
  ASSERT_TRUE(bake(f.mesh, f.animation, failing = f.deform, dir, options).ok());
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files.insert(entry.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"bake.json", "frame_0001.obj", "frame_0002.obj", "frame_0003.obj",
                                          "frame_0004.obj"}));
  EXPECT_EQ(nlohmann::json::parse(*read_file(dir / "bake.json"))["complete"], true);
}

TEST(Bake, BinaryPlyFramesKeepPolygons) {
  auto dir = test::temporary_dir();
  BakeFixture f = default_bake();
  BakeOptions options;
  options.format = BakeFormat::ply;
  options.binary = true;
  options.range = *parse_frame_range("7:7", f.animation);
  options.frame = *export_frame(f.scene, "", "");
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  auto bytes = read_file(dir / "frame_0007.ply");
  ASSERT_TRUE(bytes.ok());
  EXPECT_NE(bytes->find("format binary_little_endian 1.0"), std::string::npos);
  auto frame = load_mesh(dir / "frame_0007.ply");
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  EXPECT_EQ(frame->polygon_count, f.mesh.polygon_count);
  EXPECT_EQ(frame->triangles, f.mesh.triangles);
  auto expected = f.expected(6);
  for (size_t v = 0; v < expected.size(); ++v)
    ASSERT_NEAR(glm::length(frame->positions[v] - expected[v]), 0.0, 1e-5 * f.mesh.bounding_diagonal()) << v;
}

// --up z --units m: a Y-up centimetre scene written Z-up in metres is rotated (y → z, z → -y) and scaled.
TEST(Bake, ExportAxesAndUnits) {
  auto dir = test::temporary_dir();
  BakeFixture f = default_bake();
  auto frame = export_frame(f.scene, "z", "m");
  ASSERT_TRUE(frame.ok());
  const glm::dvec3 p(1.0, 2.0, 3.0);
  EXPECT_NEAR(glm::length(frame->apply(p) - glm::dvec3(0.01, -0.03, 0.02)), 0.0, 1e-15);
  EXPECT_FALSE(export_frame(f.scene, "w", "").ok());
  EXPECT_FALSE(export_frame(f.scene, "", "furlong").ok());
  BakeOptions options;
  options.format = BakeFormat::obj;
  options.range = *parse_frame_range("2:2", f.animation);
  options.frame = *frame;
  ASSERT_TRUE(bake(f.mesh, f.animation, f.deform, dir, options).ok());
  auto written = load_mesh(dir / "frame_0002.obj");
  ASSERT_TRUE(written.ok());
  auto expected = f.expected(1);
  for (size_t v = 0; v < expected.size(); v += 31)
    EXPECT_NEAR(glm::length(written->positions[v] - frame->apply(expected[v])), 0.0, 1e-7) << v;
  auto manifest = nlohmann::json::parse(*read_file(dir / "bake.json"));
  EXPECT_EQ(manifest["axes"], nlohmann::json({{"up", "z"}, {"forward", "-y"}}));
  EXPECT_EQ(manifest["units"], "m");
}

// The shipped Z-up scene plays the default take's frames exactly.
TEST(Animation, ShippedZUpSceneMatchesTheDefault) {
  auto zup = load_scene(test::source_dir() / "scenes/default_zup.json");
  ASSERT_TRUE(zup.ok()) << zup.error().message;
  EXPECT_EQ(zup->animation_options.axes, (Axes{{0, 0, 1}, {0, -1, 0}}));
  auto played = load_scene_animation(*zup);
  auto original = load_scene_animation(*load_scene(test::source_dir() / "scenes/default.json"));
  ASSERT_TRUE(played.ok() && original.ok());
  ASSERT_EQ(played->frame_count(), original->frame_count());
  for (size_t f = 0; f < original->take.frames.size(); f += 13)
    EXPECT_LT(test::largest_difference(played->take.frames[f], original->take.frames[f]), 1e-12) << f;
}

// A Z-up take of a Y-up head: rotated into the head's axes when the scene says so; otherwise a warning
// names the convention that fits.
TEST(Animation, TakeAxesConvertedOrWarned) {
  auto dir = test::temporary_dir();
  Scene scene = default_scene_in(dir);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok());
  const Axes z_up{{0, 0, 1}, {0, -1, 0}};
  const glm::dmat3 to_z = axes_rotation(scene.axes, z_up);
  MarkerTake turned = *take;
  for (auto& frame : turned.frames)
    for (auto& p : frame) p = to_z * p;
  ASSERT_TRUE(save_trc(dir / "z_up.trc", turned).ok());
  scene.animation = "z_up.trc";
  auto original = load_scene_animation(*load_scene(test::source_dir() / "scenes/default.json"));
  ASSERT_TRUE(original.ok());
  const auto& rest_markers = original->take.frames[0];  // stands for the markers placed on the mesh
  auto warned = load_scene_animation(scene, rest_markers);
  ASSERT_TRUE(warned.ok()) << warned.error().message;
  ASSERT_EQ(warned->warnings.size(), 1u);
  EXPECT_NE(warned->warnings[0].find("turned 90°"), std::string::npos) << warned->warnings[0];
  EXPECT_NE(warned->warnings[0].find(R"("axes": {"up": "z", "forward": "-y"})"), std::string::npos)
      << warned->warnings[0];
  scene.animation_options.axes = z_up;
  auto converted = load_scene_animation(scene, rest_markers);
  ASSERT_TRUE(converted.ok());
  EXPECT_TRUE(converted->warnings.empty());
  for (size_t m = 0; m < rest_markers.size(); ++m)
    EXPECT_NEAR(glm::length(converted->take.frames[40][m] - original->take.frames[40][m]), 0.0, 1e-9);
  // The scene key round-trips; a bad axis names its place.
  auto reparsed = parse_scene(scene_json(scene), scene.path);
  ASSERT_TRUE(reparsed.ok()) << reparsed.error().message;
  EXPECT_EQ(reparsed->animation_options.axes, z_up);
  std::string text = scene_json(scene);
  ASSERT_NE(text.find(R"("up":"z")"), std::string::npos) << text;
  text.replace(text.find(R"("up":"z")"), 8, R"("up":"q")");
  auto refused = parse_scene(text, scene.path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("'q' is not an axis"), std::string::npos) << refused.error().message;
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

  // The same take as Vicon writes it (labels "Subject:NAME"), written by facewarp: the scene's markers
  // are driven by the prefixed labels, the same frames to float precision.
  MarkerTake vicon = *take;
  vicon.labels.clear();
  for (const auto& name : vicon.names) vicon.labels.push_back("Performer:" + name);
  ASSERT_TRUE(save_c3d(dir / "vicon.c3d", vicon).ok());
  scene.animation = (dir / "vicon.c3d").string();
  auto played = load_scene_animation(*parse_scene(scene_json(scene), scene.path));
  ASSERT_TRUE(played.ok()) << played.error().message;
  EXPECT_EQ(played->performer.label(0), "Performer:" + take->names[0]);
  ASSERT_EQ(played->frame_count(), animation->frame_count());
  for (size_t m = 0; m < 3; ++m)
    EXPECT_NEAR(glm::length(played->take.frames[200][m] - animation->take.frames[200][m]), 0.0, 1e-4);
}

}  // namespace
}  // namespace facewarp
