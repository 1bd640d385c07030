// The wrinkle tier on the GPU against the CPU: the vertex shader's skin strain (read back by
// transform feedback) equals geometry/strain.h's on every frame of the default take and on ICT
// expressions; the fragment shader's wrinkle normals, rasterised in UV space texel for pixel, equal
// the CPU model's per texel; the compression mode draws the CPU's Fig. 8 colours; wrinkles switch off.
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_wrinkles.h"
#include "geometry/bids_deformer.h"
#include "geometry/mesh_io.h"
#include "gpu/gpu_deformer.h"
#include "gpu/renderer.h"
#include "gpu_test_support.h"
#include "test_support.h"

namespace facewarp {
namespace {

struct StrainAgreement {
  double largest = 0.0;     // largest |component| on the CPU over the take
  double difference = 0.0;  // largest |GPU − CPU| of a component

  void add(const std::vector<TextureStrain>& expected, const std::vector<TextureStrain>& actual) {
    for (size_t v = 0; v < expected.size(); ++v) {
      const TextureStrain &e = expected[v], &a = actual[v];
      largest = std::max({largest, std::abs(e.ss), std::abs(e.tt), std::abs(e.st)});
      difference = std::max({difference, std::abs(a.ss - e.ss), std::abs(a.tt - e.tt), std::abs(a.st - e.st)});
    }
  }
};

StrainAgreement compare_strains(const ScenePipeline& pipeline, const WrinkleSpace& space,
                                const std::vector<std::vector<glm::dvec3>>& frames, const StrainOptions& options) {
  const ControlSurface& rest = pipeline.surface->surface;
  const Binding& binding = pipeline.binding->binding;
  BidsDeformer cpu(rest, binding, space.mesh, pipeline.surface->offsets, 2);
  auto gpu = GpuDeformer::create(space.mesh, rest, binding, pipeline.surface->offsets);
  if (!gpu) throw std::runtime_error(gpu.error().message);
  (*gpu)->set_texture_directions(space.directions);
  (*gpu)->set_strain_options(options);
  StrainAgreement result;
  std::vector<TextureStrain> expected, actual;
  std::vector<glm::dvec3> positions, normals;
  for (const auto& frame : frames) {
    cpu.deform(frame);
    (*gpu)->deform(frame);
    vertex_strains(rest, cpu.surface(), binding, space.directions, options, expected);
    (*gpu)->read_back(positions, normals, &actual);
    result.add(expected, actual);
  }
  return result;
}

TEST(GpuStrain, AgreesWithTheCpuOnEveryFrameOfTheDefaultTake) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  auto animation = load_scene_animation(pipeline.scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  WrinkleSpace space = make_wrinkle_space(pipeline, 16);
  StrainAgreement green = compare_strains(pipeline, space, animation->take.frames, {});
  ::testing::Test::RecordProperty("largest_strain", fmt::format("{:.3g}", green.largest));
  ::testing::Test::RecordProperty("max_strain_difference", fmt::format("{:.3g}", green.difference));
  EXPECT_GT(green.largest, 0.05);  // the smile compresses the cheeks
  EXPECT_LE(green.difference, 5e-6);
  // The linear measure and the unclamped tensor (stretch too), on a few frames.
  std::vector<std::vector<glm::dvec3>> some{animation->take.frames[25], animation->take.frames[50],
                                            animation->take.frames[100]};
  StrainAgreement linear = compare_strains(pipeline, space, some, {StrainMeasure::linear, false});
  EXPECT_GT(linear.largest, 0.05);
  EXPECT_LE(linear.difference, 5e-6);
}

// The shell's field as the strain while BIDS (in the vertex shader) or RBF (uploaded from the CPU) places
// the vertices: the vertex shader's strain equals bake_pose's with the same warp.
TEST(GpuStrain, ShellFieldUnderOtherDeformersAgreesWithTheCpu) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  auto animation = load_scene_animation(pipeline.scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  WrinkleSpace space = make_wrinkle_space(pipeline, 16);
  for (DeformerKind kind : {DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    auto warp = make_wrinkle_warp(pipeline, DeformerSpec{kind});
    ASSERT_TRUE(warp.ok()) << warp.error().message;
    auto gpu = GpuDeformer::create(space.mesh, pipeline.surface->surface, pipeline.binding->binding,
                                   pipeline.surface->offsets);
    ASSERT_TRUE(gpu.ok()) << gpu.error().message;
    (*gpu)->set_texture_directions(space.directions);
    (*gpu)->attach_shell(*warp->shell(), space.derivatives);
    StrainAgreement agreement;
    std::vector<TextureStrain> actual;
    std::vector<glm::dvec3> positions, normals;
    for (int frame : {25, 50, 100}) {
      const auto& markers = animation->take.frames[frame];
      if (kind == DeformerKind::bids)
        (*gpu)->deform(markers);
      else
        (*gpu)->upload_deformed(*warp->deformer, markers, space.derivatives);
      (*gpu)->read_back(positions, normals, &actual);
      agreement.add(bake_pose(space, *warp, markers).vertex_strain, actual);
    }
    ::testing::Test::RecordProperty(std::string("max_strain_difference_") + to_string(kind),
                                    fmt::format("{:.3g}", agreement.difference));
    EXPECT_GT(agreement.largest, 0.05);
    EXPECT_LE(agreement.difference, 5e-6);
  }
}

TEST(GpuStrain, AgreesWithTheCpuOnIctExpressions) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/ict_neutral.json");
  WrinkleSpace space = make_wrinkle_space(pipeline, 16);
  std::vector<std::vector<glm::dvec3>> frames;
  for (const char* name : {"jawOpen", "mouthSmile_L", "browDown_L", "eyeSquint_L", "mouthPucker", "noseSneer_L"}) {
    auto shape = load_mesh(test::data_dir() / "ict/expressions" / (std::string(name) + ".obj.gz"));
    ASSERT_TRUE(shape.ok()) << shape.error().message;
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(*shape, p));
    frames.push_back(std::move(markers));
  }
  StrainAgreement green = compare_strains(pipeline, space, frames, {});
  ::testing::Test::RecordProperty("largest_strain", fmt::format("{:.3g}", green.largest));
  ::testing::Test::RecordProperty("max_strain_difference", fmt::format("{:.3g}", green.difference));
  EXPECT_GT(green.largest, 0.05);
  EXPECT_LE(green.difference, 5e-6);
}

// A model with random coefficients per texel: any mix-up of layers, channels or terms shows.
WrinkleModel random_model(int size, const WrinkleDegrees& degrees, unsigned seed) {
  WrinkleModel model;
  model.width = model.height = size;
  model.degrees = degrees;
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> coefficient(-4.0f, 4.0f);
  model.coefficients.resize(static_cast<size_t>(size) * size * 2 * degrees.terms());
  for (float& c : model.coefficients) c = coefficient(random);
  return model;
}

// The default scene's frame 50 (a smile) on the GPU and the CPU, in UV space at the model's size.
struct TextureSpaceRender {
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  static constexpr int size = 128;
  WrinkleSpace space = make_wrinkle_space(pipeline, size);
  std::vector<glm::dvec3> markers;
  std::unique_ptr<GpuDeformer> gpu;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<OffscreenTarget> target;
  RenderSettings settings;

  TextureSpaceRender(bool float_colour) {
    auto animation = load_scene_animation(pipeline.scene);
    if (!animation) throw std::runtime_error(animation.error().message);
    markers = animation->take.frames[50];
    auto created = GpuDeformer::create(space.mesh, pipeline.surface->surface, pipeline.binding->binding,
                                       pipeline.surface->offsets);
    if (!created) throw std::runtime_error(created.error().message);
    gpu = std::move(*created);
    gpu->set_texture_directions(space.directions);
    gpu->deform(markers);
    auto made = Renderer::create(*gpu);
    if (!made) throw std::runtime_error(made.error().message);
    renderer = std::move(*made);
    renderer->set_texture_space_triangles(space.triangles);
    auto offscreen = OffscreenTarget::create(size, size, 1, float_colour);
    if (!offscreen) throw std::runtime_error(offscreen.error().message);
    target = std::move(*offscreen);
    settings.width = settings.height = size;
    settings.texture_space = true;
  }
  // The texels the comparison covers: inside a triangle that follows S fully.
  bool compared(size_t texel) const { return space.scored[texel] && space.coverage.inside[texel]; }
  PoseBake cpu_pose() const {
    // BIDS on both sides, its strain that of S'.
    WrinkleWarp cpu;
    cpu.deformer = std::make_unique<BidsDeformer>(pipeline.surface->surface, pipeline.binding->binding, space.mesh,
                                                  pipeline.surface->offsets, 2);
    return bake_pose(space, cpu, markers);
  }
};

using test::angle_degrees;

// Random strain boxes for the guard, against the pose's strains: about a third of the texels inside
// their box, a third fading beyond it, a sixth beyond the fade and a sixth with no model.
void add_random_guard(WrinkleModel& model, const PoseBake& pose, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const size_t texels = static_cast<size_t>(model.width) * model.height;
  model.fade = 0.5f;
  model.ranges.assign(texels * 6, 0.0f);
  for (size_t texel = 0; texel < texels; ++texel) {
    double kind = unit(random);
    if (kind < 1.0 / 6.0) continue;  // no model
    const double strain[3] = {pose.strain[3 * texel], pose.strain[3 * texel + 1], pose.strain[3 * texel + 2]};
    // The box spans the strain scaled by `reach`: > 1 contains it, < 1 leaves it outside.
    double reach = kind < 0.5 ? 1.2 + unit(random) : (kind < 5.0 / 6.0 ? 0.75 + 0.2 * unit(random) : 0.2);
    for (int c = 0; c < 3; ++c) {
      double edge = reach * strain[c], margin = 0.01 + 0.02 * unit(random);
      model.ranges[texel * 6 + c] = static_cast<float>(std::min(0.0, edge) - (strain[c] < 0.0 ? 0.0 : margin));
      model.ranges[texel * 6 + 3 + c] = static_cast<float>(std::max(0.0, edge) + (strain[c] > 0.0 ? 0.0 : margin));
    }
  }
}

// The GPU's wrinkle normals rasterised texel for pixel against WrinkleModel::normal in the CPU's frame.
void expect_gpu_normals_equal_the_cpu(TextureSpaceRender& render, const PoseBake& pose, const WrinkleModel& model,
                                      double minimum_mean_tilt) {
  render.renderer->set_wrinkle_model(&model);
  render.settings.shading = Shading::normals;
  double worst = 0.0, sum = 0.0, mean_tilt = 0.0, worst_without = 0.0;
  size_t count = 0;
  for (bool wrinkles : {true, false}) {
    render.settings.wrinkles = wrinkles;
    render.target->bind();
    render.renderer->draw(render.settings);
    RgbaFloatImage image = render.target->read_float();
    for (size_t texel = 0; texel < render.space.scored.size(); ++texel) {
      if (!render.compared(texel)) continue;
      const float* p = &image.pixels[4 * texel];
      glm::dvec3 gpu_normal(2.0 * p[0] - 1.0, 2.0 * p[1] - 1.0, 2.0 * p[2] - 1.0);
      glm::dvec3 t(pose.tangent[texel]), b(pose.bitangent[texel]), n(pose.normal[texel]);
      if (!wrinkles) {
        worst_without = std::max(worst_without, angle_degrees(gpu_normal, n));
        continue;
      }
      glm::dvec3 m =
          model.normal(texel, {pose.strain[3 * texel], pose.strain[3 * texel + 1], pose.strain[3 * texel + 2]});
      glm::dvec3 cpu_normal = m.x * t + m.y * b + m.z * n;
      double angle = angle_degrees(gpu_normal, cpu_normal);
      worst = std::max(worst, angle);
      sum += angle;
      mean_tilt += angle_degrees(cpu_normal, n);
      ++count;
    }
  }
  ASSERT_GT(count, 2000u);
  mean_tilt /= static_cast<double>(count);
  ::testing::Test::RecordProperty("texels", static_cast<int>(count));
  ::testing::Test::RecordProperty("max_angle_degrees", fmt::format("{:.3g}", worst));
  ::testing::Test::RecordProperty("mean_angle_degrees", fmt::format("{:.3g}", sum / static_cast<double>(count)));
  ::testing::Test::RecordProperty("mean_wrinkle_tilt_degrees", fmt::format("{:.3g}", mean_tilt));
  EXPECT_GT(mean_tilt, minimum_mean_tilt);  // the model tilts the normals a lot: the agreement is not trivial
  EXPECT_LE(worst, 0.01);
  EXPECT_LE(sum / static_cast<double>(count), 0.001);
  // Off: the interpolated normal of the warp.
  EXPECT_LE(worst_without, 0.01);
}

TEST(GpuWrinkles, TextureSpaceNormalsEqualTheCpuModelPerTexel) {
  test::gl_context();
  TextureSpaceRender render(true);
  PoseBake pose = render.cpu_pose();
  // 5 terms: 10 coefficients in 3 textures, the last half used.
  expect_gpu_normals_equal_the_cpu(render, pose, random_model(render.size, {2, 1, 2}, 7), 3.0);
}

TEST(GpuWrinkles, GuardedNormalsEqualTheCpuModelPerTexel) {
  test::gl_context();
  TextureSpaceRender render(true);
  PoseBake pose = render.cpu_pose();
  WrinkleModel model = random_model(render.size, {2, 1, 2}, 11);
  add_random_guard(model, pose, 5);
  // Every part of the guard is exercised: tilts at full strength, fading and faded out, no model.
  size_t full = 0, fading = 0, faded = 0, none = 0;
  WrinkleModel unguarded = model;
  unguarded.ranges.clear();
  for (size_t texel = 0; texel < render.space.scored.size(); ++texel) {
    if (!render.compared(texel)) continue;
    const float* box = &model.ranges[texel * 6];
    TextureStrain s{pose.strain[3 * texel], pose.strain[3 * texel + 1], pose.strain[3 * texel + 2]};
    double strength = glm::length(model.tilt(texel, s));
    bool inside =
        s.ss >= box[0] && s.ss <= box[3] && s.tt >= box[1] && s.tt <= box[4] && s.st >= box[2] && s.st <= box[5];
    if (box[3] == box[0] && box[4] == box[1] && box[5] == box[2])
      ++none;
    else if (inside)
      full += std::abs(strength - glm::length(unguarded.tilt(texel, s))) < 1e-9;
    else if (strength > 0.0)
      ++fading;
    else
      ++faded;
  }
  ::testing::Test::RecordProperty("full", static_cast<int>(full));
  ::testing::Test::RecordProperty("fading", static_cast<int>(fading));
  ::testing::Test::RecordProperty("faded", static_cast<int>(faded));
  ::testing::Test::RecordProperty("no_model", static_cast<int>(none));
  for (size_t n : {full, fading, faded, none}) EXPECT_GT(n, 200u);
  expect_gpu_normals_equal_the_cpu(render, pose, model, 1.0);
}

TEST(GpuWrinkles, CompressionModeDrawsTheCpuColours) {
  test::gl_context();
  TextureSpaceRender render(false);
  PoseBake pose = render.cpu_pose();
  render.settings.shading = Shading::compression;
  render.target->bind();
  render.renderer->draw(render.settings);
  RgbaImage image = render.target->read();
  int worst = 0;
  size_t compressed = 0;
  for (size_t texel = 0; texel < render.space.scored.size(); ++texel) {
    if (!render.compared(texel)) continue;
    double ss = pose.strain[3 * texel], tt = pose.strain[3 * texel + 1], shear = 0.5 * pose.strain[3 * texel + 2];
    double smallest = 0.5 * (ss + tt) - std::hypot(0.5 * (ss - tt), shear);
    compressed += smallest < -0.02;
    auto expected = ramp_colour(std::max(0.0, -smallest) / 0.2);
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(int{image.pixels[4 * texel + k]} - expected[k]));
  }
  EXPECT_GT(compressed, 100u);
  EXPECT_LE(worst, 2);
}

TEST(GpuWrinkles, SwitchOnAndOffInTheSkinRender) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  WrinkleSpace space = make_wrinkle_space(pipeline, 16);
  auto gpu =
      GpuDeformer::create(space.mesh, pipeline.surface->surface, pipeline.binding->binding, pipeline.surface->offsets);
  ASSERT_TRUE(gpu.ok());
  (*gpu)->set_texture_directions(space.directions);
  auto animation = load_scene_animation(pipeline.scene);
  ASSERT_TRUE(animation.ok());
  auto renderer = Renderer::create(**gpu);
  ASSERT_TRUE(renderer.ok());
  WrinkleModel model = random_model(64, {1, 1, 1}, 3);
  (*renderer)->set_wrinkle_model(&model);
  auto target = OffscreenTarget::create(160, 160);
  ASSERT_TRUE(target.ok());
  RenderSettings settings;
  settings.width = settings.height = 160;
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const auto& p : pipeline.mesh.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  settings.camera.frame((lo + hi) / 2.0, glm::length(hi - lo) / 2.0, 1.0);
  auto draw = [&](bool wrinkles, int frame) {
    settings.wrinkles = wrinkles;
    (*gpu)->deform(frame < 0 ? pipeline.topology.markers.positions : animation->take.frames[frame]);
    (**target).bind();
    (*renderer)->draw(settings);
    return (**target).read().pixels;
  };
  // At rest there is no strain: the model adds nothing. In the smile it does, unless switched off.
  EXPECT_EQ(draw(true, -1), draw(false, -1));
  auto on = draw(true, 50), off = draw(false, 50);
  size_t differing = 0;
  for (size_t i = 0; i < on.size(); i += 4)
    differing += std::abs(int{on[i]} - int{off[i]}) > 8 || std::abs(int{on[i + 1]} - int{off[i + 1]}) > 8;
  EXPECT_GT(differing, 200u);
  (*renderer)->set_wrinkle_model(nullptr);
  EXPECT_EQ(draw(true, 50), off);
}

}  // namespace
}  // namespace facewarp
