// Template fit: Umeyama recovers a known similarity exactly and refuses collinear points; the default
// scene's markers carried onto the same head under a similarity (×10, rotated, moved) are recovered
// exactly; under an added smooth warp (jaw lengthened, mid-face pushed forward, cheeks widened) the
// non-rigid fit from 9 landmarks beats the similarity alone on the other markers; the fit does not depend
// on the target's units; projected markers lie on the target surface.
#include "geometry/template_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "geometry/procedural_head.h"
#include "test_support.h"

namespace facewarp {
namespace {

struct NamedMarkers {
  std::vector<std::string> names;
  std::vector<glm::dvec3> positions;  // cm, on the procedural head
};

// The markers of the shipped default scene, the template of these tests.
const NamedMarkers& default_markers() {
  static const NamedMarkers markers = [] {
    std::ifstream file(test::source_dir() / "scenes/default.json");
    const auto scene = nlohmann::json::parse(file);
    NamedMarkers result;
    for (const auto& marker : scene.at("markers")) {
      result.names.push_back(marker.at("name").get<std::string>());
      const auto& p = marker.at("position");
      result.positions.push_back({p[0].get<double>(), p[1].get<double>(), p[2].get<double>()});
    }
    return result;
  }();
  return markers;
}

// What a rigger clicks: the eye corners, the nose tip, the mouth corners, the chin and the forehead centre.
// Without a landmark above the eyes the correction extrapolates the jaw's stretch over the forehead (other
// markers' RMS error 3.5 mm against 4.9 mm for the similarity, in the warp test below).
const std::vector<std::string> landmark_names = {"eye_outer_L",  "eye_outer_R", "eye_inner_L",
                                                 "eye_inner_R",  "nose_tip",    "lip_corner_L",
                                                 "lip_corner_R", "chin",        "forehead_mid"};

std::vector<size_t> landmark_indices() {
  std::vector<size_t> indices;
  const auto& names = default_markers().names;
  for (const auto& name : landmark_names) {
    auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    indices.push_back(static_cast<size_t>(it - names.begin()));
  }
  return indices;
}

std::vector<glm::dvec3> pick(const std::vector<glm::dvec3>& points, const std::vector<size_t>& indices) {
  std::vector<glm::dvec3> result;
  for (size_t i : indices) result.push_back(points[i]);
  return result;
}

// The target's similarity: millimetres, turned and moved.
SimilarityTransform target_similarity() {
  return {.scale = 10.0,
          .rotation = glm::mat3_cast(glm::angleAxis(0.7, glm::normalize(glm::dvec3(0.2, 1.0, -0.4)))),
          .translation = {150.0, -40.0, 620.0}};
}

// A smooth non-rigid change of the head's shape, in template cm: another face's proportions (7% narrower,
// 4% deeper), the jaw lengthened (by 1.2 cm at the chin), the mid-face pushed forward (0.6 cm at the
// nose) and the cheeks widened (up to ~0.5 cm).
glm::dvec3 warp(const glm::dvec3& p) {
  glm::dvec3 q(0.93 * p.x, p.y, 1.04 * p.z);
  const double below = std::max(0.0, 1.0 - p.y);
  q.y -= 0.012 * below * below;
  const glm::dvec3 d = p - glm::dvec3(0.0, -1.0, 10.0);
  q.z += 0.6 * std::exp(-glm::dot(d, d) / (2.0 * 5.0 * 5.0));
  q.x += 0.08 * p.x * std::exp(-(p.y + 3.0) * (p.y + 3.0) / (2.0 * 4.0 * 4.0));
  return q;
}

std::vector<glm::dvec3> map_points(const std::vector<glm::dvec3>& points, bool warped) {
  std::vector<glm::dvec3> result;
  for (const auto& p : points) result.push_back(target_similarity().apply(warped ? warp(p) : p));
  return result;
}

double rms(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b, const std::vector<size_t>& skip = {}) {
  double sum = 0.0;
  size_t count = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::find(skip.begin(), skip.end(), i) != skip.end()) continue;
    sum += glm::dot(a[i] - b[i], a[i] - b[i]);
    ++count;
  }
  return std::sqrt(sum / static_cast<double>(count));
}

double max_distance(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::distance(a[i], b[i]));
  return worst;
}

TEST(TemplateFitSimilarity, RecoversAKnownTransformExactly) {
  const std::vector<glm::dvec3> from = {{0, 0, 0}, {1, 0.2, 0}, {0.3, 1, 0.1}, {-0.4, 0.5, 1.2}, {2, -1, 0.5}};
  const SimilarityTransform known{
      .scale = 3.7,
      .rotation = glm::mat3_cast(glm::angleAxis(2.3, glm::normalize(glm::dvec3(-0.5, 0.1, 0.8)))),
      .translation = {-4, 9, 2.5}};
  std::vector<glm::dvec3> to;
  for (const auto& p : from) to.push_back(known.apply(p));
  for (size_t count : {size_t{3}, from.size()}) {  // 3 points determine it too
    auto fitted = best_similarity_transform(std::span(from).first(count), std::span(to).first(count));
    ASSERT_TRUE(fitted.ok()) << fitted.error().message;
    EXPECT_NEAR(fitted->scale, known.scale, 1e-9);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(fitted->rotation[c][r], known.rotation[c][r], 1e-9);
    EXPECT_NEAR(glm::distance(fitted->translation, known.translation), 0.0, 1e-9);
  }
}

TEST(TemplateFitSimilarity, MirroredPointsStillGiveAProperRotation) {
  const std::vector<glm::dvec3> from = {{0, 0, 0}, {1, 0.2, 0}, {0.3, 1, 0.1}, {-0.4, 0.5, 1.2}};
  std::vector<glm::dvec3> to;
  for (const auto& p : from) to.push_back({-p.x, p.y, p.z});
  auto fitted = best_similarity_transform(from, to);
  ASSERT_TRUE(fitted.ok()) << fitted.error().message;
  EXPECT_NEAR(glm::determinant(fitted->rotation), 1.0, 1e-12);
  EXPECT_GT(fitted->scale, 0.0);
}

TEST(TemplateFitSimilarity, RefusesCollinearAndTooFewPoints) {
  const std::vector<glm::dvec3> line = {{0, 0, 0}, {1, 2, 3}, {2, 4, 6}, {-1, -2, -3}};
  const std::vector<glm::dvec3> spread = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  auto collinear = best_similarity_transform(line, spread);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.error().message.find("collinear"), std::string::npos) << collinear.error().message;
  auto collinear_target = best_similarity_transform(spread, line);
  ASSERT_FALSE(collinear_target.ok());
  EXPECT_NE(collinear_target.error().message.find("target points are collinear"), std::string::npos)
      << collinear_target.error().message;
  auto two = best_similarity_transform(std::span(spread).first(2), std::span(spread).first(2));
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.error().message.find("at least 3"), std::string::npos) << two.error().message;
  auto mismatched = best_similarity_transform(spread, std::span(spread).first(3));
  EXPECT_FALSE(mismatched.ok());
}

TEST(TemplateFit, PureSimilarityIsRecoveredExactly) {
  const auto& markers = default_markers().positions;
  const auto indices = landmark_indices();
  const auto target = map_points(markers, false);
  const double size = 10.0 * 20.0;  // the head is ~20 cm across
  for (bool non_rigid : {false, true}) {
    auto fit = fit_template(pick(markers, indices), pick(target, indices), markers, {.non_rigid = non_rigid});
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_NEAR(fit->similarity.scale, 10.0, 1e-9);
    EXPECT_LT(max_distance(fit->markers, target), 1e-9 * size) << non_rigid;
    EXPECT_LT(fit->landmark_rms_similarity, 1e-9 * size);
    EXPECT_LT(fit->landmark_rms, 1e-9 * size);
  }
}

TEST(TemplateFit, NonRigidPartBeatsTheSimilarityUnderAWarp) {
  const auto& markers = default_markers().positions;
  const auto indices = landmark_indices();
  const auto target = map_points(markers, true);
  auto rigid = fit_template(pick(markers, indices), pick(target, indices), markers, {.non_rigid = false});
  auto smooth = fit_template(pick(markers, indices), pick(target, indices), markers);
  auto exact = fit_template(pick(markers, indices), pick(target, indices), markers, {.smoothness = 0.0});
  ASSERT_TRUE(rigid.ok()) << rigid.error().message;
  ASSERT_TRUE(smooth.ok()) << smooth.error().message;
  ASSERT_TRUE(exact.ok()) << exact.error().message;
  const double rigid_error = rms(rigid->markers, target, indices), smooth_error = rms(smooth->markers, target, indices),
               exact_error = rms(exact->markers, target, indices);
  std::printf(
      "other markers' RMS error, mm: similarity %.3f, non-rigid (smoothness 0.05) %.3f, (0) %.3f; landmark RMS "
      "%.3g, %.3g, %.3g\n",
      rigid_error, smooth_error, exact_error, rigid->landmark_rms, smooth->landmark_rms, exact->landmark_rms);
  // Measured: the other 72 markers' RMS error is 4.35 mm after the similarity, 1.84 mm after the non-rigid
  // fit (1.80 mm interpolating exactly); the landmarks' RMS residual 3.05 mm, 0.105 mm and 0.
  EXPECT_EQ(rigid->landmark_rms, rigid->landmark_rms_similarity);
  EXPECT_LT(exact->landmark_rms, 1e-9 * 200.0);  // interpolates the landmarks
  EXPECT_LT(smooth->landmark_rms, 0.1 * smooth->landmark_rms_similarity);
  EXPECT_LT(smooth_error, 0.6 * rigid_error);
  EXPECT_LT(exact_error, 0.6 * rigid_error);
}

TEST(TemplateFit, DoesNotDependOnTheTargetUnits) {
  const auto& markers = default_markers().positions;
  const auto indices = landmark_indices();
  const auto target = map_points(markers, true);
  std::vector<glm::dvec3> target_cm;
  for (const auto& p : target) target_cm.push_back(0.1 * p);
  auto mm = fit_template(pick(markers, indices), pick(target, indices), markers);
  auto cm = fit_template(pick(markers, indices), pick(target_cm, indices), markers);
  ASSERT_TRUE(mm.ok() && cm.ok());
  for (size_t i = 0; i < markers.size(); ++i) EXPECT_LT(glm::distance(mm->markers[i], 10.0 * cm->markers[i]), 1e-9);
}

TEST(TemplateFit, ProjectedMarkersLieOnTheTargetSurface) {
  Mesh target_mesh = make_procedural_head().mesh;
  for (auto& p : target_mesh.positions) p = target_similarity().apply(warp(p));
  const TriangleBvh bvh(target_mesh);
  const double size = target_mesh.bounding_diagonal();
  const auto& markers = default_markers().positions;
  const auto indices = landmark_indices();
  const auto target = map_points(markers, true);
  auto fit = fit_template(pick(markers, indices), pick(target, indices), markers);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const auto projected = project_onto_surface(bvh, fit->markers);
  ASSERT_EQ(projected.size(), markers.size());
  double before = 0.0;
  for (size_t i = 0; i < projected.size(); ++i) {
    before = std::max(before, bvh.closest_point(fit->markers[i]).distance);
    EXPECT_LT(bvh.closest_point(projected[i]).distance, 1e-9 * size) << default_markers().names[i];
    EXPECT_LE(glm::distance(projected[i], fit->markers[i]), bvh.closest_point(fit->markers[i]).distance + 1e-9 * size);
  }
  std::printf("largest distance of a fitted marker to the target surface before projection: %.3f mm\n", before);
  EXPECT_LT(rms(projected, target, indices), rms(fit->markers, target, indices) * 1.5);
}

TEST(TemplateFit, FewLandmarksGiveTheSimilarityOnly) {
  const auto& markers = default_markers().positions;
  const auto indices = landmark_indices();
  const auto target = map_points(markers, true);
  const std::vector<size_t> four(indices.begin(), indices.begin() + 4);
  auto fit = fit_template(pick(markers, four), pick(target, four), markers);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EQ(fit->landmark_rms, fit->landmark_rms_similarity);
  auto rigid = best_similarity_transform(pick(markers, four), pick(target, four));
  ASSERT_TRUE(rigid.ok());
  for (size_t i = 0; i < markers.size(); ++i) EXPECT_EQ(fit->markers[i], rigid->apply(markers[i]));
}

TEST(TemplateFit, RefusesBadInput) {
  const std::vector<glm::dvec3> plane = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 0.5, 0}};
  std::vector<glm::dvec3> moved;
  for (const auto& p : plane) moved.push_back(p + glm::dvec3(0.1 * p.y, 0, 0.05 * p.x * p.x));
  auto coplanar = fit_template(plane, moved, plane);
  ASSERT_FALSE(coplanar.ok());
  EXPECT_NE(coplanar.error().message.find("coplanar"), std::string::npos) << coplanar.error().message;
  EXPECT_TRUE(fit_template(plane, moved, plane, {.non_rigid = false}).ok());
  EXPECT_FALSE(fit_template(plane, moved, plane, {.smoothness = -1.0, .non_rigid = false}).ok());
  const std::vector<glm::dvec3> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  auto collinear = fit_template(line, line, line);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.error().message.find("landmarks"), std::string::npos) << collinear.error().message;
}

}  // namespace
}  // namespace facewarp
