// Carrying a marker template (another head's marker layout, in its own coordinates and units) onto a new
// head from a few landmarks a rigger clicks on it: a similarity transform, a smooth non-rigid correction
// that interpolates the landmarks, then every marker put on the new surface.
#pragma once

#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/bvh.h"
#include "geometry/expected.h"

namespace facewarp {

struct SimilarityTransform {
  double scale = 1.0;
  glm::dmat3 rotation{1.0};  // proper rotation (det = +1)
  glm::dvec3 translation{0.0};
  glm::dvec3 apply(const glm::dvec3& p) const { return scale * (rotation * p) + translation; }
};

// Umeyama (1991): the scale s > 0, proper rotation R and translation t minimising Σ |s R fromᵢ + t − toᵢ|².
// Fails, naming the problem, for sets of different sizes, fewer than 3 points, non-finite points, or
// points that are collinear (or coincident) in either set, for which the rotation is undetermined.
Expected<SimilarityTransform> best_similarity_transform(std::span<const glm::dvec3> from,
                                                        std::span<const glm::dvec3> to);

struct TemplateFitOptions {
  // Smoothing of the non-rigid part: the ridge λ added to the kernel matrix of the RBF in coordinates
  // where the landmarks' RMS distance from their centroid is 1, so that it means the same in any units.
  // 0 interpolates the landmarks exactly; larger values let the landmarks keep a residual (clicks are not
  // exact) and bend the correction less; as λ → ∞ the correction tends to the best affine one.
  double smoothness = 0.05;
  bool non_rigid = true;  // false: the similarity only
};

struct TemplateFit {
  SimilarityTransform similarity;
  std::vector<glm::dvec3> markers;     // the template's markers mapped onto the target (before projection)
  double landmark_rms_similarity = 0;  // RMS landmark residual after the similarity alone, target units
  double landmark_rms = 0;             // after the whole fit, target units
};

// template_landmarks[i] (template coordinates) corresponds to target_landmarks[i] (target coordinates);
// template_markers are all markers of the template. The map is the best similarity of the landmarks
// followed, when options.non_rigid and there are at least 5 landmarks, by a biharmonic RBF (kernel r) with
// an affine part that interpolates (or, with smoothness > 0, smooths) the similarity's landmark residuals.
// Fails, naming the problem, where best_similarity_transform does, for a negative or non-finite
// smoothness, non-finite markers, or (for the non-rigid part) coplanar or coincident landmarks.
Expected<TemplateFit> fit_template(std::span<const glm::dvec3> template_landmarks,
                                   std::span<const glm::dvec3> target_landmarks,
                                   std::span<const glm::dvec3> template_markers,
                                   const TemplateFitOptions& options = {});

// Each point put on the target surface: the position of its closest point on the BVH's mesh.
std::vector<glm::dvec3> project_onto_surface(const TriangleBvh& bvh, std::span<const glm::dvec3> points);

}  // namespace facewarp
