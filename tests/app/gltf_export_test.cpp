// The baked glTF as others read it: the Khronos glTF validator (tests/gltf/validate.js) finds no error and
// no warning in it, and tinygltf reads it back into a rest mesh, morph targets and a weights animation
// from which every frame is the deformer's within the error the bake states.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <tuple>

#include <fmt/format.h>
#include <tiny_gltf.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/rotate_vector.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/scene_deformer.h"
#include "example_support.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using nlohmann::json;
using Frames = std::vector<std::vector<glm::dvec3>>;

// Why the validator cannot run here, or empty when it can.
std::string validator_missing() {
  if (test::run_command("command -v node >/dev/null").exit_code != 0) return "node is not on PATH";
  if (!std::filesystem::exists(std::filesystem::path(FACEWARP_NODE_MODULES) / "gltf-validator"))
    return std::string("the gltf-validator package is not in ") + FACEWARP_NODE_MODULES;
  return "";
}

// Skips the running test when the validator is not installed; fails instead when
// FACEWARP_DATA_REQUIRED=1 (as in CI, where tools/setup.sh installs it).
#define FACEWARP_REQUIRE_VALIDATOR()                                                                  \
  do {                                                                                                \
    if (auto missing = validator_missing(); !missing.empty()) {                                       \
      const char* required = std::getenv("FACEWARP_DATA_REQUIRED");                                   \
      if (required && std::string(required) == "1") FAIL() << "glTF validator required: " << missing; \
      GTEST_SKIP() << missing << " (tools/setup.sh installs the glTF validator)";                     \
    }                                                                                                 \
  } while (false)

// The default scene, its take and the scene's deformer, loaded once for every test here.
class GltfExport : public ::testing::Test {
 protected:
  struct Take {
    ScenePipeline pipeline;
    SceneAnimation animation;
    std::unique_ptr<MeshDeformer> deformer;
  };
  static inline std::unique_ptr<Take> take_;

  static void SetUpTestSuite() {
    auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
    if (!pipeline.ok()) return;
    auto animation = load_scene_animation(pipeline->scene);
    if (!animation.ok()) return;
    auto take = std::make_unique<Take>();
    take->pipeline = std::move(*pipeline);
    take->animation = std::move(*animation);
    auto deformer = make_scene_deformer(take->pipeline);
    if (!deformer.ok()) return;
    take->deformer = std::move(*deformer);
    take_ = std::move(take);
  }
  static void TearDownTestSuite() { take_.reset(); }
  void SetUp() override { ASSERT_TRUE(take_) << "the default scene, its take or its deformer did not load"; }

  const Mesh& mesh() const { return take_->pipeline.mesh; }
  const Scene& scene() const { return take_->pipeline.scene; }
  const SceneAnimation& animation() const { return take_->animation; }
  FrameDeform deformer() const {
    return [](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
      take_->deformer->deform(markers);
      return take_->deformer->positions();
    };
  }
  BakeRange range(const std::string& frames) const {
    auto parsed = parse_frame_range(frames, animation());
    EXPECT_TRUE(parsed.ok());
    return parsed.ok() ? *parsed : BakeRange{};
  }
  // What `deform` makes of the range's frames, in the written convention.
  Frames expected(const FrameDeform& deform, BakeRange range, const ExportFrame& frame) const {
    Frames out;
    int last = range.last < 0 ? animation().frame_count() - 1 : range.last;
    for (int f = range.first; f <= last; ++f) {
      out.push_back(deform(animation().take.frames[static_cast<size_t>(f)]));
      for (auto& p : out.back()) p = frame.apply(p);
    }
    return out;
  }
};

// The validator's messages, one per line; empty when there are none.
std::string messages(const json& report) {
  std::string text;
  for (const auto& message : report["issues"]["messages"])
    text += fmt::format("  {} {} at {}: {}\n", message.value("severity", -1), message.value("code", ""),
                        message.value("pointer", ""), message.value("message", ""));
  return text;
}

// Runs the validator on one file; expects no error and no warning.
void expect_valid(const std::filesystem::path& file) {
  auto script = test::source_dir() / "tests/gltf/validate.js";
  auto run = test::run_command("node " + test::quoted(script) + " " + test::quoted(FACEWARP_NODE_MODULES) + " " +
                               test::quoted(file));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  json reports = json::parse(run.output, nullptr, false);
  ASSERT_TRUE(reports.is_array() && reports.size() == 1) << run.output;
  const json& report = reports[0];
  EXPECT_EQ(report["issues"]["numErrors"].get<int>(), 0) << messages(report);
  EXPECT_EQ(report["issues"]["numWarnings"].get<int>(), 0) << messages(report);
}

// An accessor's floats (tightly packed or strided), `components` per element.
std::vector<float> floats(const tinygltf::Model& model, int index, int components) {
  const auto& accessor = model.accessors.at(static_cast<size_t>(index));
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const auto& view = model.bufferViews.at(static_cast<size_t>(accessor.bufferView));
  const auto& buffer = model.buffers.at(static_cast<size_t>(view.buffer)).data;
  size_t stride = view.byteStride ? view.byteStride : sizeof(float) * static_cast<size_t>(components);
  std::vector<float> out(accessor.count * static_cast<size_t>(components));
  for (size_t i = 0; i < accessor.count; ++i)
    std::memcpy(&out[i * static_cast<size_t>(components)],
                buffer.data() + view.byteOffset + accessor.byteOffset + i * stride,
                sizeof(float) * static_cast<size_t>(components));
  return out;
}

struct ReadBack {
  size_t targets = 0;
  double worst = 0.0;    // the largest distance of a reconstructed vertex from the deformer's, written units
  int vertices = 0;      // in the file
  size_t unmatched = 0;  // file vertices at no mesh vertex's rest position
  size_t uncovered = 0;  // mesh vertices no file vertex stands for
  bool has_uvs = false;
  bool head_motion = false;    // the node has a translation and rotation animation
  std::vector<float> weights;  // the animation's morph target weights, frames × targets
};

// Reads the file with tinygltf and rebuilds every frame from the rest positions, the targets and the
// animation's weights (one key per frame, at frame / rate seconds).
ReadBack read_back(const std::filesystem::path& file, const Mesh& written_rest, const Frames& expected, double rate) {
  ReadBack result;
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  bool loaded = loader.LoadBinaryFromFile(&model, &error, &warning, file.string());
  EXPECT_TRUE(loaded) << error << warning;
  if (!loaded) return result;
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.meshes[0].primitives.size(), 1u);
  const auto& primitive = model.meshes[0].primitives[0];
  const auto rest = floats(model, primitive.attributes.at("POSITION"), 3);
  result.vertices = static_cast<int>(rest.size() / 3);
  result.has_uvs = primitive.attributes.count("TEXCOORD_0") > 0;
  result.targets = primitive.targets.size();
  std::vector<std::vector<float>> targets;
  for (const auto& target : primitive.targets) targets.push_back(floats(model, target.at("POSITION"), 3));

  const size_t frames = expected.size();
  std::vector<float> weights;                  // frames × targets
  std::vector<float> translations, rotations;  // the node's: frames × 3, frames × 4 (x, y, z, w)
  if (model.animations.empty()) {
    EXPECT_EQ(result.targets, 0u) << "targets without an animation";
  } else {
    EXPECT_EQ(model.animations.size(), 1u);
    const auto& animation = model.animations[0];
    for (const auto& channel : animation.channels) {
      EXPECT_EQ(channel.target_node, 0);
      const auto& sampler = animation.samplers.at(static_cast<size_t>(channel.sampler));
      EXPECT_EQ(sampler.interpolation, "LINEAR");
      const auto times = floats(model, sampler.input, 1);
      EXPECT_EQ(times.size(), frames);
      for (size_t f = 0; f < times.size(); ++f) EXPECT_EQ(times[f], static_cast<float>(static_cast<double>(f) / rate));
      if (channel.target_path == "weights")
        weights = floats(model, sampler.output, 1);
      else if (channel.target_path == "translation")
        translations = floats(model, sampler.output, 3);
      else if (channel.target_path == "rotation")
        rotations = floats(model, sampler.output, 4);
      else
        ADD_FAILURE() << "unexpected channel " << channel.target_path;
    }
    EXPECT_EQ(weights.size(), frames * result.targets);
    if (weights.size() != frames * result.targets) return result;
    result.weights = weights;
    // The basis's weights (targets named take_shape_NN) lie in [0, 1], as a rig's sliders expect.
    const auto& names = model.meshes[0].extras.Get("targetNames");
    for (size_t k = 0; k < result.targets; ++k) {
      if (!names.Get(static_cast<int>(k)).Get<std::string>().starts_with("take_shape_")) continue;
      for (size_t f = 0; f < frames; ++f) {
        const float w = weights[f * result.targets + k];
        EXPECT_TRUE(w >= 0.0f && w <= 1.0f) << "target " << k << " frame " << f << ": weight " << w;
      }
    }
    EXPECT_EQ(translations.empty(), rotations.empty());
    if (!translations.empty() && (translations.size() != 3 * frames || rotations.size() != 4 * frames)) {
      ADD_FAILURE() << "the node's motion needs one key per frame";
      return result;
    }
  }
  result.head_motion = !translations.empty();
  // Frame f of file vertex i: the node's rigid motion of the rest position plus the weighted targets.
  auto reconstruct = [&](size_t i, size_t f) {
    glm::dvec3 p(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
    for (size_t k = 0; k < result.targets; ++k) {
      double w = weights[f * result.targets + k];
      p += w * glm::dvec3(targets[k][3 * i], targets[k][3 * i + 1], targets[k][3 * i + 2]);
    }
    if (!translations.empty()) {
      const float* q = &rotations[4 * f];
      glm::dquat turn(q[3], q[0], q[1], q[2]);
      p = glm::normalize(turn) * p + glm::dvec3(translations[3 * f], translations[3 * f + 1], translations[3 * f + 2]);
    }
    return p;
  };

  // The mesh vertices by their rest position as written (floats).
  std::map<std::tuple<float, float, float>, std::vector<size_t>> at_rest;
  for (size_t v = 0; v < written_rest.positions.size(); ++v) {
    const auto& p = written_rest.positions[v];
    at_rest[{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)}].push_back(v);
  }
  std::vector<bool> covered(written_rest.positions.size(), false);
  for (size_t i = 0; i < rest.size() / 3; ++i) {
    auto found = at_rest.find({rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]});
    if (found == at_rest.end()) {
      ++result.unmatched;
      continue;
    }
    // Among coincident mesh vertices, the one this file vertex follows best; of those that follow it
    // equally (a socket's rim on the lips), one not yet covered.
    std::vector<double> errors;
    for (size_t v : found->second) {
      double error_of_vertex = 0.0;
      for (size_t f = 0; f < frames; ++f)
        error_of_vertex = std::max(error_of_vertex, glm::distance(reconstruct(i, f), expected[f][v]));
      errors.push_back(error_of_vertex);
    }
    const double best = *std::min_element(errors.begin(), errors.end());
    size_t best_vertex = found->second[std::min_element(errors.begin(), errors.end()) - errors.begin()];
    for (size_t k = 0; k < errors.size(); ++k)
      if (errors[k] <= best + 1e-9 * written_rest.bounding_diagonal() && !covered[found->second[k]]) {
        best_vertex = found->second[k];
        break;
      }
    covered[best_vertex] = true;
    result.worst = std::max(result.worst, best);
  }
  result.uncovered = static_cast<size_t>(std::count(covered.begin(), covered.end(), false));
  return result;
}

// Bakes `mesh` to DIR/take.glb, validates it and reads it back against what `deform` makes of the frames.
struct Checked {
  GltfReport report;
  ReadBack read;
  double float_tolerance = 0.0;
};
Checked bake_and_check(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                       const BakeOptions& options, const Frames& expected, const std::filesystem::path& dir) {
  Checked checked;
  auto baked = bake(mesh, animation, deform, dir, options);
  EXPECT_TRUE(baked.ok()) << baked.error().message;
  if (!baked.ok()) return checked;
  checked.report = *baked->gltf;
  expect_valid(dir / "take.glb");
  Mesh written = mesh;
  for (auto& p : written.positions) p = options.frame.apply(p);
  checked.float_tolerance = 1e-5 * written.bounding_diagonal();
  checked.read = read_back(dir / "take.glb", written, expected, animation.take.rate);
  EXPECT_EQ(checked.read.unmatched, 0u) << "file vertices at no mesh vertex's rest position";
  EXPECT_EQ(checked.read.uncovered, 0u) << "mesh vertices the file leaves out";
  EXPECT_EQ(checked.read.targets, static_cast<size_t>(checked.report.targets));
  EXPECT_EQ(checked.read.vertices, checked.report.vertices);
  EXPECT_EQ(checked.read.has_uvs, mesh.has_uvs());
  // What the file plays is the deformer's take within the error the bake states, which is what it leaves.
  EXPECT_LE(checked.read.worst, checked.report.max_error + checked.float_tolerance);
  EXPECT_GE(checked.read.worst, checked.report.max_error - checked.float_tolerance);
  // (a direction whose weights change sign takes two targets: the cap binds from two below it)
  if (checked.report.targets + 2 <= options.gltf.max_targets) {
    EXPECT_LE(checked.report.max_error, options.gltf.tolerance);
  }
  std::printf("%d frames, %d targets (cap %d): max_error %.3g %s (tolerance %.3g), read back %.3g, rms %.3g\n",
              checked.report.frames, checked.report.targets, options.gltf.max_targets, checked.report.max_error,
              options.frame.units.c_str(), options.gltf.tolerance, checked.read.worst, checked.report.rms_error);
  return checked;
}

TEST_F(GltfExport, DefaultTakeInMetresIsValidAndPlaysTheDeformer) {
  FACEWARP_REQUIRE_VALIDATOR();
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("20:79");
  auto frame = export_frame(scene(), "y", "m");
  ASSERT_TRUE(frame.ok());
  options.frame = *frame;
  options.gltf.tolerance = 1e-4;
  auto checked = bake_and_check(mesh(), animation(), deformer(), options, expected(deformer(), options.range, *frame),
                                test::temporary_dir());
  EXPECT_GT(checked.report.targets, 0);
  EXPECT_GE(checked.read.vertices, static_cast<int>(mesh().positions.size()));
}

TEST_F(GltfExport, MeshWithoutUvsIsValid) {
  FACEWARP_REQUIRE_VALIDATOR();
  ASSERT_TRUE(mesh().has_uvs());
  Mesh plain = mesh();
  plain.corner_uvs.clear();
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("40:55");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  auto checked = bake_and_check(plain, animation(), deformer(), options,
                                expected(deformer(), options.range, options.frame), test::temporary_dir());
  EXPECT_EQ(checked.read.vertices, static_cast<int>(plain.positions.size())) << "no seams: one file vertex each";
}

TEST_F(GltfExport, UvSeamsSplitVerticesAndTheyStillFollowTheDeformer) {
  FACEWARP_REQUIRE_VALIDATOR();
  // Every seventh triangle's corners moved in the texture: their vertices lie on seams.
  Mesh seamed = mesh();
  ASSERT_TRUE(seamed.has_uvs());
  for (size_t t = 0; t < seamed.triangles.size(); t += 7)
    for (size_t c = 0; c < 3; ++c) seamed.corner_uvs[3 * t + c].x += 0.5;
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("40:47");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  auto checked = bake_and_check(seamed, animation(), deformer(), options,
                                expected(deformer(), options.range, options.frame), test::temporary_dir());
  EXPECT_GT(checked.read.vertices, static_cast<int>(seamed.positions.size()));
}

TEST_F(GltfExport, SingleFrameTakeIsValid) {
  FACEWARP_REQUIRE_VALIDATOR();
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("60:60");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  auto checked = bake_and_check(mesh(), animation(), deformer(), options,
                                expected(deformer(), options.range, options.frame), test::temporary_dir());
  EXPECT_EQ(checked.report.frames, 1);
  EXPECT_LE(checked.report.targets, 1);
}

// A named target's weights are written clamped to [0, 1] (Blender's shape keys clamp them on import):
// what a weight below 0 or above 1 would add, the basis holds, and the file still plays the take.
TEST_F(GltfExport, NamedTargetWeightsAreWrittenWithinZeroToOne) {
  FACEWARP_REQUIRE_VALIDATOR();
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("40:49");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  NamedTarget target{"bulge", {}, {}};
  for (const auto& p : mesh().positions) target.displacement.push_back(0.05 * glm::dvec3(p.x, 0.0, 0.0));
  for (int f = 0; f < 10; ++f) target.weights.push_back(-0.5 + 2.0 * f / 9.0);  // -0.5 … 1.5
  options.gltf.named_targets = {target};
  const auto dir = test::temporary_dir();
  auto checked =
      bake_and_check(mesh(), animation(), deformer(), options, expected(deformer(), options.range, options.frame), dir);
  EXPECT_LE(checked.report.max_error, options.gltf.tolerance);
  const size_t targets = checked.read.targets;
  const std::vector<float>& weights = checked.read.weights;
  ASSERT_EQ(weights.size(), targets * 10);
  for (size_t f = 0; f < 10; ++f) EXPECT_NEAR(weights[f * targets], std::clamp(target.weights[f], 0.0, 1.0), 1e-6) << f;
}

TEST_F(GltfExport, StillTakeHasNoTargets) {
  FACEWARP_REQUIRE_VALIDATOR();
  const std::vector<glm::dvec3> rest = mesh().positions;
  FrameDeform still = [&rest](std::span<const glm::dvec3>) -> const std::vector<glm::dvec3>& { return rest; };
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("1:30");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  auto checked = bake_and_check(mesh(), animation(), still, options, expected(still, options.range, options.frame),
                                test::temporary_dir());
  EXPECT_EQ(checked.report.targets, 0);
  EXPECT_LT(checked.report.max_error, 1e-12 * mesh().bounding_diagonal());  // the frames' rigid fits' rounding
}

// A head that only turns and moves: no morph target at all, the node's animation carries it exactly.
TEST_F(GltfExport, RigidHeadMotionIsTheNodesAnimation) {
  FACEWARP_REQUIRE_VALIDATOR();
  const std::vector<glm::dvec3> rest = mesh().positions;
  const auto& frames = animation().take.frames;
  std::vector<glm::dvec3> out;
  FrameDeform turning = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    // The frame's index from its first marker, for a turn that grows through the take.
    size_t f = 0;
    while (f + 1 < frames.size() && frames[f][0] != markers[0]) ++f;
    const double angle = 0.01 * static_cast<double>(f);
    out = rest;
    for (auto& p : out)
      p = glm::rotate(p, angle, glm::normalize(glm::dvec3(0.2, 1.0, 0.1))) +
          glm::dvec3(0.0, 0.0, 0.05 * static_cast<double>(f));
    return out;
  };
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.range = range("1:40");
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  auto checked = bake_and_check(mesh(), animation(), turning, options, expected(turning, options.range, options.frame),
                                test::temporary_dir());
  EXPECT_EQ(checked.report.targets, 0);
  EXPECT_TRUE(checked.report.head_motion);
  EXPECT_TRUE(checked.read.head_motion);
  EXPECT_LT(checked.report.max_error, 1e-9);
}

TEST_F(GltfExport, TargetCapIsKeptAndItsErrorStated) {
  FACEWARP_REQUIRE_VALIDATOR();
  BakeOptions options;
  options.format = BakeFormat::glb;
  options.frame.axes = scene().axes;
  options.frame.units = scene().units;
  options.gltf.tolerance = 1e-6;
  options.gltf.max_targets = 3;
  auto checked = bake_and_check(mesh(), animation(), deformer(), options,
                                expected(deformer(), options.range, options.frame), test::temporary_dir());
  EXPECT_LE(checked.report.targets, 3);
  EXPECT_GE(checked.report.targets, 2);  // the next direction would need one or two more
  EXPECT_GT(checked.report.max_error, options.gltf.tolerance) << "three targets cannot hold the whole take";
}

// A scene with example shapes bakes them as morph targets of their own, named after the examples and
// driven by their weights (the take report's and --weights' gate × c), the basis holding what they leave.
TEST(GltfExamples, TheExamplesAreNamedTargetsWithTheirWeights) {
  FACEWARP_REQUIRE_VALIDATOR();
  auto dir = test::temporary_dir();
  test::write_example_scene(dir, 3);
  auto run = test::run(fmt::format("bake {} --out {} --format glb --up z --units mm --weights {}",
                                   test::quoted(dir / "scene.json"), test::quoted(dir / "bake"),
                                   test::quoted(dir / "weights.csv")));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  expect_valid(dir / "bake/take.glb");

  // What the deformer makes of the take, in the written convention, and the weights the CSV states.
  auto pipeline = run_pipeline(dir / "scene.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto animation = load_scene_animation(pipeline->scene);
  ASSERT_TRUE(animation.ok());
  auto deformer = make_scene_deformer(*pipeline);
  ASSERT_TRUE(deformer.ok());
  auto frame = export_frame(pipeline->scene, "z", "mm");
  ASSERT_TRUE(frame.ok());
  Frames expected;
  std::vector<std::vector<double>> applied;  // per frame gate × c
  for (const auto& markers : animation->take.frames) {
    (*deformer)->deform(markers);
    expected.push_back((*deformer)->positions());
    for (auto& p : expected.back()) p = frame->apply(p);
    const ExampleFrame& w = *example_frame(**deformer);
    applied.emplace_back();
    for (double c : w.weights) applied.back().push_back(w.gate * c);
  }
  Mesh written = pipeline->mesh;
  for (auto& p : written.positions) p = frame->apply(p);
  const ReadBack read = read_back(dir / "bake/take.glb", written, expected, animation->take.rate);
  const json manifest = json::parse(*read_file(dir / "bake/bake.json"));
  EXPECT_LE(read.worst, manifest["gltf"]["max_error"].get<double>() + 1e-5 * written.bounding_diagonal());
  EXPECT_EQ(read.unmatched, 0u);

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &error, &warning, (dir / "bake/take.glb").string())) << error;
  const auto& names = model.meshes[0].extras.Get("targetNames");
  ASSERT_GE(names.ArrayLen(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(names.Get(k).Get<std::string>(), "sculpt_" + std::to_string(k));
  const size_t targets = read.targets;
  const std::vector<float>& weights = read.weights;
  ASSERT_EQ(weights.size(), targets * applied.size());
  for (size_t f = 0; f < applied.size(); ++f)
    for (size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(weights[f * targets + k], std::clamp(applied[f][k], 0.0, 1.0), 1e-6) << f << " " << k;
}

}  // namespace
}  // namespace facewarp
