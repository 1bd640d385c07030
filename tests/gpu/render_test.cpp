// Rendered images of fixed scenes against stored references (tests/gpu/references, compared as
// tests/reference_images.h says), and overlays that show what they claim.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_binding.h"
#include "gpu/gpu_timer.h"
#include "gpu_test_support.h"
#include "reference_images.h"
#include "scene_gpu/gpu_scene.h"
#include "test_support.h"

namespace facewarp {
namespace {

constexpr int channel_tolerance = 12;
constexpr double max_differing_share = 0.005;

const ScenePipeline& default_pipeline() {
  static ScenePipeline pipeline = [] {
    auto loaded = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
    if (!loaded) throw std::runtime_error(loaded.error().message);
    return std::move(*loaded);
  }();
  return pipeline;
}

struct Rendered {
  GpuScene scene;
  RenderSettings settings;
  RgbaImage image;
};

// The default head at `frame` of its take, 320×320 from the scene's camera.
Rendered render_default(int frame, const std::string& overlays, Shading shading = Shading::skin) {
  test::gl_context();
  const ScenePipeline& pipeline = default_pipeline();
  auto gpu = make_gpu_scene(pipeline);
  if (!gpu) throw std::runtime_error(gpu.error().message);
  Rendered r{std::move(*gpu), {}, {}};
  r.settings.width = r.settings.height = 320;
  r.settings.camera = scene_camera(pipeline, 1.0);
  r.settings.shading = shading;
  if (auto applied = apply_overlay_list(overlays, pipeline, r.scene, r.settings); !applied)
    throw std::runtime_error(applied.error().message);
  auto animation = load_scene_animation(pipeline.scene);
  if (!animation) throw std::runtime_error(animation.error().message);
  r.scene.deformer->deform(animation->take.frames.at(frame));
  auto target = OffscreenTarget::create(r.settings.width, r.settings.height);
  if (!target) throw std::runtime_error(target.error().message);
  (*target)->bind();
  r.scene.renderer->draw(r.settings);
  r.image = (*target)->read();
  return r;
}

void expect_matches_reference(const RgbaImage& image, const std::string& name) {
  auto rendered = std::filesystem::temp_directory_path() / ("facewarp-render-" + name + ".png");
  ASSERT_TRUE(save_png(rendered, image).ok());
  test::expect_png_matches_reference(rendered, test::source_dir() / "tests/gpu/references" / (name + ".png"),
                                     channel_tolerance, max_differing_share);
}

// Where a scene point lands in the image (pixel x, y from the top left).
glm::dvec2 project(const Rendered& r, const glm::dvec3& p) {
  glm::dvec4 clip = r.scene.renderer->view_projection(r.settings) * glm::dvec4(p, 1.0);
  glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  return {(ndc.x + 1.0) / 2.0 * r.settings.width, (1.0 - ndc.y) / 2.0 * r.settings.height};
}

TEST(Render, RestPoseSkinMatchesTheReference) {
  expect_matches_reference(render_default(0, "").image, "default_rest");
}

TEST(Render, SmileFrameMatchesTheReference) {
  expect_matches_reference(render_default(70, "").image, "default_frame70");
}

TEST(Render, OverlaysMatchTheReference) {
  expect_matches_reference(render_default(70, "markers,polyhedron,patches").image, "default_overlays");
}

TEST(Render, BindingColoursMatchTheReference) {
  expect_matches_reference(render_default(0, "binding,singular").image, "default_binding");
}

TEST(Render, MarkersAreDrawnWhereTheyAre) {
  Rendered r = render_default(70, "markers");
  const auto& markers = r.scene.deformer->surface().positions();
  int checked = 0;
  for (int m = 0; m < r.scene.deformer->surface().mesh().marker_count; ++m) {
    glm::dvec2 pixel = project(r, markers[m]);
    int x = static_cast<int>(pixel.x), y = static_cast<int>(pixel.y);
    if (x < 0 || y < 0 || x >= r.image.width || y >= r.image.height) continue;
    auto c = r.image.at(x, y);
    glm::vec4 expected = r.settings.marker_colour * 255.0f;
    EXPECT_NEAR(c[0], expected.r, 3) << "marker " << m;
    EXPECT_NEAR(c[1], expected.g, 3) << "marker " << m;
    EXPECT_NEAR(c[2], expected.b, 3) << "marker " << m;
    ++checked;
  }
  EXPECT_GT(checked, 60);
}

TEST(Render, WithoutOverlaysNoPixelHasTheMarkerColour) {
  Rendered r = render_default(70, "");
  glm::vec4 marker = r.settings.marker_colour * 255.0f;
  for (int y = 0; y < r.image.height; ++y)
    for (int x = 0; x < r.image.width; ++x) {
      auto c = r.image.at(x, y);
      ASSERT_FALSE(std::abs(c[0] - marker.r) < 4 && std::abs(c[1] - marker.g) < 4 && std::abs(c[2] - marker.b) < 4)
          << "pixel " << x << ", " << y;
    }
}

TEST(Render, BindingColoursShowTheStatus) {
  Rendered r = render_default(0, "binding");
  const ScenePipeline& pipeline = default_pipeline();
  // At vertices facing the camera, the pixel's chromaticity is the vertex's status colour (shading
  // scales all three channels alike).
  auto colours = binding_colours(pipeline.binding->binding);
  auto normals = vertex_normals(pipeline.mesh);
  glm::dvec3 eye = r.settings.camera.eye();
  int checked = 0, matching = 0;
  for (size_t v = 0; v < pipeline.mesh.positions.size(); v += 3) {
    const glm::dvec3& p = pipeline.mesh.positions[v];
    if (glm::dot(normals[v], glm::normalize(eye - p)) < 0.6) continue;
    glm::dvec2 pixel = project(r, p);
    auto c = r.image.at(static_cast<int>(pixel.x), static_cast<int>(pixel.y));
    glm::dvec3 seen(c[0], c[1], c[2]), expected(colours[v][0], colours[v][1], colours[v][2]);
    ++checked;
    matching += glm::dot(glm::normalize(seen), glm::normalize(expected)) > 0.99;
  }
  EXPECT_GT(checked, 500);
  EXPECT_GT(matching, 0.9 * checked);
}

// A flat normal map ((0, 0, 1) in tangent space) and a diffuse texture of the skin colour change
// nothing; a tilted normal map does.
TEST(Render, FlatTexturesLeaveTheImageUnchanged) {
  Rendered plain = render_default(70, "");
  auto textured = [&](std::array<uint8_t, 4> diffuse, std::array<uint8_t, 4> normal) {
    test::gl_context();
    auto gpu = make_gpu_scene(default_pipeline());
    EXPECT_TRUE(gpu.ok());
    RgbaImage d{8, 8, {}}, n{8, 8, {}};
    for (int i = 0; i < 64; ++i) {
      d.pixels.insert(d.pixels.end(), diffuse.begin(), diffuse.end());
      n.pixels.insert(n.pixels.end(), normal.begin(), normal.end());
    }
    gpu->renderer->set_textures(&d, &n);
    gpu->deformer->deform(load_scene_animation(default_pipeline().scene)->take.frames.at(70));
    auto target = OffscreenTarget::create(plain.settings.width, plain.settings.height);
    (*target)->bind();
    gpu->renderer->draw(plain.settings);
    return (*target)->read();
  };
  // sRGB of the linear skin albedo.
  auto srgb = [](float linear) { return static_cast<uint8_t>(std::lround(255.0 * std::pow(linear, 1.0 / 2.2))); };
  glm::vec3 albedo = plain.settings.skin_albedo;
  std::array<uint8_t, 4> skin{srgb(albedo.r), srgb(albedo.g), srgb(albedo.b), 255};
  auto count_differences = [&](const RgbaImage& image) {
    int differing = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x)
        for (int k = 0; k < 3; ++k) differing += std::abs(image.at(x, y)[k] - plain.image.at(x, y)[k]) > 3;
    return differing;
  };
  EXPECT_LT(count_differences(textured(skin, {128, 128, 255, 255})), 50);
  EXPECT_GT(count_differences(textured(skin, {200, 128, 220, 255})), 5000);
}

}  // namespace
}  // namespace facewarp

namespace facewarp {
namespace {

// Timer queries: results arrive frames later without the CPU waiting; once the GPU has finished,
// the most recent draw's time is positive and no longer than the wall time around it.
TEST(GpuTimer, ReportsTheTimeOfFinishedDraws) {
  Rendered r = render_default(10, "");
  auto target = OffscreenTarget::create(r.settings.width, r.settings.height);
  ASSERT_TRUE(target.ok());
  (*target)->bind();
  GpuTimer timer;
  EXPECT_EQ(timer.last_ms(), 0.0);
  double wall_ms = 0.0;
  for (int frame = 0; frame < 3; ++frame) {
    auto start = std::chrono::steady_clock::now();
    timer.begin();
    r.scene.renderer->draw(r.settings);
    timer.end();
    test::gl_context().finish();
    wall_ms =
        std::max(wall_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  timer.begin();  // collects the finished results
  timer.end();
  EXPECT_GT(timer.last_ms(), 0.0);
  EXPECT_LE(timer.last_ms(), wall_ms);
}

}  // namespace
}  // namespace facewarp
