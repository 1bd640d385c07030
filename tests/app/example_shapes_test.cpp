// The scene's example shapes ("examples") on the default head with sculpted shapes: read and checked,
// every deformer corrected by them (an example's own markers give the example back; markers no example
// explains leave the deformer's result), the weights per frame in the bake's CSV and take report, and the
// bad inputs named.
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/pipeline.h"
#include "app/scene_deformer.h"
#include "app/scene_examples.h"
#include "example_support.h"
#include "geometry/file_io.h"
#include "geometry/trc.h"
#include "scene_test_support.h"

namespace facewarp {
namespace {

// test::write_example_scene's scene with the ridge and the gate set (by default: exact at the examples).
test::ExampleScene example_scene(const std::filesystem::path& dir, int count, std::optional<double> ridge = 0.0,
                                 std::optional<std::array<double, 2>> gate = std::array<double, 2>{0.5, 0.9}) {
  test::ExampleScene made = test::write_example_scene(dir, count);
  Scene scene = *load_scene(made.path);
  scene.examples.ridge = ridge;
  scene.examples.gate = gate;
  EXPECT_TRUE(save_scene(scene, made.path).ok());
  return made;
}

std::vector<glm::dvec3> markers_on(const ScenePipeline& pipeline, const Mesh& shape) {
  std::vector<glm::dvec3> markers;
  for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(shape, p));
  return markers;
}

TEST(ExampleShapesScene, EveryDeformerGivesAnExampleBackFromItsMarkers) {
  auto dir = test::temporary_dir();
  test::ExampleScene made = example_scene(dir, 4);
  auto pipeline = run_pipeline(made.path, Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  ASSERT_TRUE(pipeline->examples);
  EXPECT_EQ(pipeline->examples->names, (std::vector<std::string>{"sculpt_0", "sculpt_1", "sculpt_2", "sculpt_3"}));
  EXPECT_TRUE(pipeline->scene.deformer.examples);
  const double size = pipeline->mesh.bounding_diagonal();
  for (DeformerKind kind : {DeformerKind::shell, DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    DeformerSpec spec{kind};
    spec.examples = true;
    auto deformer = make_scene_deformer(*pipeline, spec, 2);
    ASSERT_TRUE(deformer.ok()) << deformer.error().message;
    ASSERT_NE(example_shapes(**deformer), nullptr);
    spec.examples = false;
    auto alone = make_scene_deformer(*pipeline, spec, 2);
    ASSERT_TRUE(alone.ok());
    EXPECT_EQ(example_shapes(**alone), nullptr);
    for (const Mesh& shape : made.shapes) {
      const auto markers = markers_on(*pipeline, shape);
      (*deformer)->deform(markers);
      (*alone)->deform(markers);
      EXPECT_EQ(example_frame(**deformer)->gate, 1.0);
      // The deformer alone misses the sculpt's ripple; with the examples it is the sculpt (float basis).
      EXPECT_GT(test::largest_difference((*alone)->positions(), shape.positions), 1e-3 * size);
      EXPECT_LT(test::largest_difference((*deformer)->positions(), shape.positions), 1e-6 * size);
    }
  }
}

TEST(ExampleShapesScene, MarkersNoExampleExplainsLeaveTheDeformerAlone) {
  auto dir = test::temporary_dir();
  test::ExampleScene made = example_scene(dir, 4, std::nullopt, std::nullopt);  // λ and gate by leave-one-out
  auto pipeline = run_pipeline(made.path, Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto deformer = make_scene_deformer(*pipeline, 2);
  ASSERT_TRUE(deformer.ok()) << deformer.error().message;
  const ExampleShapeReport& report = example_shapes(**deformer)->report();
  EXPECT_TRUE(report.ridge_chosen && report.gate_chosen);
  DeformerSpec spec = pipeline->scene.deformer;
  spec.examples = false;
  auto alone = make_scene_deformer(*pipeline, spec, 2);
  ASSERT_TRUE(alone.ok());
  // Every marker moved at random by up to 2 % of the head: no sculpt looks like that.
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const double size = pipeline->mesh.bounding_diagonal();
  std::vector<glm::dvec3> markers = pipeline->topology.markers.positions;
  for (auto& p : markers) p += 0.02 * size * glm::dvec3(uniform(random), uniform(random), uniform(random));
  (*deformer)->deform(markers);
  (*alone)->deform(markers);
  EXPECT_LT(example_frame(**deformer)->explained, report.gate[0]);
  EXPECT_EQ(example_frame(**deformer)->gate, 0.0);
  EXPECT_EQ((*deformer)->positions(), (*alone)->positions());
  EXPECT_EQ((*deformer)->normals(), (*alone)->normals());
  // And the describe line says what was chosen.
  bool described = false;
  for (const auto& line : describe_deformer(**deformer, *pipeline))
    described = described || line.starts_with("examples: 4 shapes correct");
  EXPECT_TRUE(described);
}

TEST(ExampleShapesScene, TheBakesWeightsRecoverTheMixOfATake) {
  auto dir = test::temporary_dir();
  // Its take mixes the sculpts' markers with weights that change over the take.
  test::ExampleScene made = example_scene(dir, 3, 1e-6);
  const auto& mix = made.mix;
  auto run = test::run(fmt::format("bake {} --out {} --format pc2 --weights {}", test::quoted(made.path),
                                   test::quoted(dir / "bake"), test::quoted(dir / "weights.csv")));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("examples: 3 shapes correct"), std::string::npos) << run.output;
  std::ifstream csv(dir / "weights.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,gate,explained,sculpt_0,sculpt_1,sculpt_2");
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<double> values;
    std::stringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) values.push_back(std::stod(field));
    ASSERT_EQ(values.size(), 6u) << line;
    EXPECT_EQ(values[0], rows + 1);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(values[3 + k], mix[rows][k], 0.01) << "frame " << rows + 1;
    EXPECT_GT(values[2], 0.999);
    ++rows;
  }
  EXPECT_EQ(rows, 12);
  auto report = nlohmann::json::parse(*read_file(dir / "bake/take_report.json"));
  ASSERT_TRUE(report.contains("examples"));
  EXPECT_EQ(report["examples"]["names"].size(), 3u);
  EXPECT_EQ(report["examples"]["frames"].size(), 12u);
  EXPECT_NEAR(report["examples"]["frames"][5]["weights"][1].get<double>(), mix[5][1], 0.01);
  // The take's summary: every frame a mix of the sculpts, so the gate opened on all of them.
  EXPECT_NE(run.output.find("examples: the gate opened on 12 of 12 frames"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("explain too little"), std::string::npos) << run.output;
  EXPECT_EQ(report["examples"]["take"]["gate_open"], 12);
  EXPECT_GT(report["examples"]["take"]["explained_median"].get<double>(), 0.999);
  // A take the examples do not explain: the summary says so and what would help.
  {
    auto pipeline = run_pipeline(made.path, Stage::binding);
    ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
    auto deformer = make_scene_deformer(*pipeline, 2);
    ASSERT_TRUE(deformer.ok()) << deformer.error().message;
    std::vector<ExampleFrame> frames(3);
    for (size_t f = 0; f < frames.size(); ++f) frames[f].explained = 0.2 + 0.1 * static_cast<double>(f);
    const ExampleTakeSummary summary = summarise_example_weights(frames);
    EXPECT_EQ(summary.gate_open, 0);
    EXPECT_DOUBLE_EQ(summary.explained_median, 0.3);
    EXPECT_DOUBLE_EQ(summary.explained_max, 0.4);
    const std::string text = describe_example_take(*example_shapes(**deformer), summary);
    EXPECT_NE(text.find("the gate opened on 0 of 3 frames"), std::string::npos) << text;
    EXPECT_NE(text.find("a median 30 % of the markers' motion, at most 40 %"), std::string::npos) << text;
    EXPECT_NE(text.find("they explain too little of this take to correct it"), std::string::npos) << text;
  }

  // --examples off: no weights to write.
  run = test::run(fmt::format("bake {} --out {} --format pc2 --examples off --weights {}", test::quoted(made.path),
                              test::quoted(dir / "bake2"), test::quoted(dir / "w2.csv")));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("--weights: the scene has no example shapes (or --examples off)"), std::string::npos)
      << run.output;
}

TEST(ExampleShapesScene, BadExamplesNameTheFile) {
  auto dir = test::temporary_dir();
  test::ExampleScene made = example_scene(dir, 2);
  auto bind = [&]() -> std::string {
    auto pipeline = run_pipeline(made.path, Stage::binding);
    if (!pipeline) return pipeline.error().message;
    auto deformer = make_scene_deformer(*pipeline, 2);
    return deformer ? "" : deformer.error().message;
  };
  EXPECT_EQ(bind(), "");
  // Another vertex count.
  Mesh fewer = made.shapes[0];
  fewer.positions.pop_back();
  const int gone = static_cast<int>(fewer.positions.size());
  Mesh kept = fewer;
  kept.triangles.clear();
  for (const auto& t : fewer.triangles)
    if (t[0] != gone && t[1] != gone && t[2] != gone) kept.triangles.push_back(t);
  kept.triangle_polygon.clear();
  for (size_t t = 0; t < kept.triangles.size(); ++t) kept.triangle_polygon.push_back(static_cast<int>(t));
  kept.polygon_count = static_cast<int>(kept.triangles.size());
  kept.corner_uvs.clear();
  fewer = kept;
  ASSERT_TRUE(save_obj(dir / "examples/short.obj", fewer).ok());
  std::string error = bind();
  EXPECT_NE(error.find("short.obj: has " + std::to_string(fewer.positions.size()) + " vertices"), std::string::npos)
      << error;
  std::filesystem::remove(dir / "examples/short.obj");
  // A coordinate that is not a number.
  std::string text = *read_file(dir / "examples/sculpt_1.obj");
  const size_t first_vertex = text.find("\nv ") + 1;
  text.replace(first_vertex, text.find('\n', first_vertex) - first_vertex, "v nan 0 0");
  ASSERT_TRUE(write_file_atomically(dir / "examples/sculpt_9.obj", text).ok());
  error = bind();
  EXPECT_NE(error.find("sculpt_9.obj"), std::string::npos) << error;
  EXPECT_NE(error.find("finite"), std::string::npos) << error;
  std::filesystem::remove(dir / "examples/sculpt_9.obj");
  // Two of one name.
  std::filesystem::copy_file(dir / "examples/sculpt_0.obj", dir / "examples/sculpt_0.ply.obj");
  std::filesystem::rename(dir / "examples/sculpt_0.ply.obj", dir / "examples/sculpt_0.OBJ");
  error = bind();
  EXPECT_NE(error.find("two examples are named 'sculpt_0'"), std::string::npos) << error;
  std::filesystem::remove(dir / "examples/sculpt_0.OBJ");
  // The neutral itself tells nothing: left out with a warning that names the file.
  auto rest = run_pipeline(made.path, Stage::topology);
  ASSERT_TRUE(rest.ok());
  ASSERT_TRUE(save_obj(dir / "examples/still.obj", rest->mesh).ok());
  EXPECT_EQ(bind(), "");
  {
    auto pipeline = run_pipeline(made.path, Stage::binding);
    ASSERT_TRUE(pipeline.ok());
    auto deformer = make_scene_deformer(*pipeline, 2);
    ASSERT_TRUE(deformer.ok());
    EXPECT_EQ(example_shapes(**deformer)->names().size(), 2u);
    std::string warning;
    for (const auto& line : describe_deformer(**deformer, *pipeline))
      if (line.starts_with("warning: example 'still'")) warning = line;
    EXPECT_NE(warning.find((dir / "examples/still.obj").string()), std::string::npos) << warning;
    EXPECT_NE(warning.find("tells nothing; left out"), std::string::npos) << warning;
  }
  std::filesystem::remove(dir / "examples/still.obj");
  // A file that is not there, a folder without meshes.
  Scene scene = *load_scene(made.path);
  scene.examples.meshes = {"missing.obj"};
  ASSERT_TRUE(save_scene(scene, made.path).ok());
  error = bind();
  EXPECT_NE(error.find("examples: " + (dir / "missing.obj").string() + " does not exist"), std::string::npos) << error;
  // `facewarp bind` does not read them: it binds and reports the pieces whatever the examples are; the
  // commands that deform name the missing file.
  auto bound = test::run("bind " + test::quoted(made.path));
  EXPECT_EQ(bound.exit_code, 0) << bound.output;
  auto baked = test::run("bake " + test::quoted(made.path) + " --out " + test::quoted(dir / "bake") + " --frames 1:2");
  EXPECT_NE(baked.exit_code, 0);
  EXPECT_NE(baked.output.find("missing.obj does not exist"), std::string::npos) << baked.output;
  std::filesystem::create_directories(dir / "empty");
  scene.examples.meshes = {"empty"};
  ASSERT_TRUE(save_scene(scene, made.path).ok());
  error = bind();
  EXPECT_NE(error.find("holds no mesh files"), std::string::npos) << error;
}

// The stages read the examples once per list of files (not at every update); a failed read is read again
// once the files change on disk, as when the user fixes the broken file.
TEST(ExampleShapesScene, AFixedFileIsReadAgain) {
  auto dir = test::temporary_dir();
  test::ExampleScene made = example_scene(dir, 2);
  const Scene scene = *load_scene(made.path);
  Mesh broken = made.shapes[0];
  broken.positions[0] = glm::dvec3(1e12, 0.0, 0.0);  // beyond ±1e9: refused by the mesh reader
  ASSERT_TRUE(save_obj(dir / "examples/broken.obj", broken).ok());
  StageCache stages;
  ASSERT_TRUE(stages.load_mesh(scene).ok());
  auto error = stages.update(scene, Stage::binding);
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->message.find("broken.obj"), std::string::npos) << error->message;
  error = stages.update(scene, Stage::binding);  // nothing changed: the same error, not read again
  ASSERT_TRUE(error.has_value());
  EXPECT_FALSE(stages.pipeline().examples);
  ASSERT_TRUE(save_obj(dir / "examples/broken.obj", made.shapes[1]).ok());  // fixed
  // (a file system whose times are coarser than this test could keep the old time: the size differs)
  error = stages.update(scene, Stage::binding);
  EXPECT_FALSE(error.has_value()) << error->message;
  ASSERT_TRUE(stages.pipeline().examples);
  EXPECT_EQ(stages.pipeline().examples->names.size(), 3u);
}

TEST(ExampleShapesScene, TheStudioSwitchesThemOffAndOn) {
  auto dir = test::temporary_dir();
  test::ExampleScene made = example_scene(dir, 2);
  Scene scene = *load_scene(made.path);
  ASSERT_TRUE(scene.deformer.examples);
  auto off = apply_command(scene, {"set_deformer", R"({"deformer": "shell", "examples": false})"});
  ASSERT_TRUE(off.ok()) << off.error().message;
  EXPECT_FALSE(off->deformer.examples);
  EXPECT_EQ(off->examples, scene.examples);
  auto on = apply_command(*off, {"set_deformer", R"({"deformer": "bids", "examples": true})"});
  ASSERT_TRUE(on.ok());
  EXPECT_TRUE(on->deformer.examples);
  EXPECT_EQ(on->deformer.kind, DeformerKind::bids);
  auto none =
      apply_command(test::default_scene_in(dir), {"set_deformer", R"({"deformer": "shell", "examples": true})"});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, "set_deformer: the scene has no example shapes (its \"examples\" key)");
}

TEST(ExampleShapesScene, TheKeyReadsAndWritesBack) {
  const std::string base = *read_file(test::source_dir() / "scenes/default.json");
  auto with = [&](const std::string& examples) {
    // (the top-level key: a piece's motion has a "deformer" type too)
    return test::replace(base, "\n  \"deformer\"", "\n  \"examples\": " + examples + ",\n  \"deformer\"");
  };
  for (const std::string& form : {std::string(R"("shapes")"), std::string(R"(["a.obj", "b.ply.gz"])"),
                                  std::string(R"({"meshes": "shapes", "ridge": 0.01, "gate": [0.6, 0.9]})"),
                                  std::string(R"({"meshes": "shapes", "inside_gate": [0.9, 0.99]})")}) {
    auto scene = parse_scene(with(form), "scene.json");
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    EXPECT_TRUE(scene->deformer.examples);
    auto again = parse_scene(scene_json(*scene), "scene.json");
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(*again, *scene);
  }
  auto scene = parse_scene(base, "scene.json");
  ASSERT_TRUE(scene.ok());
  EXPECT_FALSE(scene->deformer.examples);
  EXPECT_EQ(scene_json(*scene).find("examples"), std::string::npos);

  EXPECT_NE(test::error_of(with("[]")).find("examples: no meshes given"), std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"meshes": "a", "gate": [0.9, 0.5]})")).find("must rise within [0, 1]"),
            std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"meshes": "a", "inside_gate": [0.5, 2]})"))
                .find("examples: inside_gate [0.5, 2] must rise within [0, 1] (examples/inside_gate)"),
            std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"meshes": "a", "inside_gate": [0.5]})")).find("inside_gate is [e0, e1]"),
            std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"meshes": "a", "ridge": -1})")).find("ridge -1 is outside"), std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"meshes": "a", "lambda": 1})")).find("examples: unknown key 'lambda'"),
            std::string::npos);
  EXPECT_NE(test::error_of(with(R"({"ridge": 1})")).find("\"meshes\" is missing"), std::string::npos);
  EXPECT_NE(test::error_of(with("[3]")).find("scene.json"), std::string::npos);
}

}  // namespace
}  // namespace facewarp
