// The RBF deformer: exact at rest, interpolates the markers, reproduces every affine motion (positions and
// normals), is local and continuous, agrees between its two per-frame evaluations and across thread
// counts, and rejects degenerate marker layouts with messages that name the markers.
#include "geometry/rbf_deformer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

namespace facewarp {
namespace {

using Kernel = RbfOptions::Kernel;

struct Scene {
  std::vector<glm::dvec3> markers, vertices;
};

glm::dvec3 on_face(std::mt19937& random) {
  std::uniform_real_distribution<double> angle(-1.3, 1.3), height(-1.0, 1.0), depth(-0.5, 0.5);
  double a = angle(random), h = height(random);
  return {8.0 * std::sin(a), 11.0 * h, 9.0 * std::cos(a) + depth(random)};
}

// Markers scattered over a face-sized half-ellipsoid shell (cm), at least 1.5 cm apart as on a performer,
// vertices in and around the shell.
Scene make_scene(int marker_count, int vertex_count, unsigned seed = 7) {
  std::mt19937 random(seed);
  Scene scene;
  while (scene.markers.size() < static_cast<std::size_t>(marker_count)) {
    glm::dvec3 p = on_face(random);
    if (std::all_of(scene.markers.begin(), scene.markers.end(), [&](auto& q) { return glm::distance(p, q) >= 1.5; }))
      scene.markers.push_back(p);
  }
  for (int i = 0; i < vertex_count; ++i) scene.vertices.push_back(on_face(random));
  return scene;
}

std::vector<glm::dvec3> jittered(const std::vector<glm::dvec3>& points, double amount, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> offset(-amount, amount);
  std::vector<glm::dvec3> moved = points;
  for (auto& p : moved) p += glm::dvec3(offset(random), offset(random), offset(random));
  return moved;
}

struct Affine {
  glm::dmat3 linear{1.0};
  glm::dvec3 translation{0.0};
  glm::dvec3 operator()(const glm::dvec3& p) const { return linear * p + translation; }
};

Affine rotation_scale_translation() {
  glm::dquat q = glm::angleAxis(0.7, glm::normalize(glm::dvec3(1, 2, -0.5)));
  return {1.3 * glm::mat3_cast(q), {2.0, -5.0, 3.5}};
}

Affine shear() {
  glm::dmat3 s(1.0);
  s[1][0] = 0.4;    // x += 0.4 y
  s[2][1] = -0.25;  // y -= 0.25 z
  return {s, {-1.0, 0.5, 0.0}};
}

std::vector<glm::dvec3> transformed(const Affine& map, const std::vector<glm::dvec3>& points) {
  std::vector<glm::dvec3> out;
  for (const auto& p : points) out.push_back(map(p));
  return out;
}

double max_distance(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::distance(a[i], b[i]));
  return worst;
}

// Every kernel with both per-frame evaluations (precomputed influence rows, kernels on the fly).
struct Variant {
  Kernel kernel;
  bool precomputed;
};
const Variant variants[] = {
    {Kernel::linear, true}, {Kernel::linear, false}, {Kernel::cubic, true}, {Kernel::cubic, false}};

RbfOptions options_for(const Variant& variant) {
  RbfOptions options;
  options.kernel = variant.kernel;
  options.max_influence_bytes = variant.precomputed ? RbfOptions{}.max_influence_bytes : 0;
  return options;
}

std::string name(const Variant& variant) {
  return std::string(variant.kernel == Kernel::linear ? "linear" : "cubic") +
         (variant.precomputed ? ", precomputed" : ", on the fly");
}

RbfDeformer make(const Scene& scene, const RbfOptions& options) {
  auto deformer = make_rbf_deformer(scene.markers, scene.vertices, options);
  if (!deformer) throw std::runtime_error(deformer.error().message);
  return std::move(*deformer);
}

std::vector<glm::dvec3> deformed(RbfDeformer& deformer, const std::vector<glm::dvec3>& markers) {
  std::vector<glm::dvec3> out(static_cast<std::size_t>(deformer.vertex_count()));
  deformer.deform(markers, out);
  return out;
}

TEST(RbfDeformer, RestMarkersReproduceTheMesh) {
  Scene scene = make_scene(60, 3000);
  for (const Variant& variant : variants) {
    RbfDeformer deformer = make(scene, options_for(variant));
    EXPECT_EQ(deformer.precomputed_influence(), variant.precomputed);
    const double face_size = 22.0;
    EXPECT_LE(max_distance(deformed(deformer, scene.markers), scene.vertices), 1e-12 * face_size) << name(variant);
  }
}

TEST(RbfDeformer, InterpolatesTheMarkers) {
  Scene scene = make_scene(60, 500);
  scene.vertices.insert(scene.vertices.end(), scene.markers.begin(), scene.markers.end());
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.5, 11);
  for (const Variant& variant : variants) {
    RbfDeformer deformer = make(scene, options_for(variant));
    std::vector<glm::dvec3> out = deformed(deformer, moved);
    for (std::size_t i = 0; i < moved.size(); ++i)
      EXPECT_LE(glm::distance(out[500 + i], moved[i]), 1e-9) << name(variant) << ", marker " << i;
  }
}

TEST(RbfDeformer, ReproducesAffineMotionsExactly) {
  Scene scene = make_scene(80, 2000);
  scene.vertices.push_back({40.0, -35.0, 60.0});  // far outside the markers: the affine part extrapolates
  for (const Affine& map : {rotation_scale_translation(), shear()})
    for (const Variant& variant : variants)
      for (double regularization : {0.0, 0.5}) {
        RbfOptions options = options_for(variant);
        options.regularization = regularization;
        RbfDeformer deformer = make(scene, options);
        EXPECT_LE(max_distance(deformed(deformer, transformed(map, scene.markers)), transformed(map, scene.vertices)),
                  1e-9)
            << name(variant) << ", λ = " << regularization;
      }
}

TEST(RbfDeformer, RegularizationSmoothsInsteadOfInterpolating) {
  Scene scene = make_scene(60, 0);
  scene.vertices = scene.markers;
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.5, 5);
  for (Kernel kernel : {Kernel::linear, Kernel::cubic}) {
    double previous_error = 0.0;
    for (double regularization : {0.01, 1.0, 100.0}) {
      RbfOptions options;
      options.kernel = kernel;
      options.regularization = regularization * (kernel == Kernel::cubic ? 100.0 : 1.0);
      RbfDeformer deformer = make(scene, options);
      double error = max_distance(deformed(deformer, moved), moved);
      EXPECT_GT(error, previous_error);  // more smoothing, further from the markers
      EXPECT_LT(error, 1.5 * std::sqrt(3.0));
      previous_error = error;
    }
  }
}

TEST(RbfDeformer, MovingOneMarkerMovesNearbyVerticesMost) {
  Scene scene = make_scene(80, 6000);
  const std::size_t moved_marker = 17;
  std::vector<glm::dvec3> moved = scene.markers;
  moved[moved_marker] += glm::dvec3(0.0, 0.0, 1.0);
  for (const Variant& variant : variants) {
    RbfDeformer deformer = make(scene, options_for(variant));
    std::vector<glm::dvec3> out = deformed(deformer, moved);
    // Mean displacement by distance from the moved marker, in rings of 2 cm.
    std::vector<double> sum(8, 0.0), count(8, 0.0);
    for (std::size_t i = 0; i < out.size(); ++i) {
      auto ring = static_cast<std::size_t>(glm::distance(scene.vertices[i], scene.markers[moved_marker]) / 2.0);
      if (ring >= sum.size()) continue;
      sum[ring] += glm::distance(out[i], scene.vertices[i]);
      count[ring] += 1.0;
    }
    ASSERT_GT(count[0], 0.0);
    for (std::size_t ring = 1; ring < sum.size(); ++ring)
      if (count[ring] > 20.0) {
        EXPECT_LT(sum[ring] / count[ring], sum[0] / count[0]) << name(variant) << ", ring " << ring;
      }
    EXPECT_LT(sum[6] / count[6], 0.5 * sum[0] / count[0]) << name(variant);
  }
}

TEST(RbfDeformer, IsContinuous) {
  Scene scene = make_scene(50, 0);
  // A dense line through a marker (where the linear kernel has its crease) and across the face.
  const double step = 1e-3;
  for (int k = -5000; k <= 5000; ++k) scene.vertices.push_back(scene.markers[3] + k * step * glm::dvec3(0.6, 0.8, 0.0));
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.0, 2);
  for (const Variant& variant : variants) {
    RbfDeformer deformer = make(scene, options_for(variant));
    std::vector<glm::dvec3> out = deformed(deformer, moved);
    double largest_jump = 0.0;
    for (std::size_t i = 1; i < out.size(); ++i)
      largest_jump = std::max(largest_jump, glm::distance(out[i], out[i - 1]));
    EXPECT_LT(largest_jump, 5.0 * step) << name(variant);  // Lipschitz: no tears or spikes
  }
}

TEST(RbfDeformer, NormalsFollowAffineMotionsExactly) {
  Scene scene = make_scene(70, 3000);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
  std::vector<glm::dvec3> normals;
  for (std::size_t i = 0; i < scene.vertices.size(); ++i)
    normals.push_back(glm::normalize(glm::dvec3(coordinate(random), coordinate(random), coordinate(random))));
  for (const Affine& map : {rotation_scale_translation(), shear()})
    for (const Variant& variant : variants) {
      RbfDeformer deformer = make(scene, options_for(variant));
      deformed(deformer, transformed(map, scene.markers));
      std::vector<glm::dvec3> out(normals.size());
      deformer.deform_normals(normals, out);
      glm::dmat3 normal_map = glm::transpose(glm::inverse(map.linear));
      for (std::size_t i = 0; i < normals.size(); ++i)
        ASSERT_LE(glm::distance(out[i], glm::normalize(normal_map * normals[i])), 1e-9) << name(variant) << ", " << i;
    }
}

TEST(RbfDeformer, NormalsAreTheInverseTransposedJacobian) {
  // Central differences of positions evaluated in double (kernels on the fly) give the Jacobian at a few
  // points away from the markers; the normals of both evaluations must match it.
  Scene scene = make_scene(40, 0, 9);
  std::vector<glm::dvec3> points = {{1.0, 2.0, 7.0}, {-3.0, -4.0, 8.5}, {5.0, 6.0, 5.0}};
  const double h = 1e-5;
  for (const auto& p : points)
    for (int l = 0; l < 3; ++l)
      for (double sign : {-1.0, 1.0}) {
        glm::dvec3 q = p;
        q[l] += sign * h;
        scene.vertices.push_back(q);
      }
  scene.vertices.insert(scene.vertices.end(), points.begin(), points.end());
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.5, 4);
  const glm::dvec3 normal = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
  std::vector<glm::dvec3> rest_normals(scene.vertices.size(), normal), normals(scene.vertices.size());
  for (Kernel kernel : {Kernel::linear, Kernel::cubic}) {
    RbfDeformer on_the_fly = make(scene, options_for({kernel, false}));
    std::vector<glm::dvec3> out = deformed(on_the_fly, moved);
    for (bool precomputed : {false, true}) {
      RbfDeformer deformer = make(scene, options_for({kernel, precomputed}));
      deformed(deformer, moved);
      deformer.deform_normals(rest_normals, normals);
      for (std::size_t k = 0; k < points.size(); ++k) {
        glm::dmat3 jacobian;
        for (int l = 0; l < 3; ++l) jacobian[l] = (out[6 * k + 2 * l + 1] - out[6 * k + 2 * l]) / (2.0 * h);
        glm::dvec3 expected = glm::normalize(glm::transpose(glm::inverse(jacobian)) * normal);
        EXPECT_LE(glm::distance(normals[6 * points.size() + k], expected), 1e-6)
            << name({kernel, precomputed}) << ", point " << k;
      }
    }
  }
}

TEST(RbfDeformer, NormalsBeforeAnyFrameAreTheRestNormals) {
  Scene scene = make_scene(20, 100);
  RbfDeformer deformer = make(scene, {});
  std::vector<glm::dvec3> rest(100, glm::dvec3(0.0, 0.0, 2.0)), out(100);
  deformer.deform_normals(rest, out);
  for (const auto& n : out) EXPECT_EQ(n, glm::dvec3(0.0, 0.0, 1.0));
}

TEST(RbfDeformer, BothEvaluationsAgree) {
  Scene scene = make_scene(100, 5000);
  std::vector<glm::dvec3> moved = jittered(transformed(rotation_scale_translation(), scene.markers), 1.0, 8);
  for (Kernel kernel : {Kernel::linear, Kernel::cubic}) {
    RbfOptions options;
    options.kernel = kernel;
    RbfDeformer precomputed = make(scene, options);
    options.max_influence_bytes = 0;
    RbfDeformer on_the_fly = make(scene, options);
    // Float rows carry only the non-affine part of the motion (≈ 1 cm here): ~1e-6 of it.
    EXPECT_LE(max_distance(deformed(precomputed, moved), deformed(on_the_fly, moved)), 1e-5);
  }
}

TEST(RbfDeformer, ThreadCountDoesNotChangeTheResult) {
  Scene scene = make_scene(50, 20000);
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.0, 6);
  std::vector<glm::dvec3> normals(scene.vertices.size(), glm::dvec3(0.0, 0.0, 1.0));
  for (const Variant& variant : variants) {
    RbfOptions options = options_for(variant);
    options.threads = 1;
    RbfDeformer single = make(scene, options);
    options.threads = 3;
    RbfDeformer several = make(scene, options);
    EXPECT_EQ(deformed(single, moved), deformed(several, moved)) << name(variant);
    std::vector<glm::dvec3> single_normals(normals.size()), several_normals(normals.size());
    single.deform_normals(normals, single_normals);
    several.deform_normals(normals, several_normals);
    EXPECT_EQ(single_normals, several_normals) << name(variant);
  }
}

TEST(RbfDeformer, IsScaleInvariant) {
  // Centimetres to 10 µm units: the same deformation, to 1e-9 of the scaled face size.
  const double factor = 1000.0, scaled_face_size = 22.0 * factor;
  Scene scene = make_scene(40, 1000);
  std::vector<glm::dvec3> moved = jittered(scene.markers, 1.0, 12);
  Scene scaled = scene;
  for (auto& p : scaled.markers) p *= factor;
  for (auto& p : scaled.vertices) p *= factor;
  std::vector<glm::dvec3> scaled_moved = moved;
  for (auto& p : scaled_moved) p *= factor;
  for (Kernel kernel : {Kernel::linear, Kernel::cubic}) {
    RbfOptions options;
    options.kernel = kernel;
    RbfDeformer deformer = make(scene, options), scaled_deformer = make(scaled, options);
    std::vector<glm::dvec3> out = deformed(deformer, moved), scaled_out = deformed(scaled_deformer, scaled_moved);
    for (auto& p : out) p *= factor;
    EXPECT_LE(max_distance(out, scaled_out), 1e-9 * scaled_face_size)
        << (kernel == Kernel::linear ? "linear" : "cubic");
  }
}

TEST(RbfDeformer, MovedDeformerKeepsWorking) {
  Scene scene = make_scene(30, 5000);
  RbfDeformer first = make(scene, {});
  RbfDeformer second = std::move(first);
  first = make(make_scene(10, 10), {});
  first = std::move(second);
  EXPECT_EQ(first.marker_count(), 30);
  EXPECT_EQ(first.vertex_count(), 5000);
  EXPECT_LE(max_distance(deformed(first, scene.markers), scene.vertices), 1e-12);
}

TEST(RbfDeformer, WrongSizesAreProgrammerErrors) {
  Scene scene = make_scene(10, 10);
  RbfDeformer deformer = make(scene, {});
  std::vector<glm::dvec3> out(10), too_few(9);
  EXPECT_THROW(deformer.deform(too_few, out), std::logic_error);
  EXPECT_THROW(deformer.deform(scene.markers, too_few), std::logic_error);
  std::vector<glm::dvec3> gap = scene.markers;
  gap[4].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(deformer.deform(gap, out), std::logic_error);
  EXPECT_THROW(deformer.deform_normals(too_few, out), std::logic_error);
}

std::string error_of(std::span<const glm::dvec3> markers, std::span<const glm::dvec3> vertices = {},
                     RbfOptions options = {}) {
  auto deformer = make_rbf_deformer(markers, vertices, options);
  return deformer ? "" : deformer.error().message;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(RbfDeformer, RejectsDegenerateMarkerLayouts) {
  std::vector<glm::dvec3> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_PRED2(contains, error_of(three), "3 markers given, at least 4");

  std::vector<glm::dvec3> coplanar;
  for (int i = 0; i < 12; ++i) coplanar.push_back({std::cos(i), std::sin(2.0 * i), 0.0});
  coplanar = transformed(rotation_scale_translation(), coplanar);
  EXPECT_PRED2(contains, error_of(coplanar), "coplanar");
  EXPECT_PRED2(contains, error_of(coplanar), "affine part");

  std::vector<glm::dvec3> collinear;
  for (int i = 0; i < 6; ++i) collinear.push_back({1.0 * i, 2.0 * i, -1.0 * i});
  EXPECT_PRED2(contains, error_of(collinear), "collinear");

  std::vector<glm::dvec3> coincident = make_scene(10, 0).markers;
  coincident[7] = coincident[2];
  EXPECT_PRED2(contains, error_of(coincident), "2 and 7");

  std::vector<glm::dvec3> markers = make_scene(10, 0).markers;
  std::vector<glm::dvec3> not_finite = markers;
  not_finite[5].x = std::numeric_limits<double>::infinity();
  EXPECT_PRED2(contains, error_of(not_finite), "rest marker 5 is not finite");
  std::vector<glm::dvec3> vertices(4, glm::dvec3(1.0));
  vertices[3].z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_PRED2(contains, error_of(markers, vertices), "rest vertex 3 is not finite");

  RbfOptions negative;
  negative.regularization = -1.0;
  EXPECT_PRED2(contains, error_of(markers, {}, negative), "regularization");
  EXPECT_EQ(error_of(markers), "");
}

}  // namespace
}  // namespace facewarp
