// Example shapes (geometry/example_shapes.h) on synthetic data: markers on a sphere, examples whose
// marker displacements and residual fields are smooth random fields, so that every property is exact.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/example_shapes.h"
#include "geometry/parallel.h"

namespace facewarp {
namespace {

constexpr int kMarkers = 40, kVertices = 300;

struct Synthetic {
  std::vector<glm::dvec3> rest;
  std::vector<ExampleShape> examples;
};

glm::dvec3 on_sphere(std::mt19937& random) {
  std::normal_distribution<double> normal;
  glm::dvec3 p(normal(random), normal(random), normal(random));
  return glm::normalize(p) * 10.0;
}

// Each example: a displacement of a few markers' neighbourhoods (so that the examples differ), and a
// residual at every vertex.
Synthetic make_synthetic(int count, unsigned seed = 7) {
  std::mt19937 random(seed);
  Synthetic s;
  for (int m = 0; m < kMarkers; ++m) s.rest.push_back(on_sphere(random));
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int j = 0; j < count; ++j) {
    ExampleShape e;
    e.name = "shape" + std::to_string(j);
    const glm::dvec3 centre = on_sphere(random), push(uniform(random), uniform(random), uniform(random));
    for (const auto& p : s.rest) e.markers.push_back(p + push * std::exp(-glm::dot(p - centre, p - centre) / 40.0));
    for (int v = 0; v < kVertices; ++v) {
      e.position_residual.push_back(glm::dvec3(uniform(random), uniform(random), uniform(random)) * 0.1);
      e.normal_residual.push_back(glm::dvec3(uniform(random), uniform(random), uniform(random)) * 0.01);
    }
    s.examples.push_back(std::move(e));
  }
  return s;
}

std::vector<glm::dvec3> base_positions() {
  std::vector<glm::dvec3> p(kVertices);
  for (int v = 0; v < kVertices; ++v) p[v] = glm::dvec3(v, 0.5 * v, -v) * 0.01;
  return p;
}
std::vector<glm::dvec3> base_normals() {
  return std::vector<glm::dvec3>(kVertices, glm::dvec3(0, 0, 1));
}

TEST(ExampleShapes, AnExamplesOwnMarkersBringItBack) {
  Synthetic s = make_synthetic(6);
  ExampleShapeOptions options;
  options.ridge = 0.0;
  options.gate = std::array<double, 2>{0.5, 0.9};
  auto shapes = make_example_shapes(s.rest, {}, s.examples, options);
  ASSERT_TRUE(shapes) << shapes.error().message;
  ParallelFor pool(2);
  for (const ExampleShape& e : s.examples) {
    ExampleFrame frame;
    shapes->coefficients(e.markers, frame);
    EXPECT_NEAR(frame.explained, 1.0, 1e-9);
    EXPECT_DOUBLE_EQ(frame.gate, 1.0);
    auto positions = base_positions();
    auto normals = base_normals();
    shapes->apply(frame, positions, normals, &pool);
    const auto base = base_positions();
    for (int v = 0; v < kVertices; ++v) {
      EXPECT_NEAR(glm::distance(positions[v], base[v] + e.position_residual[v]), 0.0, 1e-6) << e.name << " " << v;
      EXPECT_NEAR(glm::distance(normals[v], glm::normalize(glm::dvec3(0, 0, 1) + e.normal_residual[v])), 0.0, 1e-6);
    }
  }
}

TEST(ExampleShapes, MarkersTheExamplesDoNotExplainLeaveTheDeformersResult) {
  Synthetic s = make_synthetic(6);
  auto shapes = make_example_shapes(s.rest, {}, s.examples);
  ASSERT_TRUE(shapes) << shapes.error().message;
  // Every marker pushed along its own normal: nothing like any example (each moves a few markers).
  std::vector<glm::dvec3> markers;
  for (const auto& p : s.rest) markers.push_back(p * 1.03);
  ExampleFrame frame;
  shapes->coefficients(markers, frame);
  EXPECT_LT(frame.explained, shapes->report().gate[0]);
  EXPECT_EQ(frame.gate, 0.0);
  auto positions = base_positions();
  auto normals = base_normals();
  shapes->apply(frame, positions, normals, nullptr);
  EXPECT_EQ(positions, base_positions());
  EXPECT_EQ(normals, base_normals());
  // At rest: no weights, no change.
  shapes->coefficients(s.rest, frame);
  for (double w : frame.weights) EXPECT_EQ(w, 0.0);
  EXPECT_EQ(frame.gate, 0.0);
}

TEST(ExampleShapes, WeightsRecoverMixturesAndTurnWithTheHead) {
  Synthetic s = make_synthetic(5);
  ExampleShapeOptions options;
  options.ridge = 1e-4;
  auto shapes = make_example_shapes(s.rest, {}, s.examples, options);
  ASSERT_TRUE(shapes) << shapes.error().message;
  const double mix[5] = {0.3, 0.0, 0.6, 0.0, -0.2};
  // The mixture's markers, then moved rigidly: the weights stay, the correction turns with the head.
  const glm::dmat3 turn = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.4, glm::normalize(glm::dvec3(1, 2, 3))));
  const glm::dvec3 shift(3.0, -1.0, 2.0);
  std::vector<glm::dvec3> mixture, moved;
  for (int m = 0; m < kMarkers; ++m) {
    glm::dvec3 p = s.rest[m];
    for (int j = 0; j < 5; ++j) p += mix[j] * (s.examples[j].markers[m] - s.rest[m]);
    mixture.push_back(p);
    moved.push_back(turn * p + shift);
  }
  ExampleFrame still, frame;
  shapes->coefficients(mixture, still);
  shapes->coefficients(moved, frame);
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(still.weights[j], mix[j], 0.01) << j;
    EXPECT_NEAR(frame.weights[j], still.weights[j], 1e-9) << j;
  }
  EXPECT_GT(frame.explained, 0.999);
  EXPECT_EQ(frame.gate, 1.0);
  auto positions = base_positions(), turned = base_positions();
  auto normals = base_normals(), turned_normals = base_normals();
  shapes->apply(still, positions, normals, nullptr);
  shapes->apply(frame, turned, turned_normals, nullptr);
  const auto base = base_positions();
  for (int v = 0; v < kVertices; ++v) {
    glm::dvec3 expected(0.0);
    for (int j = 0; j < 5; ++j) {  // each residual kept in its example's head frame
      const glm::dmat3 back = glm::transpose(best_rigid_transform(s.rest, s.examples[j].markers).rotation);
      expected += still.weights[j] * (back * s.examples[j].position_residual[v]);
    }
    EXPECT_NEAR(glm::distance(still.head.rotation * expected, positions[v] - base[v]), 0.0, 1e-6);
    EXPECT_NEAR(glm::distance(turn * (positions[v] - base[v]), turned[v] - base[v]), 0.0, 1e-6);
  }
}

TEST(ExampleShapes, LeaveOneOutChoosesWhatDoesNotHurtTheLeftOutExample) {
  // Residuals that are one example's own: a left-out example is rebuilt from the others wrongly, so the
  // choice must keep the gate shut where the others explain its markers only partly.
  Synthetic s = make_synthetic(8);
  auto shapes = make_example_shapes(s.rest, {}, s.examples);
  ASSERT_TRUE(shapes) << shapes.error().message;
  const ExampleShapeReport& r = shapes->report();
  EXPECT_TRUE(r.ridge_chosen);
  EXPECT_TRUE(r.gate_chosen);
  ASSERT_EQ(r.examples.size(), 8u);
  for (const auto& e : r.examples) {
    EXPECT_LE(e.left_out, 1.02 * e.alone + 1e-12) << e.name;
    EXPECT_LE(e.normal_left_out, 1.02 * e.normal_alone + 1e-12) << e.name;
    EXPECT_GT(e.alone, 0.0);
  }
  EXPECT_EQ(r.vertices, kVertices);
}

TEST(ExampleShapes, BadExamplesAreClearErrors) {
  Synthetic s = make_synthetic(3);
  auto named = s.examples;
  named[2].name = named[0].name;
  auto made = make_example_shapes(s.rest, {}, named);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().message.find("two example shapes are named 'shape0'"), std::string::npos);

  // An example whose markers do not move is left out and named; with none left, an error.
  auto still = s.examples;
  still[1].markers = s.rest;
  made = make_example_shapes(s.rest, {}, still);
  ASSERT_TRUE(made) << made.error().message;
  EXPECT_EQ(made->names(), (std::vector<std::string>{"shape0", "shape2"}));
  EXPECT_EQ(made->report().still, std::vector<std::string>{"shape1"});
  for (auto& e : still) e.markers = s.rest;
  made = make_example_shapes(s.rest, {}, still);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().message.find("no example's markers move from the neutral's (shape0, shape1, shape2)"),
            std::string::npos);

  auto broken = s.examples;
  broken[0].position_residual[5].y = std::nan("");
  made = make_example_shapes(s.rest, {}, broken);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().message.find("'shape0' has a value that is not finite"), std::string::npos);

  auto short_of = s.examples;
  short_of[2].markers.pop_back();
  made = make_example_shapes(s.rest, {}, short_of);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().message.find("'shape2': 39 markers, the scene has 40"), std::string::npos);

  EXPECT_FALSE(make_example_shapes(s.rest, {}, {}));
  EXPECT_FALSE(make_example_shapes(s.rest, {kMarkers}, s.examples));
}

}  // namespace
}  // namespace facewarp
