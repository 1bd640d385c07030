// Head stabilisation: a known rigid head motion on top of an expression is removed exactly, the head
// transforms and the figures of removed motion are the known ones, stable markers are found by name,
// and bad set-ups are errors naming frame or marker.
#include "geometry/head_stabilisation.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

namespace facewarp {
namespace {

RigidTransform head_pose(int f) {
  double angle = 0.01 * f;  // radians: 0 to 0.49 over the take
  glm::dmat4 rotation = glm::rotate(glm::dmat4(1.0), angle, glm::normalize(glm::dvec3(0.2, 1, 0.1)));
  return {glm::dmat3(rotation), glm::dvec3(0.5 * f, -0.1 * f, 0.02 * f * f)};
}

TEST(HeadStabilisation, RemovesAKnownRigidMotionExactly) {
  // Stable markers (forehead, temples, nose bridge) and an expressive one (the chin opens the jaw).
  MarkerTake take;
  take.names = {"ForeHead_M", "temple_L", "temple_R", "Nose_Bridge", "Chin", "Mouth_Up"};
  take.rate = 60;
  take.units = "cm";
  const std::vector<glm::dvec3> rest = {{0, 10, 2}, {6, 6, -2}, {-6, 6, -2}, {0, 4, 4}, {0, -8, 3}, {0, -4, 4}};
  const int frame_count = 50;
  std::vector<std::vector<glm::dvec3>> expression;
  for (int f = 0; f < frame_count; ++f) {
    std::vector<glm::dvec3> face = rest;
    face[4].y -= 0.05 * f;  // the jaw opens
    face[5].z += 0.01 * f;
    expression.push_back(face);
    std::vector<glm::dvec3> captured;
    for (const auto& p : face) captured.push_back(head_pose(f).apply(p));
    take.frames.push_back(captured);
  }
  auto stable = default_stable_markers(take.names);
  EXPECT_EQ(stable, (std::vector<int>{0, 1, 2, 3}));

  auto motion = stabilise_head(take, stable, 0);
  ASSERT_TRUE(motion.ok()) << motion.error().message;
  ASSERT_EQ(motion->head.size(), static_cast<size_t>(frame_count));
  double worst = 0.0, worst_transform = 0.0;
  for (int f = 0; f < frame_count; ++f) {
    for (size_t m = 0; m < rest.size(); ++m) worst = std::max(worst, glm::length(take.frames[f][m] - expression[f][m]));
    for (int c = 0; c < 3; ++c)
      worst_transform = std::max(worst_transform, glm::length(motion->head[f].rotation[c] - head_pose(f).rotation[c]));
    worst_transform = std::max(worst_transform, glm::length(motion->head[f].translation - head_pose(f).translation));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_transform, 1e-9);
  EXPECT_NEAR(motion->max_rotation_degrees, 0.49 * 180 / std::numbers::pi, 1e-8);
  double mean_angle = 0.0;
  for (int f = 0; f < frame_count; ++f) mean_angle += 0.01 * f;
  EXPECT_NEAR(motion->mean_rotation_degrees, mean_angle / frame_count * 180 / std::numbers::pi, 1e-8);
  // Translation is the stable markers' centroid's displacement.
  glm::dvec3 centre = (rest[0] + rest[1] + rest[2] + rest[3]) / 4.0;
  EXPECT_NEAR(motion->max_translation, glm::length(head_pose(frame_count - 1).apply(centre) - centre), 1e-9);
  EXPECT_LT(motion->max_stable_residual, 1e-9);
}

TEST(HeadStabilisation, ReferenceFrameKeepsItsPoseAndResidualShowsNonRigidStableMarkers) {
  MarkerTake take;
  take.names = {"a", "b", "c", "d"};
  take.rate = 30;
  take.units = "mm";
  const std::vector<glm::dvec3> rest = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0, 0, 4}};
  for (int f = 0; f < 10; ++f) {
    std::vector<glm::dvec3> captured;
    for (const auto& p : rest) captured.push_back(head_pose(f).apply(p));
    take.frames.push_back(captured);
  }
  take.frames[7][3].z += 0.3;  // one stable marker slips at frame 7
  const MarkerTake original = take;
  auto motion = stabilise_head(take, {0, 1, 2, 3}, 5);
  ASSERT_TRUE(motion.ok()) << motion.error().message;
  for (size_t m = 0; m < rest.size(); ++m) EXPECT_LT(glm::length(take.frames[5][m] - original.frames[5][m]), 1e-12);
  EXPECT_EQ(motion->max_stable_residual_frame_index, 7);
  EXPECT_GT(motion->max_stable_residual, 0.1);
  EXPECT_LT(motion->max_stable_residual, 0.3);
}

TEST(HeadStabilisation, BadSetUpsAreErrors) {
  MarkerTake take;
  take.names = {"a", "b", "c", "d"};
  take.rate = 30;
  take.units = "mm";
  take.frames = {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}};
  auto error = [&](const std::vector<int>& stable, int reference) {
    MarkerTake copy = take;
    auto motion = stabilise_head(copy, stable, reference);
    EXPECT_FALSE(motion.ok());
    return motion.ok() ? std::string() : motion.error().message;
  };
  EXPECT_NE(error({0, 1}, 0).find("at least 3 stable markers, 2 given"), std::string::npos);
  EXPECT_NE(error({0, 1, 9}, 0).find("stable marker index 9"), std::string::npos);
  EXPECT_NE(error({0, 1, 2}, 4).find("reference frame 5 is outside the take's frames 1-2"), std::string::npos);
  EXPECT_NE(error({0, 1, 2}, 0).find("collinear"), std::string::npos);
  take.frames[1][3] = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(error({0, 1, 3}, 0).find("frame 2 has 2 of the stable markers measured"), std::string::npos);
  EXPECT_TRUE(default_stable_markers({"Chin", "Mouth_Up", "brow_L"}).empty());
  EXPECT_EQ(default_stable_markers({"NoseTop", "nose_root", "Chin", "FOREHEAD-left"}), (std::vector<int>{0, 1, 3}));
}

}  // namespace
}  // namespace facewarp
