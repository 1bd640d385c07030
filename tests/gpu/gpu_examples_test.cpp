// Example shapes in the vertex shader against the CPU: on the default head with sculpted examples, under
// the shell, BIDS and RBF (whose CPU positions carry the correction), an example's own markers and a
// mixture of two give the same positions and normals read back by transform feedback; per frame only
// the gated coefficients (4 bytes per example) and the head's rotation are added to the upload.
#include <gtest/gtest.h>

#include "app/pipeline.h"
#include "app/scene.h"
#include "app/scene_deformer.h"
#include "example_support.h"
#include "gpu/gpu_deformer.h"
#include "gpu_test_support.h"
#include "scene_gpu/gpu_scene.h"

namespace facewarp {
namespace {

TEST(GpuExamples, TheShaderCorrectsAsTheCpuDoes) {
  test::gl_context();
  auto dir = test::temporary_dir();
  const std::vector<Mesh> shapes = test::write_example_scene(dir, 3).shapes;
  ScenePipeline pipeline = test::load_bound(dir / "scene.json");
  auto gpu = make_gpu_scene(pipeline, false);
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  const double diagonal = pipeline.mesh.bounding_diagonal();
  // Each sculpt's own markers, and half of one with half of another.
  std::vector<std::vector<glm::dvec3>> frames;
  for (const Mesh& shape : shapes) {
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline.topology.markers.points) markers.push_back(evaluate(shape, p));
    frames.push_back(markers);
  }
  std::vector<glm::dvec3> mixed = pipeline.topology.markers.positions;
  for (size_t m = 0; m < mixed.size(); ++m)
    mixed[m] += 0.5 * (frames[0][m] - mixed[m]) + 0.5 * (frames[2][m] - mixed[m]);
  frames.push_back(mixed);
  for (DeformerKind kind : {DeformerKind::shell, DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    DeformerSpec spec{kind};
    spec.examples = true;
    ASSERT_TRUE(play_deformer(*gpu, pipeline, spec).ok());
    EXPECT_TRUE(gpu->deformer->has_examples());
    auto cpu = make_scene_deformer(pipeline, spec, 2);
    ASSERT_TRUE(cpu.ok()) << cpu.error().message;
    spec.examples = false;
    auto alone = make_scene_deformer(pipeline, spec, 2);
    ASSERT_TRUE(alone.ok());
    for (size_t f = 0; f < frames.size(); ++f) {
      SCOPED_TRACE(f);
      (*cpu)->deform(frames[f]);
      (*alone)->deform(frames[f]);
      gpu->deform(frames[f]);
      ASSERT_GT(example_frame(**cpu)->gate, 0.99);
      std::vector<glm::dvec3> positions, normals;
      gpu->deformer->read_back(positions, normals);
      double worst = 0.0, normal = 0.0, corrected = 0.0;
      for (size_t v = 0; v < positions.size(); ++v) {
        worst = std::max(worst, glm::distance(positions[v], (*cpu)->positions()[v]) / diagonal);
        normal = std::max(normal, test::angle_degrees(normals[v], (*cpu)->normals()[v]));
        corrected = std::max(corrected, glm::distance((*cpu)->positions()[v], (*alone)->positions()[v]) / diagonal);
      }
      EXPECT_LE(worst, 1e-5);
      EXPECT_LE(normal, 0.05);
      EXPECT_GT(corrected, 1e-3);  // the examples moved the head visibly
    }
    if (kind == DeformerKind::shell) {
      // The shell's upload, the pieces' (each motion's 4 × 4 floats, each anchor's displacement as 4 floats,
      // the head's motion as 12), then 3 coefficients for the skin and 3 for the pieces, and the head's
      // rotation.
      const PieceMotions* pieces = piece_motions(**cpu);
      ASSERT_NE(pieces, nullptr);
      const size_t piece_bytes =
          4 * (16 * pieces->motions().size() + 4 * std::max<size_t>(pieces->slots().size(), 1)) + 48;
      EXPECT_EQ(gpu->deformer->last_upload_bytes(),
                pipeline.topology.markers.size() * 12 + 48 + piece_bytes + 2 * 3 * 4 + 36);
    }
  }
  // The pieces gated apart: a frame the examples explain in part opens the skin's gate and leaves the
  // pieces' shut, in the shader as on the CPU.
  {
    Scene gated = pipeline.scene;
    gated.examples.gate = std::array<double, 2>{0.0, 0.3};
    gated.examples.inside_gate = std::array<double, 2>{0.98, 0.99};
    ASSERT_TRUE(save_scene(gated, dir / "scene.json").ok());
    ScenePipeline split = test::load_bound(dir / "scene.json");
    auto split_gpu = make_gpu_scene(split, false);
    ASSERT_TRUE(split_gpu.ok()) << split_gpu.error().message;
    DeformerSpec spec{DeformerKind::shell};
    spec.examples = true;
    ASSERT_TRUE(play_deformer(*split_gpu, split, spec).ok());
    auto cpu = make_scene_deformer(split, spec, 2);
    ASSERT_TRUE(cpu.ok()) << cpu.error().message;
    ASSERT_GT(example_shapes(**cpu)->report().inside_vertices, 0);
    spec.examples = false;
    auto alone = make_scene_deformer(split, spec, 2);
    ASSERT_TRUE(alone.ok());
    std::vector<glm::dvec3> markers = frames[0];
    for (size_t m = 0; m < markers.size(); ++m) {
      const double k = static_cast<double>(m);
      markers[m] += 0.3 * glm::length(frames[0][m] - split.topology.markers.positions[m]) *
                    glm::dvec3(std::sin(3.0 * k), std::cos(5.0 * k), std::sin(7.0 * k + 1.0));
    }
    (*cpu)->deform(markers);
    (*alone)->deform(markers);
    split_gpu->deform(markers);
    const ExampleFrame& frame = *example_frame(**cpu);
    ASSERT_GT(frame.explained, 0.3);
    ASSERT_LT(frame.explained, 0.98);
    EXPECT_EQ(frame.gate, 1.0);
    EXPECT_EQ(frame.inside_gate, 0.0);
    std::vector<glm::dvec3> positions, normals;
    split_gpu->deformer->read_back(positions, normals);
    const ExampleShapes& examples = *example_shapes(**cpu);
    double worst = 0.0, skin_moved = 0.0, inside_moved = 0.0;
    for (size_t v = 0; v < positions.size(); ++v)
      worst = std::max(worst, glm::distance(positions[v], (*cpu)->positions()[v]) / diagonal);
    for (size_t i = 0; i < examples.vertices().size(); ++i) {
      const int v = examples.vertices()[i];
      const double moved = glm::distance((*cpu)->positions()[v], (*alone)->positions()[v]) / diagonal;
      double& largest = examples.inside()[i] ? inside_moved : skin_moved;
      largest = std::max(largest, moved);
    }
    EXPECT_LE(worst, 1e-5);
    EXPECT_GT(skin_moved, 1e-4);
    EXPECT_EQ(inside_moved, 0.0);
  }
  // The examples off: the shader leaves the deformer's positions.
  gpu->deformer->detach_examples();
  EXPECT_FALSE(gpu->deformer->has_examples());
}

}  // namespace
}  // namespace facewarp
