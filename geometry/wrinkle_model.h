// The wrinkle model of Sect. 3.3: per texel and per tangent-space normal-map component k ∈ {x, y},
// a polynomial without constant term in the clamped strain (Eq. 7),
//   n^k = Σ_{l=1..L} α_l ε_ss^l + Σ_{m=1..M} β_m ε_tt^m + Σ_{n=1..N} λ_n γ_st^n,
// the third component renormalised; fitted over training poses by the regularised normal equations
// of Eq. 8, with the degrees {L, M, N} chosen by the error/variance ratio of Eq. 9.
//
// Guarded so that poses it never saw degrade to "no change": each texel keeps the box of strains it
// was fitted over, clamps a strain into it and fades its tilt to zero outside it; texels whose
// training strain barely varied get no model. The ridge weight and the pooling window are chosen by
// leave-one-pose-out cross-validation of the guarded model.
#pragma once

#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/strain.h"

namespace facewarp {

constexpr int max_wrinkle_terms = 24;  // L + M + N at most

struct WrinkleDegrees {
  int ss = 1, tt = 1, st = 1;  // L, M, N
  int terms() const { return ss + tt + st; }
  bool operator==(const WrinkleDegrees&) const = default;
};

// The terms in coefficient order: ε_ss^1..ε_ss^L, ε_tt^1..ε_tt^M, γ_st^1..γ_st^N. `features` has
// degrees.terms() entries.
void wrinkle_features(const WrinkleDegrees& degrees, const TextureStrain& strain, double* features);

// Training data, texel-major so that one texel's poses are contiguous: strain[(texel·poses + pose)·3 + c]
// with c = ss, tt, st; normal[(texel·poses + pose)·2 + k], the pose's tangent-space normal map (x, y).
struct WrinkleTrainingSet {
  int width = 0, height = 0, poses = 0;
  std::vector<float> strain, normal;
  std::vector<unsigned char> mask;  // per texel: fit here; elsewhere the coefficients are 0

  WrinkleTrainingSet(int width, int height, int poses);
  size_t texels() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  void set(size_t texel, int pose, const TextureStrain& s, const glm::dvec2& n);
};

struct WrinkleFitOptions {
  WrinkleDegrees degrees;
  // Ridge weight of Eq. 8, relative to the mean diagonal of XᵀX at each texel (so that it does not
  // depend on the strain's scale).
  double regularisation = 1e-3;
  // Each texel's fit pools the samples of the masked texels within this many texels (a square of
  // side 2·window + 1): 0 is the report's per-texel fit; more trades detail for robustness where the
  // poses are few or noisy.
  int window = 0;
  // Texels whose training strain box is narrower than this in every component get no model.
  double min_strain_range = 0.01;
  // The guard's fade (WrinkleModel::fade); 0 fits the report's unguarded model.
  double fade = 1.0;
  // Guarded fits only: each texel's tilt scaled by s = Σ n·p / Σ |p|² (clamped to [0, 1]) over its
  // left-out predictions p of each training pose's n, the sums pooled over this many texels around it,
  // and capped so that no training pose, left out, gets worse there by more than the tolerance (a share
  // of its squared tilt from the warp: |n − s p|² ≤ (1 + tolerance)·|n|²).
  bool calibrate = true;
  int calibration_window = 4;
  double calibration_tolerance = 0.1;
  std::vector<int> poses;  // the poses to fit; empty = all
  int threads = 0;         // 0: one per hardware thread
};

struct WrinkleModel {
  int width = 0, height = 0;
  WrinkleDegrees degrees;
  // coefficients[(texel·2 + k)·terms + j]: component k (0 = x, 1 = y), term j in wrinkle_features order.
  std::vector<float> coefficients;
  // The guard, per texel: the lowest training strain of each component at ranges[texel·6 + c], the
  // highest at ranges[texel·6 + 3 + c] (c = ss, tt, st). A strain is clamped into this box before the
  // polynomials are evaluated, and their tilt is scaled by max(0, 1 − d / (fade · W)), d the largest
  // distance of a component outside the box, W the box's widest side: at once inside the box, zero
  // `fade` box widths beyond it. W = 0 (no model) gives no tilt. Empty: unguarded (the report's model).
  std::vector<float> ranges;
  float fade = 1.0f;

  // The polynomials' (x, y) at a texel for a strain, guarded, before they are scaled into the unit disc.
  glm::dvec2 tilt(size_t texel, const TextureStrain& strain) const;
  // The tangent-space normal at a texel for a strain: the tilt scaled into the unit disc if it leaves
  // it, z ≥ 0 renormalised.
  glm::dvec3 normal(size_t texel, const TextureStrain& strain) const;
  // Texels with a model: a non-empty box (all of them, unguarded, with a non-zero coefficient).
  size_t modelled_texels() const;
};

WrinkleModel fit_wrinkle_model(const WrinkleTrainingSet& data, const WrinkleFitOptions& options);

// Eq. 9: Σ (n − f(ε))² / Σ (n − n̄)² over texels, both components and the given poses (n̄ the texel's
// mean over them; empty = all poses): 0 is a perfect fit, 1 no better than the texel's mean.
double error_variance_ratio(const WrinkleModel& model, const WrinkleTrainingSet& data, const std::vector<int>& poses);

struct DegreeScore {
  WrinkleDegrees degrees;
  double training_ratio = 0.0;    // on the poses it was fitted to
  double validation_ratio = 0.0;  // leave-one-pose-out: each pose predicted by a fit to the others
};
struct DegreeSelection {
  std::vector<DegreeScore> table;  // every {L, M, N} in [1, max_degree]³
  // The fewest terms among those within 1 % (plus 1e-6) of the lowest validation ratio.
  WrinkleDegrees chosen;
};
// Scores on every `texel_stride`-th masked texel (the fits are per texel, so a sample scores them).
DegreeSelection select_wrinkle_degrees(const WrinkleTrainingSet& data, int max_degree, const WrinkleFitOptions& options,
                                       size_t texel_stride = 1);

// Leave-one-pose-out cross-validation of the guarded model over ridge weights × pooling windows, on
// every `texel_stride`-th masked texel: each pose is predicted by a fit (and a strain box) from the
// others, and scored by its squared error against its normal map's (x, y) relative to the error of
// no change, (0, 0): below 1 the model helps on poses it did not see. The choice minimises the mean
// ratio with what a pose loses counted twice (a pose made worse weighs more than one made better).
struct RegularisationScore {
  double regularisation = 0.0;
  int window = 0;
  double loss = 0.0;         // the mean over poses of ratio + max(0, ratio − 1): what is minimised
  double mean_ratio = 0.0;   // the mean over poses of each pose's ratio
  double worst_ratio = 0.0;  // the largest pose's ratio
  std::string worst_pose;    // its index as text when the set has no names
};
struct RegularisationSelection {
  std::vector<RegularisationScore> table;  // every weight × window
  double regularisation = 0.0;             // the lowest loss
  int window = 0;
};
RegularisationSelection select_regularisation(const WrinkleTrainingSet& data, const std::vector<double>& weights,
                                              const std::vector<int>& windows, const WrinkleFitOptions& options,
                                              size_t texel_stride = 1, const std::vector<std::string>& pose_names = {});

// Coefficient textures for a fragment shader: coefficient i = k·terms + j (k the component, j the
// term) is channel i mod 4 (R, G, B, A) of texture i / 4; ceil(2·terms / 4) RGBA textures, unused
// channels 0. `scales[i]` is the largest |coefficient i| over the texels: the RGBA8 encoding stores
// byte = round(255 · (c / scales[i] + 1) / 2), decoded as c = scales[i] · (2 · byte / 255 − 1).
struct CoefficientTextures {
  int width = 0, height = 0;
  std::vector<std::vector<float>> rgba;           // per texture, row-major RGBA floats
  std::vector<std::vector<unsigned char>> rgba8;  // per texture, row-major RGBA bytes
  std::vector<float> scales;                      // per coefficient, 4 per texture
  // The guard's boxes, when the model has them: two RGBA float textures, the lowest (ε_ss, ε_tt, γ_st, 0)
  // and the highest (ε_ss, ε_tt, γ_st, 0) training strain per texel.
  std::vector<std::vector<float>> ranges;
};
CoefficientTextures coefficient_textures(const WrinkleModel& model);

}  // namespace facewarp
