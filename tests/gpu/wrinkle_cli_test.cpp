// The wrinkle model in the commands: a scene's "wrinkles" key and `render --wrinkles`, the compression
// shading, bad models rejected with the file named; `wrinkles compare` on held-out ICT expressions.
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/scene_test_support.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

// A model of random coefficients in the default head's UV space, saved as `wrinkles fit` saves one.
void save_random_model(const std::filesystem::path& dir, int size, const WrinkleDegrees& degrees) {
  WrinkleModel model;
  model.width = model.height = size;
  model.degrees = degrees;
  std::mt19937 random(11);
  std::uniform_real_distribution<float> coefficient(-4.0f, 4.0f);
  model.coefficients.resize(static_cast<size_t>(size) * size * 2 * degrees.terms());
  for (float& c : model.coefficients) c = coefficient(random);
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(save_wrinkle_model(dir, model, nlohmann::json::object()).ok());
}

TEST(WrinkleModelFiles, LoadReadsWhatSaveWrote) {
  auto dir = test::temporary_dir();
  save_random_model(dir / "model", 8, {2, 1, 2});
  auto loaded = load_wrinkle_model(dir / "model");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  auto again = load_wrinkle_model(dir / "model/wrinkle_model.json");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(loaded->degrees, (WrinkleDegrees{2, 1, 2}));
  EXPECT_EQ(loaded->coefficients, again->coefficients);
  std::mt19937 random(11);
  std::uniform_real_distribution<float> coefficient(-4.0f, 4.0f);
  for (float c : loaded->coefficients) ASSERT_EQ(c, coefficient(random));

  std::filesystem::remove(dir / "model/coefficients_1.exr");
  auto missing = load_wrinkle_model(dir / "model");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("coefficients_1.exr"), std::string::npos) << missing.error().message;
  ASSERT_TRUE(write_file_atomically(dir / "model/wrinkle_model.json", "{\"format\": \"something else\"}").ok());
  auto wrong = load_wrinkle_model(dir / "model");
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("wrinkle_model.json: not a wrinkle model"), std::string::npos)
      << wrong.error().message;
}

double mean_difference(const std::filesystem::path& a, const std::filesystem::path& b) {
  cv::Mat x = cv::imread(a.string()), y = cv::imread(b.string());
  EXPECT_FALSE(x.empty());
  EXPECT_FALSE(y.empty());
  if (x.empty() || y.empty()) return 0.0;
  cv::Mat difference;
  cv::absdiff(x, y, difference);
  return cv::mean(difference)[0] + cv::mean(difference)[1] + cv::mean(difference)[2];
}

TEST(WrinkleCommands, RenderEvaluatesTheScenesModelUnlessSwitchedOff) {
  auto dir = test::temporary_dir();
  save_random_model(dir / "model", 64, {1, 1, 1});
  Scene scene = test::default_scene_in(dir);
  scene.animation = (test::source_dir() / "scenes" / scene.animation).string();
  scene.wrinkle_model = "model";
  ASSERT_TRUE(save_scene(scene, dir / "scene.json").ok());
  const std::string path = quoted(dir / "scene.json");
  for (const char* choice : {"on", "off"}) {
    auto r = run("render " + path + " --frames 50:50 --size 160x160 --wrinkles " + choice + " --out " +
                 quoted(dir / choice));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  auto plain = run("render " + path + " --frames 50:50 --size 160x160 --out " + quoted(dir / "default"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  // On by default; off renders differently where the smile compresses the skin.
  EXPECT_EQ(mean_difference(dir / "on/frame_0050.png", dir / "default/frame_0050.png"), 0.0);
  EXPECT_GT(mean_difference(dir / "on/frame_0050.png", dir / "off/frame_0050.png"), 0.3);
  // The shipped scene has no model: --wrinkles MODEL brings one, --wrinkles on says there is none.
  const std::string shipped = quoted(test::source_dir() / "scenes/default.json");
  auto given = run("render " + shipped + " --frames 50:50 --size 160x160 --wrinkles " + quoted(dir / "model") +
                   " --out " + quoted(dir / "given"));
  ASSERT_EQ(given.exit_code, 0) << given.output;
  EXPECT_EQ(mean_difference(dir / "on/frame_0050.png", dir / "given/frame_0050.png"), 0.0);
  auto none = run("render " + shipped + " --frames 50:50 --wrinkles on --out " + quoted(dir / "none"));
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.output.find("names no wrinkle model"), std::string::npos) << none.output;
  auto compression = run("render " + shipped + " --frames 50:50 --size 160x160 --shading compression --out " +
                         quoted(dir / "compression"));
  ASSERT_EQ(compression.exit_code, 0) << compression.output;
  // Yellow to red (compression of 0.1 or more) in the smile's cheeks.
  cv::Mat smile = cv::imread((dir / "compression/frame_0050.png").string());
  cv::Mat warm;
  cv::inRange(smile, cv::Scalar(0, 0, 180), cv::Scalar(120, 255, 255), warm);
  EXPECT_GT(cv::countNonZero(warm), 20);

  // A model fitted in the projection's UVs does not fit a mesh with UVs of its own.
  auto json = nlohmann::json::parse(*read_file(dir / "model/wrinkle_model.json"));
  json["fit"] = {{"uvs", "projection"}};
  ASSERT_TRUE(write_file_atomically(dir / "model/wrinkle_model.json", json.dump()).ok());
  auto other = run("render " + path + " --frames 50:50 --out " + quoted(dir / "other"));
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.output.find("fitted in the projection's UVs, but the mesh of scene.json has UVs of its own"),
            std::string::npos)
      << other.output;
  json["fit"] = {{"uvs", "mesh"}};
  ASSERT_TRUE(write_file_atomically(dir / "model/wrinkle_model.json", json.dump()).ok());

  std::filesystem::remove(dir / "model/coefficients_0.exr");
  auto broken = run("render " + path + " --frames 50:50 --out " + quoted(dir / "broken"));
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_NE(broken.output.find("scene.json: wrinkles:"), std::string::npos) << broken.output;
  EXPECT_NE(broken.output.find("coefficients_0.exr"), std::string::npos) << broken.output;
}

TEST(WrinkleCommands, CompareOnHeldOutIctExpressions) {
  FACEWARP_REQUIRE_DATA("ict/expressions/browInnerUp_L.obj.gz");
  auto dir = test::temporary_dir();
  test::link_ict_expressions(dir, {"browInnerUp_L", "browDown_L", "eyeSquint_L", "cheekSquint_L", "cheekRaiser_L",
                                   "mouthSmile_L", "noseSneer_L", "mouthFrown_L"});
  // The expressions judged are the ICT scene's examples: the wrinkle model is fitted to the deformer alone.
  const auto scene = quoted(test::ict_scene_without_examples(dir));
  auto poses = run("wrinkles poses " + scene + " --expressions " + quoted(dir / "expressions") + " --out " +
                   quoted(dir / "poses") + " --size 128");
  ASSERT_EQ(poses.exit_code, 0) << poses.output;
  auto fit = run("wrinkles fit " + scene + " --poses " + quoted(dir / "poses/poses.json") + " --out " +
                 quoted(dir / "model") + " --hold-out cheekSquint_L,noseSneer_L --degrees 1,1,1");
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  auto compare = run("wrinkles compare " + scene + " --model " + quoted(dir / "model") + " --expressions " +
                     quoted(dir / "expressions") + " --out " + quoted(dir / "compare") + " --size 200x200");
  ASSERT_EQ(compare.exit_code, 0) << compare.output;
  for (const char* name : {"render_cheekSquint_L.png", "render_noseSneer_L.png", "render_evaluation.md"})
    EXPECT_TRUE(std::filesystem::exists(dir / "compare" / name)) << name;
  auto text = read_file(dir / "compare/render_evaluation.json");
  ASSERT_TRUE(text.ok());
  auto evaluation = nlohmann::json::parse(*text);
  EXPECT_EQ(evaluation["format"], "facewarp-render-evaluation");
  EXPECT_EQ(evaluation["version"], 1);
  const auto& scores = evaluation["poses"];
  ASSERT_EQ(scores.size(), 2u);
  for (const auto& score : scores) {
    EXPECT_GT(score["pixels"].get<int>(), 5000) << score.dump();
    double warp = score["warp_degrees"], wrinkles = score["wrinkles_degrees"];
    EXPECT_GT(warp, 0.1) << score.dump();
    // Expressions the model never saw: it must not make the rendered normals worse.
    EXPECT_LT(wrinkles, warp * 1.02) << score.dump();
  }
  // The shipped scene that names the model `wrinkles fit` writes to out/wrinkles, here pointed at this
  // test's model: the renderer evaluates it.
  auto shipped = load_scene(test::source_dir() / "scenes/ict_wrinkles.json");
  ASSERT_TRUE(shipped.ok()) << shipped.error().message;
  EXPECT_EQ(shipped->wrinkle_model, "../out/wrinkles");
  Scene copy = *shipped;
  copy.mesh = shipped->resolve(shipped->mesh).string();
  copy.wrinkle_model = (dir / "model").string();
  ASSERT_TRUE(save_scene(copy, dir / "ict_wrinkles.json").ok());
  auto rendered = run("render " + quoted(dir / "ict_wrinkles.json") + " --size 96x96 --wrinkles on --out " +
                      quoted(dir / "rendered"));
  EXPECT_EQ(rendered.exit_code, 0) << rendered.output;

  auto bad = run("wrinkles compare " + scene + " --model " + quoted(dir / "model") + " --expressions " +
                 quoted(dir / "expressions") + " --out " + quoted(dir / "bad") + " --poses jawOpen");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("no expression mesh 'jawOpen'"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace facewarp
