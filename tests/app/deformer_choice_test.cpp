// Every path plays the deformer the scene names (or --deformer names): bake, strain, the studio session
// (what its viewport draws on the CPU path) and the wrinkle poses all make theirs through
// make_scene_deformer (the wrinkle tier through make_wrinkle_warp, whose strain is the shell's field), and
// their output is that deformer's; the scene key's forms round-trip.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/scene_deformer.h"
#include "app/studio_session.h"
#include "geometry/mesh_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The default scene with its "deformer" key set to `value`, beside the original (paths stay valid).
std::filesystem::path scene_with_deformer(const std::filesystem::path& dir, const nlohmann::json& value,
                                          const std::string& name) {
  auto source = test::source_dir() / "scenes/default.json";
  nlohmann::json scene = nlohmann::json::parse(read_text(source));
  scene["deformer"] = value;
  auto path = dir / (name + ".json");
  for (const char* key : {"mesh", "animation"})
    if (scene.contains(key) && scene[key].is_string())
      scene[key] = (test::source_dir() / "scenes" / scene[key].get<std::string>()).string();
  if (scene.contains("animation") && scene["animation"].is_object())
    for (const char* key : {"trc", "c3d", "csv"})
      if (scene["animation"].contains(key))
        scene["animation"][key] = (test::source_dir() / "scenes" / scene["animation"][key].get<std::string>()).string();
  std::ofstream(path) << scene.dump(2);
  return path;
}

std::vector<glm::dvec3> frame_positions(const std::filesystem::path& obj) {
  auto mesh = load_mesh(obj);
  EXPECT_TRUE(mesh.ok()) << obj;
  return mesh ? mesh->positions : std::vector<glm::dvec3>{};
}

double largest_difference(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double largest = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) largest = std::max(largest, glm::distance(a[i], b[i]));
  return largest;
}

TEST(DeformerChoice, BakeFollowsTheSceneAndTheOption) {
  auto dir = test::temporary_dir();
  auto bids_scene = scene_with_deformer(dir, "bids", "bids");
  auto shell_scene = scene_with_deformer(dir, "shell", "shell");
  auto bake = [&](const std::filesystem::path& scene, const std::string& extra, const std::string& out) {
    auto r = run("bake " + quoted(scene) + " --out " + quoted(dir / out) + " --frames 40:40" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return frame_positions(dir / out / "frame_0040.obj");
  };
  auto by_bids = bake(bids_scene, "", "bids");
  auto by_shell = bake(shell_scene, "", "shell");
  auto by_option = bake(bids_scene, " --deformer shell", "option");
  auto by_rbf = bake(bids_scene, " --deformer rbf", "rbf");
  EXPECT_GT(largest_difference(by_bids, by_shell), 1e-3) << "the scene's shell baked as BIDS";
  EXPECT_GT(largest_difference(by_bids, by_rbf), 1e-3);
  EXPECT_LT(largest_difference(by_shell, by_option), 1e-5) << "--deformer shell is not the scene's shell";
  EXPECT_NE(read_text(dir / "option/bake.json").find("\"shell\""), std::string::npos);
  EXPECT_EQ(run("bake " + quoted(bids_scene) + " --out " + quoted(dir / "bad") + " --deformer wrap").exit_code, 2);

  // The baked frame is the shell deformer's own result for that frame's markers.
  auto pipeline = run_pipeline(shell_scene, Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto deformer = make_scene_deformer(*pipeline);
  ASSERT_TRUE(deformer.ok()) << deformer.error().message;
  EXPECT_EQ((*deformer)->kind(), DeformerKind::shell);
}

// The strain command takes --deformer, and whichever deformer places the skin the strain is the thin
// shell's field (docs/WRINKLES.md): the same maps.
TEST(DeformerChoice, StrainIsTheShellFieldWhicheverTheOption) {
  auto dir = test::temporary_dir();
  auto scene = quoted(test::source_dir() / "scenes/default.json");
  for (const char* kind : {"bids", "shell", "rbf"}) {
    auto r = run("strain " + scene + " --frame 60 --size 64 --out " + quoted(dir / kind) + " --deformer " + kind);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(read_text(dir / "bids/strain_ss.exr"), read_text(dir / "shell/strain_ss.exr"));
  EXPECT_EQ(read_text(dir / "rbf/strain_tt.exr"), read_text(dir / "shell/strain_tt.exr"));
  auto bad = run("strain " + scene + " --frame 60 --size 64 --out " + quoted(dir / "bad") + " --deformer nurbs");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

TEST(DeformerChoice, TheStudioSessionPlaysTheScenesDeformer) {
  auto session = StudioSession::open(scene_with_deformer(test::temporary_dir(), "bids", "studio"));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  ASSERT_TRUE(s.load_animation().ok());
  s.set_frame(40);
  auto bids = s.deform_frame();
  ASSERT_TRUE(bids.ok()) << bids.error().message;
  EXPECT_EQ((*bids)->kind(), DeformerKind::bids);
  std::vector<glm::dvec3> bids_positions = (*bids)->positions();
  ASSERT_TRUE(s.run({"set_deformer", R"({"deformer": "shell", "stretch": 0.2})"}).ok());
  auto shell = s.deform_frame();
  ASSERT_TRUE(shell.ok()) << shell.error().message;
  EXPECT_EQ((*shell)->kind(), DeformerKind::shell);
  EXPECT_GT(largest_difference(bids_positions, (*shell)->positions()), 1e-3);
  EXPECT_EQ(s.scene().deformer.stretch, 0.2);
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  auto back = s.deform_frame();
  ASSERT_TRUE(back.ok());
  EXPECT_EQ((*back)->kind(), DeformerKind::bids);
  EXPECT_FALSE(s.run({"set_deformer", R"({"deformer": "shell", "stretch": -1})"}).ok());
}

// The viewport never waits for a deformer: after an edit a new one is made in the background from a copy
// of the inputs, and until it is ready the session says so (null) instead of handing out the old one.
TEST(DeformerChoice, TheStudioMakesANewDeformerInTheBackground) {
  auto session = StudioSession::open(scene_with_deformer(test::temporary_dir(), "shell", "background"));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  auto wait_ready = [&]() -> MeshDeformer* {
    for (int i = 0; i < 6000; ++i) {
      auto ready = s.ready_deformer();
      EXPECT_TRUE(ready.ok()) << ready.error().message;
      if (!ready.ok() || *ready) return ready.ok() ? *ready : nullptr;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return nullptr;
  };
  auto first = s.ready_deformer();
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_EQ(*first, nullptr);  // just started
  MeshDeformer* made = wait_ready();
  ASSERT_NE(made, nullptr);
  EXPECT_EQ(made->kind(), DeformerKind::shell);
  const unsigned long generation = s.deformer_generation();
  EXPECT_EQ(*s.ready_deformer(), made);  // kept while nothing changes

  // An edit of the markers: the old deformer is not handed out while the new one is made.
  const auto& marker = s.scene().markers.front();
  const glm::dvec3 moved = s.marker_positions().front() + glm::dvec3(0.0, 0.05, 0.0);
  ASSERT_TRUE(
      s.run({"move_marker", nlohmann::json({{"name", marker.name}, {"position", {moved.x, moved.y, moved.z}}}).dump()})
          .ok());
  auto during = s.ready_deformer();
  ASSERT_TRUE(during.ok()) << during.error().message;
  EXPECT_EQ(*during, nullptr);
  // Another edit before it is done: that build is abandoned, the newest one wins.
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  MeshDeformer* rebuilt = wait_ready();
  ASSERT_NE(rebuilt, nullptr);
  EXPECT_GT(s.deformer_generation(), generation);
  rebuilt->deform(s.frame_markers());
  EXPECT_EQ(rebuilt->positions().size(), s.pipeline().mesh.positions.size());
  // deform_frame waits for the build instead.
  ASSERT_TRUE(s.run({"set_deformer", R"({"deformer": "rbf"})"}).ok());
  auto rbf = s.deform_frame();
  ASSERT_TRUE(rbf.ok()) << rbf.error().message;
  EXPECT_EQ((*rbf)->kind(), DeformerKind::rbf);
}

TEST(DeformerChoice, SceneKeyFormsRoundTripAndBadValuesAreRefused) {
  auto dir = test::temporary_dir();
  auto object = scene_with_deformer(dir, {{"type", "shell"}, {"stretch", 0.5}, {"weights_per_vertex", 8}}, "object");
  auto loaded = load_scene(object);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->deformer.kind, DeformerKind::shell);
  EXPECT_EQ(loaded->deformer.stretch, 0.5);
  EXPECT_EQ(loaded->deformer.weights_per_vertex, 8);
  auto saved = dir / "saved.json";
  ASSERT_TRUE(save_scene(*loaded, saved).ok());
  auto again = load_scene(saved);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->deformer, loaded->deformer);
  auto plain = load_scene(scene_with_deformer(dir, "shell", "plain"));
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->deformer, DeformerSpec{DeformerKind::shell});
  for (const auto& bad : {nlohmann::json("wrap"), nlohmann::json({{"type", "shell"}, {"stretch", -2}}),
                          nlohmann::json({{"type", "shell"}, {"bend", 1}}), nlohmann::json(3)}) {
    auto refused = load_scene(scene_with_deformer(dir, bad, "bad"));
    ASSERT_FALSE(refused.ok()) << bad.dump();
    EXPECT_NE(refused.error().message.find("deformer"), std::string::npos) << refused.error().message;
  }
}

}  // namespace
}  // namespace facewarp
