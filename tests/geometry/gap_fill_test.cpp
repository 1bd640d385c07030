// Gap filling: gaps found per marker; short gaps filled by the cubic through the measured frames either
// side (exact on cubic motion), long and end gaps rigidly from the nearest markers (exact on a rigidly
// moving cluster), the fallbacks when neither applies, and the report of what was done.
#include "geometry/gap_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/rigid_transform.h"

namespace facewarp {
namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

bool missing(const glm::dvec3& p) {
  return std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z);
}

// Marker trajectories with known closed forms, sampled at frame indices.
glm::dvec3 cubic(double t) {
  return {1 + 0.5 * t - 0.02 * t * t + 0.001 * t * t * t, 2 - 0.3 * t + 0.004 * t * t * t,
          -1 + 0.7 * t * t - 0.01 * t * t * t};
}
glm::dvec3 quadratic(double t) {
  return {3 - 0.2 * t + 0.05 * t * t, 1 + t * t, -0.5 * t};
}

MarkerTake take_of(std::vector<std::string> names, int frames) {
  MarkerTake take;
  take.names = std::move(names);
  take.rate = 60;
  take.units = "mm";
  take.frames.assign(static_cast<size_t>(frames), std::vector<glm::dvec3>(take.names.size(), glm::dvec3(0.0)));
  return take;
}

TEST(GapFill, FindsEveryRunOfMissingSamples) {
  MarkerTake take = take_of({"a", "b"}, 10);
  for (int f : {0, 1, 5, 9}) take.frames[f][0] = glm::dvec3(nan);
  take.frames[4][1].z = std::numeric_limits<double>::infinity();
  std::vector<Gap> expected = {{0, 0, 2}, {0, 5, 1}, {0, 9, 1}, {1, 4, 1}};
  EXPECT_EQ(find_gaps(take), expected);
  take.frames[3].pop_back();
  EXPECT_THROW(find_gaps(take), std::invalid_argument);
}

TEST(GapFill, SplineRecoversCubicMotionAndFallbacksWithoutNeighbours) {
  // Two markers only, so no gap can be filled rigidly.
  const int frame_count = 60;
  MarkerTake take = take_of({"cubic", "quadratic"}, frame_count);
  for (int f = 0; f < frame_count; ++f) take.frames[f] = {cubic(f), quadratic(f)};
  for (int f = 20; f < 30; ++f) take.frames[f][0] = glm::dvec3(nan);  // 10 frames: spline
  for (int f = 40; f < 52; ++f) take.frames[f][0] = glm::dvec3(nan);  // 12 frames: too long, linear
  // Frame 13 is measured between two gaps, so each gap has a single measured frame on that side.
  for (int f : {10, 11, 12, 14, 15}) take.frames[f][1] = glm::dvec3(nan);
  for (int f : {0, 1, 2, 57, 58, 59}) take.frames[f][1] = glm::dvec3(nan);  // held
  take.frames[30][1].y = nan;                                               // one component: the sample
  const MarkerTake original = take;

  auto filled = fill_gaps(take, {.max_spline_gap = 10});
  std::vector<FilledGap> expected = {{{0, 20, 10}, GapFillMethod::spline, {}}, {{0, 40, 12}, GapFillMethod::linear, {}},
                                     {{1, 0, 3}, GapFillMethod::held, {}},     {{1, 10, 3}, GapFillMethod::spline, {}},
                                     {{1, 14, 2}, GapFillMethod::spline, {}},  {{1, 30, 1}, GapFillMethod::spline, {}},
                                     {{1, 57, 3}, GapFillMethod::held, {}}};
  EXPECT_EQ(filled, expected);
  for (int f = 20; f < 30; ++f)
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(take.frames[f][0][axis], cubic(f)[axis], 1e-9) << f;
  for (int f = 40; f < 52; ++f) {
    double s = (f - 39) / 13.0;
    glm::dvec3 line = (1 - s) * cubic(39) + s * cubic(52);
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(take.frames[f][0][axis], line[axis], 1e-12) << f;
  }
  for (int f : {10, 11, 12, 14, 15, 30})
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(take.frames[f][1][axis], quadratic(f)[axis], 1e-9) << f;
  for (int f : {0, 1, 2}) EXPECT_EQ(take.frames[f][1], quadratic(3));
  for (int f : {57, 58, 59}) EXPECT_EQ(take.frames[f][1], quadratic(56));
  // Measured samples are untouched.
  EXPECT_EQ(take.frames[19][0], original.frames[19][0]);
  EXPECT_EQ(take.frames[13][1], original.frames[13][1]);
  EXPECT_TRUE(fill_gaps(take).empty());

  EXPECT_EQ(describe(filled[0], take.names, 1), "marker 'cubic': frames 21-30 (10) spline");
  EXPECT_EQ(describe(filled[5], take.names, 1), "marker 'quadratic': frame 31 spline");
}

TEST(GapFill, NeverMeasuredMarkerIsLeftMissing) {
  MarkerTake take = take_of({"seen", "never"}, 5);
  for (auto& frame : take.frames) frame[1] = glm::dvec3(nan);
  auto filled = fill_gaps(take);
  ASSERT_EQ(filled.size(), 1u);
  EXPECT_EQ(filled[0].method, GapFillMethod::unfillable);
  for (const auto& frame : take.frames) EXPECT_TRUE(missing(frame[1]));
  EXPECT_EQ(describe(filled[0], take.names, 1), "marker 'never': frames 1-5 (5) never measured, left missing");
}

// A rigid cluster turning and moving along a path that no polynomial follows.
RigidTransform cluster_pose(int f) {
  double t = 0.05 * f;
  glm::dmat4 rotation = glm::rotate(glm::dmat4(1.0), 0.6 * std::sin(t), glm::normalize(glm::dvec3(0.3, 1, 0.2)));
  rotation = glm::rotate(rotation, 0.2 * std::cos(1.3 * t), glm::dvec3(1, 0, 0));
  return {glm::dmat3(rotation), glm::dvec3(10 * std::sin(t), 3 * std::cos(2 * t), -5 * t)};
}

TEST(GapFill, RigidFillRecoversARigidClusterExactly) {
  const std::vector<glm::dvec3> body = {{0, 0, 0}, {3, 0, 0},  {0, 4, 0},  {0, 0, 5},
                                        {2, 2, 1}, {-3, 1, 2}, {1, -2, 3}, {40, 40, 40}};
  const int frame_count = 120;
  MarkerTake take = take_of({"m0", "m1", "m2", "m3", "m4", "m5", "m6", "far"}, frame_count);
  for (int f = 0; f < frame_count; ++f)
    for (size_t m = 0; m < body.size(); ++m) take.frames[f][m] = cluster_pose(f).apply(body[m]);
  const MarkerTake truth = take;
  for (int f = 30; f < 90; ++f) take.frames[f][0] = glm::dvec3(nan);    // long interior gap
  for (int f = 0; f < 15; ++f) take.frames[f][1] = glm::dvec3(nan);     // at the start
  for (int f = 100; f < 120; ++f) take.frames[f][2] = glm::dvec3(nan);  // at the end
  // A neighbour that is itself missing in part of the gap is left out in those frames.
  for (int f = 50; f < 60; ++f) take.frames[f][4] = glm::dvec3(nan);

  auto filled = fill_gaps(take, {.max_spline_gap = 5, .rigid_neighbours = 4});
  ASSERT_EQ(filled.size(), 4u);
  EXPECT_EQ(filled[0].gap, (Gap{0, 30, 60}));
  EXPECT_EQ(filled[1].gap, (Gap{1, 0, 15}));
  EXPECT_EQ(filled[2].gap, (Gap{2, 100, 20}));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(filled[k].method, GapFillMethod::rigid) << k;
    // The far marker is never among the nearest.
    EXPECT_TRUE(std::find(filled[k].neighbours.begin(), filled[k].neighbours.end(), 7) == filled[k].neighbours.end());
    EXPECT_GE(filled[k].neighbours.size(), 4u);
  }
  // Gap of m4 (10 frames, longer than 5) is rigid too.
  EXPECT_EQ(filled[3].method, GapFillMethod::rigid);
  double worst = 0.0;
  for (int f = 0; f < frame_count; ++f)
    for (size_t m = 0; m < body.size(); ++m)
      worst = std::max(worst, glm::length(take.frames[f][m] - truth.frames[f][m]));
  EXPECT_LT(worst, 1e-9);
}

TEST(GapFill, RigidFillAddsNeighboursWhileTheNearestAreCollinear) {
  // The three markers nearest to m0 lie on a line; the fourth is off it and further away.
  const std::vector<glm::dvec3> body = {{0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 6}};
  MarkerTake take = take_of({"m0", "a", "b", "c", "off"}, 40);
  for (int f = 0; f < 40; ++f)
    for (size_t m = 0; m < body.size(); ++m) take.frames[f][m] = cluster_pose(f).apply(body[m]);
  const MarkerTake truth = take;
  for (int f = 10; f < 30; ++f) take.frames[f][0] = glm::dvec3(nan);
  auto filled = fill_gaps(take, {.max_spline_gap = 0, .rigid_neighbours = 3});
  ASSERT_EQ(filled.size(), 1u);
  EXPECT_EQ(filled[0].method, GapFillMethod::rigid);
  EXPECT_EQ(filled[0].neighbours, (std::vector<int>{1, 2, 3, 4}));
  for (int f = 10; f < 30; ++f) EXPECT_LT(glm::length(take.frames[f][0] - truth.frames[f][0]), 1e-9) << f;
  EXPECT_EQ(describe(filled[0], take.names, 1), "marker 'm0': frames 11-30 (20) rigid from 'a', 'b', 'c', 'off'");
}

TEST(GapFill, BadOptionsAndFramesThrow) {
  MarkerTake take = take_of({"a", "b", "c"}, 4);
  EXPECT_THROW(fill_gaps(take, {.max_spline_gap = -1}), std::invalid_argument);
  EXPECT_THROW(fill_gaps(take, {.rigid_neighbours = 2}), std::invalid_argument);
  take.frames[2].pop_back();
  EXPECT_THROW(fill_gaps(take), std::invalid_argument);
}

}  // namespace
}  // namespace facewarp
