// The wrinkle tier over scenes: strain maps of the default scene (compression only, zero at rest and
// under rigid motion), the strain, normals and wrinkles commands end to end with their errors, and
// training poses and a fit from the ICT expressions with held-out poses scored.
#include <cstdio>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <nlohmann/json.hpp>

#include "app/image_files.h"
#include "app/scene_animation.h"
#include "app/scene_deformer.h"
#include "app/scene_test_support.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

TEST(Wrinkles, StrainIsZeroAtRestAndUnderRigidMotionForEveryDeformer) {
  auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  WrinkleSpace space = make_wrinkle_space(*pipeline, 64);
  for (DeformerKind kind : {DeformerKind::bids, DeformerKind::shell, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    auto made = make_wrinkle_warp(*pipeline, DeformerSpec{kind});
    ASSERT_TRUE(made.ok()) << made.error().message;
    WrinkleWarp& warp = *made;
    const auto& rest = pipeline->topology.markers.positions;
    glm::dmat4 motion = glm::translate(glm::dmat4(1.0), {1.0, -2.0, 3.0}) *
                        glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(0.2, 1.0, 0.3)));
    std::vector<glm::dvec3> moved;
    const std::vector<glm::dvec3>* cases[2] = {&rest, &moved};
    for (const auto& p : rest) moved.push_back(glm::dvec3(motion * glm::dvec4(p, 1.0)));
    for (const auto* markers : cases) {
      PoseBake pose = bake_pose(space, warp, *markers);
      double largest = 0.0;
      for (const auto& s : pose.vertex_strain)
        largest = std::max({largest, std::abs(s.ss), std::abs(s.tt), std::abs(s.st)});
      EXPECT_LT(largest, 1e-9);
    }
  }
}

// The mean difference of strain between the two ends of the mesh's edges, over edges within one
// micro-patch and over edges whose ends lie on two (whose strains a patch-wise field steps between).
struct EdgeSteps {
  double within = 0.0, across = 0.0;
};
EdgeSteps edge_steps(const Mesh& mesh, const Binding& binding, const std::vector<TextureStrain>& strain) {
  EdgeSteps steps;
  size_t within = 0, across = 0;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const VertexBinding &p = binding.vertices[a], &q = binding.vertices[b];
      if (a > b || p.patch < 0 || q.patch < 0 || p.weight < 1.0 || q.weight < 1.0) continue;
      const TextureStrain &x = strain[a], &y = strain[b];
      double step = std::max({std::abs(x.ss - y.ss), std::abs(x.tt - y.tt), std::abs(x.st - y.st)});
      (p.patch == q.patch ? steps.within : steps.across) += step;
      ++(p.patch == q.patch ? within : across);
    }
  steps.within /= static_cast<double>(std::max<size_t>(within, 1));
  steps.across /= static_cast<double>(std::max<size_t>(across, 1));
  return steps;
}

TEST(Wrinkles, StrainIsTheShellFieldWhateverTheDeformerAndSmoothAcrossPatchBorders) {
  auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto animation = load_scene_animation(pipeline->scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  const auto& smile = animation->take.frames[50];
  WrinkleSpace space = make_wrinkle_space(*pipeline, 64);
  auto shell = make_wrinkle_warp(*pipeline, DeformerSpec{DeformerKind::shell});
  ASSERT_TRUE(shell.ok()) << shell.error().message;
  EXPECT_EQ(shell->strain_field, nullptr);  // the shell's own
  const std::vector<TextureStrain> field = bake_pose(space, *shell, smile).vertex_strain;
  double largest = 0.0;
  for (const auto& e : field) largest = std::max({largest, std::abs(e.ss), std::abs(e.tt), std::abs(e.st)});
  EXPECT_GT(largest, 0.05);
  for (DeformerKind kind : {DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    auto warp = make_wrinkle_warp(*pipeline, DeformerSpec{kind});
    ASSERT_TRUE(warp.ok()) << warp.error().message;
    ASSERT_NE(warp->strain_field, nullptr);
    const std::vector<TextureStrain> strain = bake_pose(space, *warp, smile).vertex_strain;
    ASSERT_EQ(strain.size(), field.size());
    double difference = 0.0;
    for (size_t v = 0; v < field.size(); ++v)
      difference = std::max({difference, std::abs(strain[v].ss - field[v].ss), std::abs(strain[v].tt - field[v].tt),
                             std::abs(strain[v].st - field[v].st)});
    EXPECT_LE(difference, 1e-12);
  }
  // BIDS's own strain steps at the micro-patches' borders; the field's does not.
  auto bids = make_wrinkle_warp(*pipeline, DeformerSpec{DeformerKind::bids});
  ASSERT_TRUE(bids.ok()) << bids.error().message;
  std::vector<TextureStrain> patchwise;
  std::vector<std::array<glm::dvec3, 2>> axes;
  bids->deformer->deform(smile);
  bids->deformer->texture_frames(space.derivatives, {}, patchwise, axes);
  const Binding& binding = pipeline->binding->binding;
  EdgeSteps patch_steps = edge_steps(space.mesh, binding, patchwise),
            field_steps = edge_steps(space.mesh, binding, field);
  ::testing::Test::RecordProperty("bids_steps",
                                  fmt::format("{:.3g} within, {:.3g} across", patch_steps.within, patch_steps.across));
  ::testing::Test::RecordProperty("field_steps",
                                  fmt::format("{:.3g} within, {:.3g} across", field_steps.within, field_steps.across));
  std::printf("BIDS steps %.3g within, %.3g across; field %.3g within, %.3g across\n", patch_steps.within,
              patch_steps.across, field_steps.within, field_steps.across);
  EXPECT_GT(patch_steps.across, 2.0 * patch_steps.within);
  EXPECT_LT(field_steps.across, 1.5 * field_steps.within);
}

TEST(Wrinkles, StrainCommandWritesCompressionMaps) {
  auto dir = test::temporary_dir();
  auto result = run("strain " + quoted(test::source_dir() / "scenes/default.json") + " --frame 50 --out " +
                    quoted(dir / "out") + " --size 128");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* name : {"strain_ss.exr", "strain_tt.exr", "strain_st.exr"}) {
    auto image = load_float_image(dir / "out" / name);
    ASSERT_TRUE(image.ok()) << image.error().message;
    EXPECT_EQ(image->width, 128);
    EXPECT_EQ(image->channels, 1);
    if (std::string(name) == "strain_st.exr") continue;
    // Normal strains of a compression-only tensor are never positive; the smile compresses the cheeks.
    float lowest = 0.0f, highest = 0.0f;
    for (float v : image->values) {
      lowest = std::min(lowest, v);
      highest = std::max(highest, v);
    }
    EXPECT_LE(highest, 1e-7f);
    EXPECT_LT(lowest, -0.02f);
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "out/compression.png"));
  auto bad = run("strain " + quoted(test::source_dir() / "scenes/default.json") + " --frame 100000 --out " +
                 quoted(dir / "bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("frame '100000'"), std::string::npos) << bad.output;
}

TEST(Wrinkles, NormalsCommandOnASyntheticSphereAndItsErrors) {
  auto dir = test::temporary_dir();
  // Three pictures of a Lambertian sphere (8-bit), lights along ±x and +z.
  const int size = 48;
  const glm::dvec3 lights[3] = {glm::normalize(glm::dvec3(0.5, 0.2, 1)), glm::normalize(glm::dvec3(-0.5, 0.3, 1)),
                                glm::normalize(glm::dvec3(0.1, -0.6, 1))};
  std::string images;
  std::ofstream(dir / "lights.txt") << "0.5 0.2 1\n-0.5 0.3 1\n0.1 -0.6 1\n";
  for (int k = 0; k < 3; ++k) {
    std::vector<unsigned char> bytes(3 * size * size, 0);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        double nx = (x - 23.5) / 22.0, ny = -(y - 23.5) / 22.0, z2 = 1 - nx * nx - ny * ny;
        if (z2 <= 0) continue;
        double shade = std::max(0.0, glm::dot(glm::dvec3(nx, ny, std::sqrt(z2)), lights[k]));
        for (int c = 0; c < 3; ++c)
          bytes[3 * (y * size + x) + c] = static_cast<unsigned char>(std::lround(200 * shade));
      }
    auto path = dir / ("image" + std::to_string(k) + ".png");
    ASSERT_TRUE(save_png(path, size, size, 3, bytes).ok());
    images += " " + quoted(path);
  }
  auto result =
      run("normals --images" + images + " --lights " + quoted(dir / "lights.txt") + " --out " + quoted(dir / "out"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  auto normal = load_float_image(dir / "out/normal.exr");
  ASSERT_TRUE(normal.ok());
  // The sphere's centre faces the camera; right of it, x > 0; above it, y > 0.
  auto at = [&](int x, int y, int c) { return normal->values[3 * (y * size + x) + c]; };
  EXPECT_GT(at(24, 24, 2), 0.99f);
  EXPECT_GT(at(40, 24, 0), 0.5f);
  EXPECT_GT(at(24, 8, 1), 0.5f);
  for (const char* name : {"normal.png", "albedo.png", "albedo.exr"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / name)) << name;

  std::ofstream(dir / "bad_lights.txt") << "0.5 0.2 1\n-0.5 0.3\n0.1 -0.6 1\n";
  auto bad = run("normals --images" + images + " --lights " + quoted(dir / "bad_lights.txt") + " --out " +
                 quoted(dir / "bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("bad_lights.txt:2: expected three numbers"), std::string::npos) << bad.output;
  std::ofstream(dir / "short.txt") << "0.5 0.2 1\n";
  bad = run("normals --images" + images + " --lights " + quoted(dir / "short.txt") + " --out " + quoted(dir / "bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("1 lines for 3 images"), std::string::npos) << bad.output;
}

TEST(WrinklesRealData, IctPosesFitAndHeldOutScores) {
  FACEWARP_REQUIRE_DATA("ict/expressions/browInnerUp_L.obj.gz");
  auto dir = test::temporary_dir();
  test::link_ict_expressions(dir, {"browInnerUp_L", "browOuterUp_L", "browDown_L", "eyeSquint_L", "cheekSquint_L",
                                   "cheekRaiser_L", "mouthSmile_L", "mouthDimple_L", "noseSneer_L", "mouthFrown_L"});
  // The expressions judged are the ICT scene's examples: the wrinkle model is fitted to the deformer alone.
  const auto scene = quoted(test::ict_scene_without_examples(dir));
  auto poses = run("wrinkles poses " + scene + " --expressions " + quoted(dir / "expressions") + " --out " +
                   quoted(dir / "poses") + " --size 128");
  ASSERT_EQ(poses.exit_code, 0) << poses.output;
  auto set = load_pose_set(dir / "poses/poses.json");
  ASSERT_TRUE(set.ok()) << set.error().message;
  EXPECT_EQ(set->poses.size(), 10u);
  EXPECT_FALSE(set->projected_uvs);
  // The expression's normals relative to the warp: mostly (0, 0, 1), with real differences.
  auto map = load_float_image(dir / "poses/browInnerUp_L.exr");
  ASSERT_TRUE(map.ok());
  double largest_tilt = 0.0;
  for (size_t i = 0; i < map->values.size(); i += 3)
    largest_tilt = std::max(largest_tilt, std::hypot(double{map->values[i]}, double{map->values[i + 1]}));
  EXPECT_GT(largest_tilt, 0.05);

  auto fit = run("wrinkles fit " + scene + " --poses " + quoted(dir / "poses/poses.json") + " --out " +
                 quoted(dir / "model") + " --hold-out eyeSquint_L,mouthSmile_L --max-degree 2");
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  for (const char* name : {"wrinkle_model.json", "coefficients_0.exr", "coefficients_0.png", "degrees.csv",
                           "degrees.png", "evaluation.md", "compare_mouthSmile_L.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "model" / name)) << name;
  auto text = read_file(dir / "model/evaluation.json");
  ASSERT_TRUE(text.ok());
  auto evaluation = nlohmann::json::parse(*text);
  EXPECT_EQ(evaluation["format"], "facewarp-wrinkle-evaluation");
  EXPECT_EQ(evaluation["version"], 1);
  const auto& scores = evaluation["poses"];
  ASSERT_EQ(scores.size(), 2u);
  for (const auto& score : scores) {
    double warp = score["warp_degrees"], wrinkles = score["wrinkles_degrees"];
    EXPECT_GT(warp, 0.1) << score.dump();
    // On poses it never saw, the model must not make the warp's normals worse.
    EXPECT_LT(wrinkles, warp * 1.02) << score.dump();
  }
  auto bad = run("wrinkles fit " + scene + " --poses " + quoted(dir / "poses/poses.json") + " --out " +
                 quoted(dir / "bad") + " --hold-out noSuchPose");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("no pose named 'noSuchPose'"), std::string::npos) << bad.output;
}

// Fitted without a whole family of expressions and judged on it, the guarded model makes none of them
// worse than the warp alone by more than 1 %, where the report's unguarded fit does.
TEST(WrinklesRealData, HeldOutFamiliesGetNoWorse) {
  FACEWARP_REQUIRE_DATA("ict/expressions/browInnerUp_L.obj.gz");
  auto dir = test::temporary_dir();
  // The expressions judged are the ICT scene's examples: the wrinkle model is fitted to the deformer alone.
  const auto scene = quoted(test::ict_scene_without_examples(dir));
  auto poses = run("wrinkles poses " + scene + " --expressions " + quoted(test::data_dir() / "ict/expressions") +
                   " --out " + quoted(dir / "poses") + " --size 128");
  ASSERT_EQ(poses.exit_code, 0) << poses.output;
  // The worst held-out pose's ratio (warp + wrinkles over warp alone), and the fit's record.
  auto worst_ratio = [&](const std::string& name, const std::string& family, const std::string& options,
                         nlohmann::json* fit = nullptr) {
    auto result = run("wrinkles fit " + scene + " --poses " + quoted(dir / "poses/poses.json") + " --out " +
                      quoted(dir / name) + " --degrees 1,1,1 --hold-out " + family + " " + options);
    EXPECT_EQ(result.exit_code, 0) << result.output;
    auto text = read_file(dir / name / "evaluation.json");
    if (!text) return 1e9;
    double worst = 0.0;
    const nlohmann::json evaluation = nlohmann::json::parse(*text);
    for (const auto& score : evaluation["poses"])
      worst = std::max(worst, score["wrinkles_degrees"].get<double>() / score["warp_degrees"].get<double>());
    if (fit) *fit = nlohmann::json::parse(*read_file(dir / name / "wrinkle_model.json"))["fit"];
    return worst;
  };
  const std::string brows = "browDown_L,browInnerUp_L,browOuterUp_L";
  const std::string mouth =
      "mouthClose,mouthDimple_L,mouthFrown_L,mouthFunnel,mouthLowerDown_L,mouthPress_L,mouthPucker,mouthRollLower,"
      "mouthShrugUpper,mouthSmile_L,mouthStretch_L,mouthUpperUp_L";
  const std::string eyes = "eyeBlink_L,eyeLookDown_L,eyeLookIn_L,eyeLookOut_L,eyeLookUp_L,eyeWide_L,PupilDilate_L";
  nlohmann::json fit;
  const double brow_ratio = worst_ratio("brows", brows, "", &fit);
  EXPECT_LE(brow_ratio, 1.01);
  EXPECT_EQ(fit["chosen_by"], "leave-one-pose-out cross-validation");
  EXPECT_LT(fit["modelled_texels"].get<double>(), fit["texels"].get<double>());
  EXPECT_LE(worst_ratio("mouth", mouth, ""), 1.01);
  EXPECT_LE(worst_ratio("eyes", eyes, ""), 1.01);
  // The report's model, per texel and unguarded, extrapolates onto the brows it never saw.
  EXPECT_GT(worst_ratio("brows_unguarded", brows, "--fade 0 --regularisation 3 --window 0"), 1.05);
}

}  // namespace
}  // namespace facewarp
