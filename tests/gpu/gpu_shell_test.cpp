// The thin shell in the vertex shader against the CPU shell: positions, normals and the wrinkle
// model's strain read back by transform feedback agree on every frame of the default take and on the
// ICT head driven by its expression shapes; per frame only the markers' displacements and the rigid
// motion are uploaded (under 2 KB for 100 markers, whatever the vertex count).
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_deformer.h"
#include "geometry/mesh_io.h"
#include "geometry/piece_motions.h"
#include "geometry/shell_deformer.h"
#include "geometry/texture_space.h"
#include "gpu/gpu_deformer.h"
#include "gpu_test_support.h"
#include "scene_gpu/gpu_scene.h"
#include "test_support.h"

namespace facewarp {
namespace {

// The shell alone (the scene's pieces move on the CPU; the shader path is the region's).
std::unique_ptr<MeshDeformer> make_shell(const ScenePipeline& pipeline) {
  auto made = make_region_deformer(
      DeformerSpec{DeformerKind::shell},
      {pipeline.scene, pipeline.mesh, pipeline.topology, &*pipeline.surface, &pipeline.binding->binding}, 2);
  if (!made) throw std::runtime_error(made.error().message);
  return std::move(*made);
}

struct Agreement {
  double position = 0.0;  // largest distance / bounding diagonal
  double normal_degrees = 0.0;
  double strain = 0.0;  // largest strain component difference
  double largest_strain = 0.0;
};

// Every frame through the CPU shell and the GPU shell, the worst agreement recorded as test properties.
Agreement compare(const ScenePipeline& pipeline, const std::vector<std::vector<glm::dvec3>>& frames) {
  auto cpu = make_shell(pipeline);
  auto* shell = dynamic_cast<ShellDeformer*>(cpu.get());
  EXPECT_NE(shell, nullptr);
  auto gpu = GpuDeformer::create(pipeline.mesh, pipeline.surface->surface, pipeline.binding->binding,
                                 pipeline.surface->offsets);
  if (!gpu) throw std::runtime_error(gpu.error().message);
  const auto derivatives = vertex_texture_derivatives(pipeline.mesh);
  (*gpu)->attach_shell(*shell, derivatives);
  const double diagonal = pipeline.mesh.bounding_diagonal();
  Agreement worst;
  std::vector<glm::dvec3> positions, normals;
  std::vector<TextureStrain> strains, expected;
  std::vector<std::array<glm::dvec3, 2>> axes;
  for (const auto& frame : frames) {
    cpu->deform(frame);
    cpu->texture_frames(derivatives, (*gpu)->strain_options(), expected, axes);
    (*gpu)->deform_shell(frame);
    (*gpu)->read_back(positions, normals, &strains);
    for (size_t v = 0; v < positions.size(); ++v) {
      worst.position = std::max(worst.position, glm::distance(positions[v], cpu->positions()[v]) / diagonal);
      worst.normal_degrees = std::max(worst.normal_degrees, test::angle_degrees(normals[v], cpu->normals()[v]));
      const TextureStrain &g = strains[v], &c = expected[v];
      worst.strain = std::max({worst.strain, std::abs(g.ss - c.ss), std::abs(g.tt - c.tt), std::abs(g.st - c.st)});
      worst.largest_strain = std::max({worst.largest_strain, std::abs(c.ss), std::abs(c.tt), std::abs(c.st)});
    }
  }
  ::testing::Test::RecordProperty("max_position_error_per_diagonal", fmt::format("{:.3g}", worst.position));
  ::testing::Test::RecordProperty("max_normal_error_degrees", fmt::format("{:.3g}", worst.normal_degrees));
  ::testing::Test::RecordProperty("max_strain_difference", fmt::format("{:.3g}", worst.strain));
  ::testing::Test::RecordProperty("largest_strain", fmt::format("{:.3g}", worst.largest_strain));
  return worst;
}

TEST(GpuShell, AgreesWithTheCpuShellOnEveryFrameOfTheDefaultTake) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  auto animation = load_scene_animation(pipeline.scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  Agreement worst = compare(pipeline, animation->take.frames);
  EXPECT_LE(worst.position, 1e-5);
  EXPECT_LE(worst.normal_degrees, 0.01);
  EXPECT_GT(worst.largest_strain, 0.05);  // the take compresses the skin
  EXPECT_LE(worst.strain, 1e-4);
}

TEST(GpuShell, AgreesWithTheCpuShellOnTheIctHead) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/ict_neutral.json");
  std::vector<std::vector<glm::dvec3>> frames{pipeline.topology.markers.positions};
  for (const char* name : {"jawOpen", "mouthSmile_L", "browInnerUp_L", "eyeBlink_L", "mouthFunnel", "cheekPuff_L"}) {
    auto shape = load_mesh(test::data_dir() / "ict/expressions" / (std::string(name) + ".obj.gz"));
    ASSERT_TRUE(shape.ok()) << shape.error().message;
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(*shape, p));
    frames.push_back(std::move(markers));
  }
  Agreement worst = compare(pipeline, frames);
  EXPECT_LE(worst.position, 1e-5);
  EXPECT_LE(worst.normal_degrees, 0.01);
  EXPECT_GT(worst.largest_strain, 0.05);
  EXPECT_LE(worst.strain, 1e-4);
}

// A scene with pieces (the ICT head's teeth, gums, socket, eyes' pieces) plays on the GPU what the CPU
// deformer gives, whichever deformer it names: BIDS and the shell with the pieces in the vertex shader,
// RBF from the CPU.
TEST(GpuShell, ThePiecesMoveOnTheGpuAsOnTheCpu) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/ict_neutral.json");
  ASSERT_FALSE(pipeline.scene.pieces.empty());
  auto shape = load_mesh(test::data_dir() / "ict/expressions/jawOpen.obj.gz");
  ASSERT_TRUE(shape.ok()) << shape.error().message;
  std::vector<glm::dvec3> markers;
  for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(*shape, p));
  auto scene = make_gpu_scene(pipeline, false);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  const double diagonal = pipeline.mesh.bounding_diagonal();
  for (DeformerKind kind : {DeformerKind::shell, DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    ASSERT_TRUE(play_deformer(*scene, pipeline, DeformerSpec{kind}).ok());
    EXPECT_TRUE(scene->deformer->has_pieces());
    auto cpu = make_scene_deformer(pipeline, DeformerSpec{kind}, 2);
    ASSERT_TRUE(cpu.ok()) << cpu.error().message;
    (*cpu)->deform(markers);
    scene->deform(markers);
    std::vector<glm::dvec3> positions, normals;
    scene->deformer->read_back(positions, normals);
    const PieceMotions& pieces = *piece_motions(**cpu);
    double worst = 0.0, moved = 0.0, normal = 0.0;
    for (size_t v = 0; v < positions.size(); ++v)
      worst = std::max(worst, glm::distance(positions[v], (*cpu)->positions()[v]) / diagonal);
    for (const PieceVertex& row : pieces.rows()) {
      const int v = row.vertex;
      moved = std::max(moved, glm::distance(positions[v], pipeline.mesh.positions[v]) / diagonal);
      normal = std::max(normal, glm::distance(normals[v], (*cpu)->normals()[v]));
    }
    RecordProperty(std::string(to_string(kind)) + "_upload_bytes",
                   std::to_string(scene->deformer->last_upload_bytes()));
    EXPECT_LE(worst, 1e-5);
    EXPECT_LE(normal, 1e-4);
    EXPECT_GT(moved, 0.05);
  }
}

TEST(GpuShell, UploadsOnlyTheMarkersPerFrame) {
  test::gl_context();
  ScenePipeline pipeline = test::load_bound(test::source_dir() / "scenes/default.json");
  Mesh dense = subdivide_midpoint(pipeline.mesh);
  // The whole head bound: the scene's region and pieces name the original mesh's vertices only.
  Scene scene = pipeline.scene;
  scene.region.clear();
  scene.motions.clear();
  scene.pieces.clear();
  size_t bytes[2];
  for (int k = 0; k < 2; ++k) {
    const Mesh& mesh = k == 0 ? pipeline.mesh : dense;
    Binding binding = bind(mesh, pipeline.surface->surface, scene_bind_input(scene, mesh, pipeline.topology));
    auto cpu = make_deformer(DeformerSpec{DeformerKind::shell},
                             {scene, mesh, pipeline.topology, &*pipeline.surface, &binding, &pipeline.mesh}, 2);
    ASSERT_TRUE(cpu.ok()) << cpu.error().message;
    auto gpu = GpuDeformer::create(mesh, pipeline.surface->surface, binding, pipeline.surface->offsets);
    ASSERT_TRUE(gpu.ok()) << gpu.error().message;
    (*gpu)->attach_shell(dynamic_cast<const ShellDeformer&>(**cpu), {});
    (*gpu)->deform_shell(pipeline.topology.markers.positions);
    bytes[k] = (*gpu)->last_upload_bytes();
  }
  const size_t markers = pipeline.topology.markers.size();
  EXPECT_EQ(bytes[0], bytes[1]);
  EXPECT_EQ(bytes[0], markers * 12 + 48);  // 1,248 bytes for 100 markers
}

}  // namespace
}  // namespace facewarp
