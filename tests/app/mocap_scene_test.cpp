// The scene's animation with its clean-up: the animation keys parse, round-trip and report bad input
// with file and line; a name map and a CSV take drive the scene exactly as the original TRC does; on the
// default scene, a take made of the model's own markers under a known head motion comes back, stabilised
// and retargeted, exactly as the expression without the head motion; the default take exported as Motive
// would export it drives the default scene as the original does.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "geometry/mocap_csv.h"
#include "motive_export.h"
#include "scene_test_support.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::default_scene_in;
using test::error_of;
using test::replace;

const char* scene_text = R"({ "format": "facewarp-scene", "version": 1, "mesh": "head.obj",
  "markers": [ {"name": "chin", "vertex": 1}, {"name": "brow_L", "vertex": 2}, {"name": "brow_R", "vertex": 3} ],
  "animation": {"csv": "take.csv",
                "names": {"Chin": "chin", "LBrow": "brow_L"},
                "gaps": {"max_spline_gap": 6, "rigid_neighbours": 5},
                "stabilise": {"markers": ["a", "b", "c"], "reference_frame": 12},
                "retarget": {"neutral_frame": 3, "kernel": "linear", "regularization": 0.5}} }
)";

TEST(AnimationScene, KeysParseAndRoundTrip) {
  auto scene = parse_scene(scene_text, "/shots/scene.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->animation, "take.csv");
  EXPECT_EQ(scene->animation_format, "csv");
  const AnimationSpec& spec = scene->animation_options;
  EXPECT_EQ(spec.names, (std::vector<std::array<std::string, 2>>{{"Chin", "chin"}, {"LBrow", "brow_L"}}));
  EXPECT_EQ(spec.max_spline_gap, 6);
  EXPECT_EQ(spec.rigid_neighbours, 5);
  ASSERT_TRUE(spec.stabilise.has_value());
  EXPECT_EQ(spec.stabilise->markers, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(spec.stabilise->reference_frame, 12);
  ASSERT_TRUE(spec.retarget.has_value());
  EXPECT_EQ(spec.retarget->neutral_frame, 3);
  EXPECT_EQ(spec.retarget->kernel, RbfOptions::Kernel::linear);
  EXPECT_EQ(spec.retarget->regularization, 0.5);

  auto again = parse_scene(scene_json(*scene), "/shots/scene.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(scene_json(*again), scene_json(*scene));
  EXPECT_EQ(again->animation_options.names, spec.names);
  EXPECT_EQ(again->animation_options.stabilise->reference_frame, 12);
  EXPECT_EQ(again->animation_options.retarget->kernel, RbfOptions::Kernel::linear);

  // true switches a step on with its defaults; false or absence leaves it off.
  auto defaults =
      parse_scene(replace(replace(scene_text, R"({"markers": ["a", "b", "c"], "reference_frame": 12})", "true"),
                          R"({"neutral_frame": 3, "kernel": "linear", "regularization": 0.5})", "false"),
                  "scene.json");
  ASSERT_TRUE(defaults.ok()) << defaults.error().message;
  ASSERT_TRUE(defaults->animation_options.stabilise.has_value());
  EXPECT_TRUE(defaults->animation_options.stabilise->markers.empty());
  EXPECT_FALSE(defaults->animation_options.stabilise->reference_frame.has_value());
  EXPECT_FALSE(defaults->animation_options.retarget.has_value());
}

TEST(AnimationScene, BadKeysNameFileLineAndKey) {
  struct Case {
    std::string from, to, expected;
  };
  const std::vector<Case> cases = {
      {R"("csv": "take.csv",)", R"("csv": "take.csv", "trc": "t.trc",)", "scene.json:3: animation names one take"},
      {R"("csv": "take.csv",)", R"("fbx": "take.fbx",)", "scene.json:3: animation: unknown key 'fbx'"},
      {R"("LBrow": "brow_L")", R"("LBrow": "brow_M")",
       "scene.json:4: take marker 'LBrow' is mapped to 'brow_M', which is not a scene marker (animation/names/LBrow)"},
      {R"("LBrow": "brow_L")", R"("LBrow": "chin")",
       "take markers 'Chin' and 'LBrow' are both mapped to scene marker 'chin'"},
      {R"("LBrow": "brow_L")", R"("LBrow": 3)", "scene.json:4: expected a string, found number"},
      {R"("max_spline_gap": 6)", R"("max_spline_gap": -2)", "scene.json:5: max_spline_gap must be 0 to 100000"},
      {R"("rigid_neighbours": 5)", R"("rigid_neighbours": 2)", "scene.json:5: rigid_neighbours must be 3 to 1000"},
      {R"("rigid_neighbours": 5)", R"("rigid_neigbours": 5)",
       "scene.json:5: animation/gaps: unknown key 'rigid_neigbours'"},
      {R"(["a", "b", "c"])", R"(["a", "b"])", "scene.json:6: head stabilisation needs at least 3 stable markers"},
      {R"(["a", "b", "c"])", R"(["a", "b", "a"])", "scene.json:6: stable marker 'a' is listed twice"},
      {R"("reference_frame": 12)", R"("reference_frame": 1.5)", "scene.json:6: expected an integer, found number"},
      {R"("kernel": "linear")", R"("kernel": "gaussian")",
       "scene.json:7: unknown value 'gaussian' (expected one of cubic, linear)"},
      {R"("regularization": 0.5)", R"("regularization": -1)", "scene.json:7: regularization must be a number ≥ 0"},
      {R"("retarget": {)", R"("retarget": {"neutral": 1, )", "scene.json:7: animation/retarget: unknown key 'neutral'"},
  };
  for (const auto& c : cases) {
    std::string message = error_of(replace(scene_text, c.from, c.to));
    EXPECT_NE(message.find(c.expected), std::string::npos) << "got: " << message << "\nexpected: " << c.expected;
  }
}

TEST(AnimationScene, NameMapAndCsvTakeDriveTheSceneAsTheOriginalDoes) {
  auto dir = test::temporary_dir();
  Scene scene = default_scene_in(dir);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok());
  scene.animation = (test::source_dir() / "scenes/default_take.trc").string();
  auto original = load_scene_animation(scene);
  ASSERT_TRUE(original.ok()) << original.error().message;

  // The performer's names differ; the map gives them back. A take marker that the map leaves out and
  // whose own name the map gives to another marker drives nothing.
  MarkerTake renamed = *take;
  for (auto& name : renamed.names) name = "P_" + name;
  renamed.names.push_back("forehead_top");  // a stray marker with a scene marker's name
  for (auto& frame : renamed.frames) frame.push_back(glm::dvec3(99.0));
  ASSERT_TRUE(save_csv_take(dir / "renamed.csv", renamed).ok());
  scene.animation = "renamed.csv";
  scene.animation_format = "csv";
  for (const auto& name : take->names) scene.animation_options.names.push_back({"P_" + name, name});
  auto mapped = load_scene_animation(scene);
  ASSERT_TRUE(mapped.ok()) << mapped.error().message;
  EXPECT_EQ(mapped->unused, (std::vector<std::string>{"forehead_top"}));
  ASSERT_EQ(mapped->frame_count(), original->frame_count());
  for (int f = 0; f < mapped->frame_count(); ++f) EXPECT_EQ(mapped->take.frames[f], original->take.frames[f]) << f;

  scene.animation_options.names.push_back({"P_typo", "chin"});
  auto typo = load_scene_animation(scene);
  ASSERT_FALSE(typo.ok());
  EXPECT_NE(typo.error().message.find("renamed.csv: the scene's name map names take marker 'P_typo'"),
            std::string::npos)
      << typo.error().message;
}

// The default take as a Motive export (subject prefixes, a rigid body, its expected markers, an unlabelled
// marker): the scene's .csv animation reads it and plays the same frames as the TRC.
TEST(AnimationScene, MotiveExportOfTheDefaultTakeDrivesTheDefaultScene) {
  auto dir = test::temporary_dir();
  Scene scene = default_scene_in(dir);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok()) << take.error().message;
  scene.animation = (test::source_dir() / "scenes/default_take.trc").string();
  scene.animation_format = "trc";
  auto original = load_scene_animation(scene);
  ASSERT_TRUE(original.ok()) << original.error().message;

  std::ofstream(dir / "motive.csv", std::ios::binary) << test::motive_csv(*take, {.prefix = "Performer:"});
  scene.animation = "motive.csv";
  scene.animation_format = take_format(scene.animation);
  ASSERT_EQ(scene.animation_format, "csv");
  auto played = load_scene_animation(scene);
  ASSERT_TRUE(played.ok()) << played.error().message;
  EXPECT_TRUE(played->unused.empty());
  EXPECT_EQ(played->performer.names, take->names);
  EXPECT_EQ(played->performer.label(0), "Performer:" + take->names[0]);
  EXPECT_EQ(played->performer.warnings.size(), 2u);
  ASSERT_EQ(played->frame_count(), original->frame_count());
  EXPECT_EQ(played->take.first_frame, original->take.first_frame);
  for (int f = 0; f < played->frame_count(); ++f) EXPECT_EQ(played->take.frames[f], original->take.frames[f]) << f;
}

// A rotation about a tilted axis and a drift: the performer nods and moves.
RigidTransform head_pose(int f) {
  glm::dmat4 rotation = glm::rotate(glm::dmat4(1.0), 0.3 * std::sin(0.1 * f), glm::normalize(glm::dvec3(1, 0.3, 0.1)));
  return {glm::dmat3(rotation), glm::dvec3(0.4 * f, 2 * std::sin(0.05 * f), -0.1 * f)};
}

TEST(AnimationScene, StabilisedRetargetOfTheModelsOwnMarkersIsTheExpression) {
  auto dir = test::temporary_dir();
  Scene scene = default_scene_in(dir);
  auto pipeline_scene = dir / "scene.json";
  ASSERT_TRUE(save_scene(scene, pipeline_scene).ok());
  auto pipeline = run_pipeline(pipeline_scene, Stage::topology);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const auto& rest = pipeline->topology.markers.positions;

  // The expression: the jaw and lips drop, the brows rise, the forehead and nose bridge stay.
  const int frame_count = 40;
  std::vector<std::vector<glm::dvec3>> expression;
  MarkerTake take;
  take.names = pipeline->topology.markers.names;
  take.rate = 30;
  take.units = "mm";  // the scene is in cm: the take's values are ten times larger
  take.first_frame = 101;
  for (int f = 0; f < frame_count; ++f) {
    std::vector<glm::dvec3> face = rest;
    for (size_t m = 0; m < face.size(); ++m) {
      const std::string& name = take.names[m];
      if (name.find("lip") != std::string::npos || name.find("chin") != std::string::npos ||
          name.find("jaw") != std::string::npos)
        face[m].y -= 0.03 * f;
      if (name.find("brow") != std::string::npos) face[m].y += 0.01 * f;
    }
    expression.push_back(face);
    std::vector<glm::dvec3> captured;
    for (const auto& p : face) captured.push_back(10.0 * head_pose(f).apply(p));
    take.frames.push_back(captured);
  }
  ASSERT_TRUE(save_trc(dir / "performance.trc", take).ok());
  scene.animation = "performance.trc";
  scene.animation_options.stabilise.emplace();  // stable markers by name, reference frame = the first
  scene.animation_options.retarget.emplace();   // neutral frame = the first
  auto animation = load_scene_animation(scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  ASSERT_TRUE(animation->head_motion.has_value());
  std::vector<std::string> stable;
  for (int m : animation->head_motion->stable_markers) stable.push_back(take.names[m]);
  for (const auto& name : stable)
    EXPECT_TRUE(name.find("forehead") != std::string::npos || name.find("temple") != std::string::npos ||
                name == "nose_bridge")
        << name;
  EXPECT_GE(stable.size(), 10u);
  EXPECT_LT(animation->head_motion->max_stable_residual, 1e-9);
  double angle = 0.0;
  for (int f = 0; f < frame_count; ++f) angle = std::max(angle, rotation_degrees(head_pose(f)));
  EXPECT_NEAR(animation->head_motion->max_rotation_degrees, angle, 1e-8);

  ASSERT_TRUE(animation->retarget.has_value());
  EXPECT_LT(animation->retarget->neutral_max_distance, 1e-9);
  double worst = 0.0;
  for (int f = 0; f < frame_count; ++f)
    for (size_t m = 0; m < rest.size(); ++m)
      worst = std::max(worst, glm::distance(animation->take.frames[f][m], expression[f][m]));
  EXPECT_LT(worst, 1e-9);

  auto lines = describe_clean_up(*animation);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[0].find("head motion removed"), std::string::npos);
  EXPECT_NE(lines[1].find("retargeted 82 take markers onto the model (0 more scene markers follow them)"),
            std::string::npos)
      << lines[1];
  auto report = animation_report_json(*animation, scene);
  EXPECT_NE(report.find("\"per_frame\""), std::string::npos);

  // A neutral frame outside the take is named with the take's frame numbers.
  scene.animation_options.retarget->neutral_frame = 7;
  auto outside = load_scene_animation(scene);
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().message.find("retarget.neutral_frame 7 is outside the take's frames 101-140"),
            std::string::npos)
      << outside.error().message;
}

}  // namespace
}  // namespace facewarp
