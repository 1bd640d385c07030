// The GPU deformer against the CPU one: on every frame of the default take and on the ICT head driven
// by its own expression shapes, positions read back from the vertex shader agree to 1e-5 of the
// bounding diagonal and normals to 0.01°; the per-frame upload does not grow with the vertex count.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "geometry/bids_deformer.h"
#include "geometry/mesh_io.h"
#include "gpu/gpu_deformer.h"
#include "gpu_test_support.h"
#include "test_support.h"

namespace facewarp {
namespace {

struct Agreement {
  double position = 0.0;  // largest distance / bounding diagonal
  double normal_degrees = 0.0;
};

Agreement compare(const BidsDeformer& cpu, GpuDeformer& gpu, double diagonal) {
  std::vector<glm::dvec3> positions, normals;
  gpu.read_back(positions, normals);
  Agreement worst;
  for (size_t v = 0; v < positions.size(); ++v) {
    worst.position = std::max(worst.position, glm::length(positions[v] - cpu.positions()[v]) / diagonal);
    worst.normal_degrees = std::max(worst.normal_degrees, test::angle_degrees(normals[v], cpu.normals()[v]));
  }
  return worst;
}

// The worst agreement over every frame of a take, recorded as test properties.
Agreement worst_over(const std::vector<std::vector<glm::dvec3>>& frames, BidsDeformer& cpu, GpuDeformer& gpu,
                     double diagonal) {
  Agreement worst;
  for (const auto& frame : frames) {
    cpu.deform(frame);
    gpu.deform(frame);
    Agreement a = compare(cpu, gpu, diagonal);
    worst.position = std::max(worst.position, a.position);
    worst.normal_degrees = std::max(worst.normal_degrees, a.normal_degrees);
  }
  ::testing::Test::RecordProperty("max_position_error_per_diagonal", fmt::format("{:.3g}", worst.position));
  ::testing::Test::RecordProperty("max_normal_error_degrees", fmt::format("{:.3g}", worst.normal_degrees));
  return worst;
}

TEST(GpuDeformer, AgreesWithTheCpuOnEveryFrameOfTheDefaultTake) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  auto animation = load_scene_animation(pipeline.scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  BidsDeformer cpu(pipeline.surface->surface, pipeline.binding->binding, pipeline.mesh, pipeline.surface->offsets, 2);
  auto gpu = GpuDeformer::create(pipeline.mesh, pipeline.surface->surface, pipeline.binding->binding,
                                 pipeline.surface->offsets);
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  double diagonal = pipeline.mesh.bounding_diagonal();
  Agreement worst = worst_over(animation->take.frames, cpu, **gpu, diagonal);
  EXPECT_EQ(animation->frame_count(), 144);
  EXPECT_LE(worst.position, 1e-5);
  EXPECT_LE(worst.normal_degrees, 0.01);
}

TEST(GpuDeformer, AgreesWithTheCpuOnTheIctHead) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/ict_neutral.json");
  BidsDeformer cpu(pipeline.surface->surface, pipeline.binding->binding, pipeline.mesh, pipeline.surface->offsets, 2);
  auto gpu = GpuDeformer::create(pipeline.mesh, pipeline.surface->surface, pipeline.binding->binding,
                                 pipeline.surface->offsets);
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  double diagonal = pipeline.mesh.bounding_diagonal();
  // The take: the rest pose, then the markers of each expression shape.
  std::vector<std::vector<glm::dvec3>> frames{pipeline.topology.markers.positions};
  for (const char* name : {"jawOpen", "mouthSmile_L", "browInnerUp_L", "eyeBlink_L", "mouthFunnel", "cheekPuff_L",
                           "mouthPucker", "jawLeft", "noseSneer_L", "mouthPress_L"}) {
    auto shape = load_mesh(test::data_dir() / "ict/expressions" / (std::string(name) + ".obj.gz"));
    ASSERT_TRUE(shape.ok()) << shape.error().message;
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(*shape, p));
    frames.push_back(std::move(markers));
  }
  Agreement worst = worst_over(frames, cpu, **gpu, diagonal);
  EXPECT_LE(worst.position, 1e-5);
  EXPECT_LE(worst.normal_degrees, 0.01);
}

TEST(GpuDeformer, UploadPerFrameDoesNotDependOnTheVertexCount) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  Mesh dense = subdivide_midpoint(pipeline.mesh);
  size_t bytes[2];
  for (int k = 0; k < 2; ++k) {
    const Mesh& mesh = k == 0 ? pipeline.mesh : dense;
    auto input = scene_bind_input(pipeline.scene, mesh, pipeline.topology);
    Binding binding = bind(mesh, pipeline.surface->surface, input);
    auto gpu = GpuDeformer::create(mesh, pipeline.surface->surface, binding, pipeline.surface->offsets);
    ASSERT_TRUE(gpu.ok()) << gpu.error().message;
    (*gpu)->deform(pipeline.topology.markers.positions);
    bytes[k] = (*gpu)->last_upload_bytes();
  }
  size_t patches = pipeline.surface->surface.micro_patches().size();
  EXPECT_EQ(bytes[0], bytes[1]);
  EXPECT_EQ(bytes[0], patches * 10 * 16 + 12 * 4);
}

}  // namespace
}  // namespace facewarp
