// Example shapes (geometry/example_shapes.h) on synthetic data: markers on a sphere, examples whose
// marker displacements and residual fields are smooth random fields, so that every property is exact.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/example_shapes.h"
#include "geometry/parallel.h"
#include "geometry/rigid_transform.h"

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

// The stored residuals' precision (ExampleShapes::basis): each component within 1/65532 of its largest
// magnitude over the examples (here at most 0.1), three components to a distance.
constexpr double kStored = 0.1 * 1.7321 / 65532.0 + 1e-7;

// Example j's residual as the shapes keep it: in the example's head frame.
glm::dvec3 in_head_frame(const Synthetic& s, int j, const glm::dvec3& residual) {
  return glm::transpose(best_rigid_transform(s.rest, s.examples[j].markers).rotation) * residual;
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
      EXPECT_NEAR(glm::distance(positions[v], base[v] + e.position_residual[v]), 0.0, kStored) << e.name << " " << v;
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
      expected += still.weights[j] * in_head_frame(s, j, s.examples[j].position_residual[v]);
    }
    double weight = 0.0;
    for (double w : still.weights) weight += std::abs(w);
    EXPECT_NEAR(glm::distance(still.head.rotation * expected, positions[v] - base[v]), 0.0, weight * kStored);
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

TEST(ExampleShapes, InsideVerticesAreGatedApart) {
  // Four shapes and their sums two by two: each example is explained by the others. Outside (the first
  // half of the vertices) the residual is a fixed linear map of the markers' displacement, so the others
  // rebuild it; inside it is each example's own noise, which they rebuild wrongly. The choice opens the
  // outside gate and keeps the inside one shut; a frame corrects outside and leaves inside as it was.
  Synthetic base = make_synthetic(4, 5);
  std::vector<ExampleShape> examples = base.examples;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) {
      ExampleShape sum;
      sum.name = base.examples[a].name + "+" + base.examples[b].name;
      for (int m = 0; m < kMarkers; ++m)
        sum.markers.push_back(base.examples[a].markers[m] + base.examples[b].markers[m] - base.rest[m]);
      examples.push_back(sum);
    }
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<char> inside(kVertices, 0);
  for (int v = kVertices / 2; v < kVertices; ++v) inside[v] = 1;
  for (ExampleShape& e : examples) {
    e.position_residual.assign(kVertices, glm::dvec3(0.0));
    e.normal_residual.assign(kVertices, glm::dvec3(0.0));
    for (int v = 0; v < kVertices; ++v) {
      if (inside[v]) {
        e.position_residual[v] = glm::dvec3(uniform(random), uniform(random), uniform(random)) * 0.1;
      } else {
        for (int m = 0; m < kMarkers; ++m)
          e.position_residual[v] += std::cos(0.37 * (v + 3 * m)) * 0.05 * (e.markers[m] - base.rest[m]);
      }
    }
  }
  ExampleShapeOptions options;
  options.inside = inside;
  auto shapes = make_example_shapes(base.rest, {}, examples, options);
  ASSERT_TRUE(shapes) << shapes.error().message;
  const ExampleShapeReport& r = shapes->report();
  EXPECT_EQ(r.inside_vertices, kVertices / 2);
  for (const auto& e : r.examples) {
    EXPECT_GT(e.gate, 0.5) << e.name;
    EXPECT_EQ(e.inside_gate, 0.0) << e.name;
    EXPECT_LT(e.left_out, e.alone) << e.name;  // outside gains, inside as the deformer left it
  }
  // The same choice with one gate for both: the inside's loss keeps the outside from its gain.
  options.inside.clear();
  auto together = make_example_shapes(base.rest, {}, examples, options);
  ASSERT_TRUE(together) << together.error().message;
  double apart = 0.0, one = 0.0;
  for (size_t j = 0; j < examples.size(); ++j) {
    apart += r.examples[j].left_out / r.examples[j].alone;
    one += together->report().examples[j].left_out / together->report().examples[j].alone;
  }
  EXPECT_LT(apart, one);
  // A mixture of two examples: outside corrected, inside untouched.
  std::vector<glm::dvec3> markers(kMarkers);
  for (int m = 0; m < kMarkers; ++m) markers[m] = 0.5 * (examples[0].markers[m] + examples[5].markers[m]);
  ExampleFrame frame;
  shapes->coefficients(markers, frame);
  EXPECT_GT(frame.gate, 0.0);
  EXPECT_EQ(frame.inside_gate, 0.0);
  auto positions = base_positions();
  auto normals = base_normals();
  ParallelFor pool(2);
  shapes->apply(frame, positions, normals, &pool);
  const auto rest = base_positions();
  double outside_moved = 0.0;
  for (int v = 0; v < kVertices; ++v)
    if (inside[v]) {
      EXPECT_EQ(positions[v], rest[v]) << v;
      EXPECT_EQ(normals[v], glm::dvec3(0, 0, 1)) << v;
    } else {
      outside_moved = std::max(outside_moved, glm::distance(positions[v], rest[v]));
    }
  EXPECT_GT(outside_moved, 1e-3);
}

TEST(ExampleShapes, StoredResidualsAreWithinTheirPrecisionAndApplyAsStored) {
  // Examples whose residuals differ in size by four orders of magnitude: each stored value is within
  // 1/65532 of the largest of its vertex and row, and a frame adds exactly what is stored.
  Synthetic s = make_synthetic(6, 11);
  const double sizes[6] = {1e-3, 0.1, 10.0, 1.0, 0.01, 3.0};
  for (int j = 0; j < 6; ++j)
    for (int v = 0; v < kVertices; ++v) {
      s.examples[j].position_residual[v] *= sizes[j];
      s.examples[j].normal_residual[v] *= sizes[j] * 0.1;
    }
  for (auto& e : s.examples) e.position_residual[7] *= 1e-33;  // a scale in single precision's subnormals
  ExampleShapeOptions options;
  options.ridge = 1e-3;
  options.gate = std::array<double, 2>{0.0, 0.0};  // always open
  auto shapes = make_example_shapes(s.rest, {}, s.examples, options);
  ASSERT_TRUE(shapes) << shapes.error().message;
  const std::vector<float> stored = shapes->basis();
  const size_t rows = shapes->stride();
  ASSERT_EQ(shapes->vertices().size(), static_cast<size_t>(kVertices));
  for (size_t i = 0; i < shapes->vertices().size(); ++i) {
    const int v = shapes->vertices()[i];
    for (int r = 0; r < 6; ++r) {
      double largest = 0.0;
      std::vector<double> truth(6);
      for (int j = 0; j < 6; ++j) {
        const glm::dvec3 value =
            in_head_frame(s, j, r < 3 ? s.examples[j].position_residual[v] : s.examples[j].normal_residual[v]);
        truth[j] = value[r % 3];
        largest = std::max(largest, std::abs(truth[j]));
      }
      const double within = v == 7 && r < 3 ? 0.05 * largest : largest / 65532.0 + 1e-7 * largest;
      for (int j = 0; j < 6; ++j) ASSERT_NEAR(stored[(i * 6 + r) * rows + j], truth[j], within) << v << " " << r;
    }
  }
  ExampleFrame frame;
  shapes->coefficients(s.examples[2].markers, frame);
  ASSERT_EQ(frame.gate, 1.0);
  auto positions = base_positions(), threaded = base_positions();
  auto normals = base_normals(), threaded_normals = base_normals();
  shapes->apply(frame, positions, normals, nullptr);
  ParallelFor pool(3);
  shapes->apply(frame, threaded, threaded_normals, &pool);
  const auto base = base_positions();
  for (size_t i = 0; i < shapes->vertices().size(); ++i) {
    const int v = shapes->vertices()[i];
    glm::dvec3 sum(0.0), normal(0.0);
    for (int j = 0; j < 6; ++j)
      for (int c = 0; c < 3; ++c) {
        sum[c] += frame.weights[j] * stored[(i * 6 + c) * rows + j];
        normal[c] += frame.weights[j] * stored[(i * 6 + 3 + c) * rows + j];
      }
    EXPECT_NEAR(glm::distance(positions[v] - base[v], frame.head.rotation * sum), 0.0, 1e-5 * glm::length(sum) + 1e-9);
    EXPECT_NEAR(glm::distance(normals[v], glm::normalize(glm::dvec3(0, 0, 1) + frame.head.rotation * normal)), 0.0,
                1e-6);
    EXPECT_EQ(positions[v], threaded[v]);
    EXPECT_EQ(normals[v], threaded_normals[v]);
  }
  // The loops built for plain x86-64 agree with those that ran (AVX2's, where this CPU has it).
  auto plain = base_positions();
  auto plain_normals = base_normals();
  shapes->apply(frame, plain, plain_normals, &pool, true);
  for (int v = 0; v < kVertices; ++v) {
    EXPECT_NEAR(glm::distance(plain[v], threaded[v]), 0.0, 1e-6 * glm::distance(threaded[v], base[v]) + 1e-12) << v;
    EXPECT_NEAR(glm::distance(plain_normals[v], threaded_normals[v]), 0.0, 1e-6) << v;
  }
}

TEST(ExampleShapes, RigidPiecesAreCorrectedByOneMapEach) {
  // Vertices 0–26 and 27–59 (listed backwards) two rigid pieces: in every example each one's residual is
  // the difference of two rigid motions, (R − I)(x − c) + t, and its normal residual (R − I) n. Given as
  // pieces, each is corrected by one map per example, as the per-vertex residuals would correct it; the
  // other vertices (random residuals) are not an affine piece and stay per vertex.
  Synthetic s = make_synthetic(5, 3);
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<glm::dvec3> rest(kVertices), rest_normals(kVertices);
  for (int v = 0; v < kVertices; ++v) {
    rest[v] = glm::dvec3(uniform(random), uniform(random), uniform(random)) * 5.0;
    rest_normals[v] = glm::normalize(glm::dvec3(uniform(random), uniform(random), uniform(random)));
  }
  std::vector<int> first, second, other;
  for (int v = 0; v < kVertices; ++v) (v < 27 ? first : v < 60 ? second : other).push_back(v);
  std::reverse(second.begin(), second.end());
  for (auto& e : s.examples)
    for (const std::vector<int>* rigid : {&first, &second}) {
      const glm::dmat3 turn = glm::dmat3(
          glm::rotate(glm::dmat4(1.0), 0.2 * uniform(random), glm::normalize(glm::dvec3(1, uniform(random), 2))));
      const glm::dvec3 shift(uniform(random), uniform(random), uniform(random));
      for (int v : *rigid) {
        e.position_residual[v] = (turn - glm::dmat3(1.0)) * rest[v] + shift * 0.1;
        e.normal_residual[v] = (turn - glm::dmat3(1.0)) * rest_normals[v];
      }
    }
  ExampleShapeOptions options;
  options.ridge = 1e-3;
  options.gate = std::array<double, 2>{0.0, 0.0};
  auto per_vertex = make_example_shapes(s.rest, {}, s.examples, options);
  options.pieces = {first, second, other};
  options.rest_positions = rest;
  options.rest_normals = rest_normals;
  auto mapped = make_example_shapes(s.rest, {}, s.examples, options);
  ASSERT_TRUE(per_vertex && mapped);
  EXPECT_EQ(per_vertex->report().affine_vertices, 0);
  EXPECT_EQ(mapped->report().affine_vertices, 60);
  EXPECT_EQ(mapped->report().affine_pieces, 2);
  EXPECT_EQ(mapped->report().vertices, kVertices);

  std::vector<glm::dvec3> moved = s.examples[1].markers;
  for (int m = 0; m < kMarkers; ++m) moved[m] += 0.5 * (s.examples[3].markers[m] - s.rest[m]);
  ExampleFrame frame;
  mapped->coefficients(moved, frame);
  auto a = base_positions(), b = base_positions();
  auto an = base_normals(), bn = base_normals();
  ParallelFor pool(2);
  per_vertex->apply(frame, a, an, &pool);
  mapped->apply(frame, b, bn, &pool);
  double weight = 0.0;
  for (double w : frame.weights) weight += std::abs(w);
  for (int v = 0; v < kVertices; ++v) {
    EXPECT_NEAR(glm::distance(a[v], b[v]), 0.0, weight * 1.5 * 1.7321 / 65532.0 * 5.0) << v;
    EXPECT_NEAR(glm::distance(an[v], bn[v]), 0.0, 1e-4) << v;
  }
  // What the GPU is given for the piece's vertices is the map's value there.
  const std::vector<float> stored = mapped->basis();
  const size_t rows = mapped->stride();
  for (size_t i = 0; i < mapped->vertices().size(); ++i) {
    const int v = mapped->vertices()[i];
    if (v >= 60) continue;
    for (int j = 0; j < 5; ++j) {
      const glm::dvec3 p = in_head_frame(s, j, s.examples[j].position_residual[v]);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(stored[(i * 6 + c) * rows + j], p[c], 1e-5) << v;
    }
  }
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
