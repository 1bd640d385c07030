// Pairing a take's markers with a scene's by place: the assignment is the optimal one (against brute
// force), a take that is another face's layout (scaled, turned, moved, warped, markers a little off)
// finds every true pair, markers with no counterpart stay unpaired, and pairs given by name are kept.
#include "geometry/marker_matching.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace facewarp {
namespace {

double assignment_cost(const std::vector<double>& cost, int columns, const std::vector<int>& column_of) {
  double total = 0.0;
  for (size_t r = 0; r < column_of.size(); ++r)
    if (column_of[r] >= 0) total += cost[r * static_cast<size_t>(columns) + static_cast<size_t>(column_of[r])];
  return total;
}

// The cheapest assignment by trying every one (rows ≤ columns).
double brute_force_cost(const std::vector<double>& cost, int rows, int columns) {
  std::vector<int> order(static_cast<size_t>(columns));
  std::iota(order.begin(), order.end(), 0);
  double best = INFINITY;
  do {
    double total = 0.0;
    for (int r = 0; r < rows; ++r) total += cost[static_cast<size_t>(r * columns + order[r])];
    best = std::min(best, total);
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

TEST(MarkerMatching, TheAssignmentIsTheCheapest) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(0.0, 10.0);
  for (auto [rows, columns] : {std::pair{5, 5}, std::pair{4, 7}, std::pair{7, 4}, std::pair{1, 3}, std::pair{6, 6}}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> cost(static_cast<size_t>(rows * columns));
      for (auto& c : cost) c = std::round(unit(random));  // ties too
      std::vector<int> column_of = minimum_cost_assignment(cost, rows, columns);
      ASSERT_EQ(column_of.size(), static_cast<size_t>(rows));
      std::vector<int> used;
      for (int c : column_of)
        if (c >= 0) used.push_back(c);
      std::sort(used.begin(), used.end());
      EXPECT_EQ(std::adjacent_find(used.begin(), used.end()), used.end()) << "a column used twice";
      EXPECT_EQ(used.size(), static_cast<size_t>(std::min(rows, columns)));
      double expected;
      if (rows <= columns) {
        expected = brute_force_cost(cost, rows, columns);
      } else {
        std::vector<double> transposed(cost.size());
        for (int r = 0; r < rows; ++r)
          for (int c = 0; c < columns; ++c)
            transposed[static_cast<size_t>(c * rows + r)] = cost[static_cast<size_t>(r * columns + c)];
        expected = brute_force_cost(transposed, columns, rows);
      }
      EXPECT_NEAR(assignment_cost(cost, columns, column_of), expected, 1e-9) << rows << "x" << columns;
    }
  }
}

// A face-like layout: points on the front of an ellipsoid (cm), about 2 cm apart.
std::vector<glm::dvec3> face_layout() {
  std::vector<glm::dvec3> points;
  for (int j = -4; j <= 4; ++j)
    for (int i = -4; i <= 4; ++i) {
      const double u = 0.17 * i + 0.03 * (j % 2), v = 0.2 * j;
      points.push_back({7.0 * std::sin(u) * std::cos(v), 10.0 * std::sin(v), 9.0 * std::cos(u) * std::cos(v)});
    }
  return points;
}

struct Take {
  std::vector<glm::dvec3> neutral;
  std::vector<int> truth;  // per take marker: its scene marker, or -1
};

// Every other scene marker, each moved up to `offset` (cm), then the whole layout warped (another face),
// scaled by 0.4 (a performer in other units), turned 12° and moved; two markers with no counterpart.
Take other_face(const std::vector<glm::dvec3>& scene, double offset) {
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Take take;
  for (size_t s = 0; s < scene.size(); s += 2) {
    glm::dvec3 p = scene[s] + offset * glm::dvec3(unit(random), unit(random), unit(random)) / std::sqrt(3.0);
    take.neutral.push_back(p);
    take.truth.push_back(static_cast<int>(s));
  }
  take.neutral.push_back({0.0, 0.0, 14.0});  // in front of the nose
  take.truth.push_back(-1);
  take.neutral.push_back({0.0, 16.0, 3.0});  // above the forehead
  take.truth.push_back(-1);
  const glm::dmat3 turn = glm::mat3_cast(glm::angleAxis(0.21, glm::normalize(glm::dvec3(0.2, 1.0, 0.1))));
  for (auto& p : take.neutral) {
    p.x *= 1.0 + 0.02 * p.y;  // a wider jaw
    p = 0.4 * (turn * p) + glm::dvec3(30.0, -4.0, 2.0);
  }
  return take;
}

TEST(MarkerMatching, AnotherFacesLayoutFindsEveryTruePair) {
  const std::vector<glm::dvec3> scene = face_layout();
  const Take take = other_face(scene, 0.4);
  auto match = match_markers_by_place(take.neutral, scene, {});
  ASSERT_TRUE(match.ok()) << match.error().message;
  std::vector<int> found(take.neutral.size(), -1);
  for (const MarkerPair& pair : match->pairs) {
    found[pair.take] = pair.scene;
    EXPECT_FALSE(pair.by_name);
    EXPECT_LT(pair.distance, match->max_distance);
  }
  EXPECT_EQ(found, take.truth);
  EXPECT_EQ(match->unpaired_take,
            (std::vector<int>{static_cast<int>(take.neutral.size()) - 2, static_cast<int>(take.neutral.size()) - 1}));
  // The aligned markers sit where their counterparts are, up to their own offsets (0.4 cm at most).
  EXPECT_LT(match->worst_distance, 0.6);
  EXPECT_NEAR(match->similarity.scale, 2.5, 0.2);
  // The limit: 0.6 of the layout's typical spacing.
  EXPECT_GT(match->max_distance, 0.6);
  EXPECT_LT(match->max_distance, 1.2);
}

TEST(MarkerMatching, PairsGivenByNameAreKept) {
  const std::vector<glm::dvec3> scene = face_layout();
  const Take take = other_face(scene, 0.2);
  // Take marker 0 named like scene marker 40 (wrongly, far from it): the name wins; the others are found.
  std::vector<std::array<int, 2>> named = {{0, 40}, {5, take.truth[5]}};
  auto match = match_markers_by_place(take.neutral, scene, named);
  ASSERT_TRUE(match.ok()) << match.error().message;
  int correct = 0;
  for (const MarkerPair& pair : match->pairs) {
    if (pair.take == 0) {
      EXPECT_EQ(pair.scene, 40);
      EXPECT_TRUE(pair.by_name);
    } else if (pair.take == 5) {
      EXPECT_TRUE(pair.by_name);
    } else {
      EXPECT_FALSE(pair.by_name);
      EXPECT_NE(pair.scene, 40);
      correct += pair.scene == take.truth[pair.take];
    }
  }
  // Marker 0's own counterpart is free and nothing else is there.
  EXPECT_GE(correct, static_cast<int>(take.truth.size()) - 5);
}

TEST(MarkerMatching, BadInputIsRefusedWithTheReason) {
  const std::vector<glm::dvec3> scene = face_layout();
  std::vector<glm::dvec3> few = {scene[0], scene[1], scene[2]};
  auto too_few = match_markers_by_place(few, scene, {});
  ASSERT_FALSE(too_few.ok());
  EXPECT_NE(too_few.error().message.find("at least 4"), std::string::npos);
  std::vector<glm::dvec3> broken = {scene[0], scene[1], scene[2], glm::dvec3(NAN)};
  auto not_finite = match_markers_by_place(broken, scene, {});
  ASSERT_FALSE(not_finite.ok());
  EXPECT_NE(not_finite.error().message.find("take marker 3"), std::string::npos);
  std::vector<std::array<int, 2>> twice = {{0, 1}, {1, 1}};
  auto named_twice = match_markers_by_place(std::vector<glm::dvec3>(scene.begin(), scene.begin() + 10), scene, twice);
  ASSERT_FALSE(named_twice.ok());
  EXPECT_NE(named_twice.error().message.find("named twice"), std::string::npos);
}

}  // namespace
}  // namespace facewarp
