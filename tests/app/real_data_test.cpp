// Real third-party faces from ../shared/data: the ICT neutral head (its 68 landmarks plus extra
// markers and mouth/eye/mask loops) and the MediaPipe canonical face, both through scenes/ files.
#include <gtest/gtest.h>

#include "app/topology_checks.h"
#include "app/topology_picture.h"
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
