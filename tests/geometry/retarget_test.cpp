// Retargeting: the identity when the performer is the model, exact affine retargeting, interpolation of
// the neutral layout, completed markers following rigid motion exactly without extrapolating, and
// degenerate layouts refused.
#include "geometry/retarget.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "geometry/rigid_transform.h"

namespace facewarp {
namespace {

// An irregular face-like cloud of markers.
std::vector<glm::dvec3> layout(int count, double wobble = 0.0) {
  std::vector<glm::dvec3> points;
  for (int i = 0; i < count; ++i) {
    double a = 0.7 * i, b = 1.3 * i;
    points.push_back({8 * std::sin(a) + wobble * std::cos(3 * b), 10 * std::cos(0.9 * b),
                      3 * std::cos(a) + 0.5 * std::sin(2 * b) + wobble * std::sin(b)});
  }
  return points;
}

// Frames that move the neutral layout: the lower half drops, a wave runs across.
std::vector<std::vector<glm::dvec3>> performance(const std::vector<glm::dvec3>& neutral, int frames) {
  std::vector<std::vector<glm::dvec3>> result;
  for (int f = 0; f < frames; ++f) {
    std::vector<glm::dvec3> frame = neutral;
    for (auto& p : frame) {
      if (p.y < 0) p.y -= 0.05 * f;
      p.z += 0.2 * std::sin(0.3 * f) * std::cos(p.x);  // frame 0 is the neutral layout itself
    }
    result.push_back(frame);
  }
  return result;
}

double worst_distance(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::length(a[i] - b[i]));
  return worst;
}

TEST(Retarget, PerformerEqualToModelIsTheIdentity) {
  const auto model = layout(30);
  const auto frames = performance(model, 20);
  for (auto kernel : {RbfOptions::Kernel::cubic, RbfOptions::Kernel::linear}) {
    auto result = retarget(frames, model, {}, {.neutral_frame_index = 0, .kernel = kernel});
    ASSERT_TRUE(result.ok()) << result.error().message;
    ASSERT_EQ(result->frames.size(), frames.size());
    for (size_t f = 0; f < frames.size(); ++f) EXPECT_LT(worst_distance(result->frames[f], frames[f]), 1e-10) << f;
    EXPECT_LT(result->neutral_max_distance, 1e-10);
    EXPECT_LT(result->affine_max_distance, 1e-10);
  }
}

TEST(Retarget, AffinePerformerMapsExactlyAndOtherShapesInterpolate) {
  const auto performer_neutral = layout(30);
  const glm::dmat3 linear(1.1, 0.1, 0.0, -0.05, 0.9, 0.2, 0.0, 0.1, 1.3);
  const glm::dvec3 offset(4, -2, 7);
  std::vector<glm::dvec3> model;
  for (const auto& p : performer_neutral) model.push_back(linear * p + offset);
  const auto frames = performance(performer_neutral, 12);
  auto result = retarget(frames, model, {}, {.neutral_frame_index = 3});
  ASSERT_TRUE(result.ok()) << result.error().message;
  // The neutral frame is frame 3, whose layout differs from the model's by the performance: an affine
  // map no longer fits, but the RBF interpolates it.
  EXPECT_LT(result->neutral_max_distance, 1e-9);
  EXPECT_GT(result->affine_max_distance, 1e-3);

  auto affine = retarget(frames, model, {}, {.neutral_frame_index = 0});
  ASSERT_TRUE(affine.ok());
  EXPECT_LT(affine->affine_max_distance, 1e-9);
  for (size_t f = 0; f < frames.size(); ++f) {
    std::vector<glm::dvec3> expected;
    for (const auto& p : frames[f]) expected.push_back(linear * p + offset);
    EXPECT_LT(worst_distance(affine->frames[f], expected), 1e-9) << f;
  }
  // A model of another shape: the neutral layout still maps onto it exactly.
  const auto other_model = layout(30, 1.5);
  auto shaped = retarget(frames, other_model, {}, {.neutral_frame_index = 0});
  ASSERT_TRUE(shaped.ok());
  EXPECT_LT(worst_distance(shaped->frames[0], other_model), 1e-9);
  EXPECT_GT(shaped->affine_mean_distance, 0.1);
}

RigidTransform pose(int f) {
  double c = std::cos(0.05 * f), n = std::sin(0.05 * f);
  return {glm::dmat3(c, 0, n, 0, 1, 0, -n, 0, c), glm::dvec3(0.1 * f, -0.2 * f, 0.05 * f)};
}

TEST(Retarget, CompletedMarkersFollowRigidMotionExactlyAndNeverExtrapolate) {
  const auto model = layout(25);
  const auto completed = layout(40, 0.7);
  // The performer turns and moves; from frame 5 one marker also moves on its own.
  std::vector<std::vector<glm::dvec3>> frames;
  for (int f = 0; f < 10; ++f) {
    std::vector<glm::dvec3> frame;
    for (const auto& p : model) frame.push_back(pose(f).apply(p));
    if (f >= 5) frame[7] += glm::dvec3(0.0, -0.5, 0.1);
    frames.push_back(frame);
  }
  auto result = retarget(frames, model, completed);
  ASSERT_TRUE(result.ok()) << result.error().message;
  for (int f = 0; f < 5; ++f) {
    ASSERT_EQ(result->frames[f].size(), model.size() + completed.size());
    for (size_t i = 0; i < completed.size(); ++i)
      EXPECT_LT(glm::length(result->frames[f][model.size() + i] - pose(f).apply(completed[i])), 1e-9) << f;
  }
  // With marker 7 off the rigid motion, every completed marker's own displacement from the rigid motion
  // of the retargeted markers is at most marker 7's, and markers that do not have 7 among their nearest
  // four do not move off it at all.
  for (int f = 5; f < 10; ++f) {
    const RigidTransform rigid = best_rigid_transform(model, std::span(result->frames[f]).first(model.size()));
    double carried = glm::length(result->frames[f][7] - rigid.apply(model[7]));
    for (size_t i = 0; i < completed.size(); ++i) {
      double own = glm::length(result->frames[f][model.size() + i] - rigid.apply(completed[i]));
      EXPECT_LE(own, carried + 1e-9);
      std::vector<std::pair<double, size_t>> nearest;
      for (size_t k = 0; k < model.size(); ++k) nearest.push_back({glm::distance(completed[i], model[k]), k});
      std::sort(nearest.begin(), nearest.end());
      bool follows_7 = false;
      for (int k = 0; k < completion_neighbours; ++k) follows_7 = follows_7 || nearest[k].second == 7;
      double others = 0.0;
      for (int k = 0; k < completion_neighbours; ++k)
        if (nearest[k].second != 7)
          others = std::max(others,
                            glm::length(result->frames[f][nearest[k].second] - rigid.apply(model[nearest[k].second])));
      if (!follows_7) {
        EXPECT_LE(own, others + 1e-9);
      }
    }
  }
}

TEST(Retarget, DegenerateLayoutsAreRefused) {
  std::vector<glm::dvec3> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 3, 0}};
  auto result = retarget({flat}, flat, {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("coplanar"), std::string::npos) << result.error().message;
  auto twice = layout(10);
  twice[7] = twice[2];
  result = retarget({twice}, layout(10), {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("markers 2 and 7 coincide"), std::string::npos) << result.error().message;
  result = retarget({layout(10)}, layout(10), {}, {.neutral_frame_index = 1});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("neutral frame index 1 is outside"), std::string::npos);
  EXPECT_FALSE(retarget({layout(3)}, layout(3), {}).ok());
  EXPECT_FALSE(retarget({layout(10)}, layout(9), {}).ok());
}

TEST(Retarget, RbfMapInterpolatesAndRegularizationSmooths) {
  const auto centres = layout(20);
  const auto values = layout(20, 2.0);
  auto exact = RbfSystem::make(centres, RbfOptions::Kernel::cubic);
  ASSERT_TRUE(exact.ok());
  RbfMap map = exact->map(values);
  for (size_t i = 0; i < centres.size(); ++i) EXPECT_LT(glm::length(map(centres[i]) - values[i]), 1e-9);
  auto smooth = RbfSystem::make(centres, RbfOptions::Kernel::cubic, 100.0);
  ASSERT_TRUE(smooth.ok());
  RbfMap smoothed = smooth->map(values);
  double misfit = 0.0;
  for (size_t i = 0; i < centres.size(); ++i) misfit = std::max(misfit, glm::length(smoothed(centres[i]) - values[i]));
  EXPECT_GT(misfit, 1e-3);
  EXPECT_FALSE(RbfSystem::make(centres, RbfOptions::Kernel::cubic, -1.0).ok());
}

}  // namespace
}  // namespace facewarp
