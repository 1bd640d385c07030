// Real third-party faces from ../shared/data: the ICT neutral head (its 68 landmarks plus extra
// markers and mouth/eye/mask loops) and the MediaPipe canonical face, both through scenes/ files.
#include <gtest/gtest.h>

#include "app/pipeline.h"
#include "app/topology_checks.h"
#include "app/topology_picture.h"
#include "geometry/bids_deformer.h"
#include "geometry/rbf_deformer.h"
#include "test_support.h"

namespace facewarp {
namespace {

void check_real_scene(const std::string& scene_name) {
  for (bool mirror : {false, true}) {
    for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
      SCOPED_TRACE(scene_name + (mirror ? " mirrored " : " ") + to_string(mode));
      auto built = test::build_scene(test::source_dir() / "scenes" / scene_name, mirror, mode);
      test::expect_face_topology(built);
      EXPECT_EQ(built.topology.topology.euler_characteristic(), -2);
      auto dir = test::temporary_dir();
      ASSERT_TRUE(save_domain_picture(dir / "topology.png", domain_picture(built.topology, built.scene)).ok());
      EXPECT_GT(std::filesystem::file_size(dir / "topology.png"), 10000u);
    }
  }
}

TEST(RealData, IctNeutralHead) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  check_real_scene("ict_neutral.json");
}

TEST(RealData, MediaPipeCanonicalFace) {
  FACEWARP_REQUIRE_DATA("meshes/mediapipe/canonical_face_model.obj");
  check_real_scene("mediapipe.json");
}

}  // namespace
}  // namespace facewarp

namespace facewarp {
namespace {

// The ICT head driven by markers taken from its own expression shapes: the rest pose comes back, and
// under jawOpen BIDS (which keeps the lips apart) is closer to the ground truth than RBF.
TEST(RealData, IctDeformationAgainstGroundTruth) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/ict_neutral.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const Mesh& neutral = pipeline->mesh;
  BidsDeformer deformer(pipeline->surface->surface, pipeline->binding->binding, neutral, pipeline->surface->offsets);
  deformer.deform(pipeline->topology.markers.positions);
  double diagonal = neutral.bounding_diagonal(), worst = 0.0;
  for (size_t v = 0; v < neutral.positions.size(); ++v)
    worst = std::max(worst, glm::length(deformer.positions()[v] - neutral.positions[v]));
  EXPECT_LT(worst, 1e-6 * diagonal);

  auto target = load_mesh(test::data_dir() / "ict/expressions/jawOpen.obj.gz");
  ASSERT_TRUE(target.ok()) << target.error().message;
  ASSERT_EQ(target->positions.size(), neutral.positions.size());
  std::vector<glm::dvec3> markers;
  for (const auto& p : pipeline->topology.markers.points) markers.push_back(evaluate(*target, p));
  deformer.deform(markers);
  auto rbf = make_rbf_deformer(pipeline->topology.markers.positions, neutral.positions);
  ASSERT_TRUE(rbf.ok()) << rbf.error().message;
  std::vector<glm::dvec3> rbf_positions(neutral.positions.size());
  rbf->deform(markers, rbf_positions);
  double bids_error = 0.0, rbf_error = 0.0;
  int scored = 0;
  for (size_t v = 0; v < neutral.positions.size(); ++v) {
    const auto& b = pipeline->binding->binding.vertices[v];
    if (b.status == BindStatus::rigid || b.weight < 1.0) continue;
    bids_error += glm::length(deformer.positions()[v] - target->positions[v]);
    rbf_error += glm::length(rbf_positions[v] - target->positions[v]);
    ++scored;
  }
  ASSERT_GT(scored, 4000);
  bids_error /= scored;
  rbf_error /= scored;
  EXPECT_LT(bids_error, 0.1);  // cm: under 1 mm on average
  EXPECT_LT(bids_error, 0.7 * rbf_error);
}

}  // namespace
}  // namespace facewarp
