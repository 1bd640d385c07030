// The wrinkle model of Sect. 3.3: per texel and per tangent-space normal-map component k ∈ {x, y},
// a polynomial without constant term in the clamped strain (Eq. 7),
//   n^k = Σ_{l=1..L} α_l ε_ss^l + Σ_{m=1..M} β_m ε_tt^m + Σ_{n=1..N} λ_n γ_st^n,
// the third component renormalised; fitted over training poses by the regularised normal equations
// of Eq. 8, with the degrees {L, M, N} chosen by the error/variance ratio of Eq. 9.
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
  std::vector<int> poses;  // the poses to fit; empty = all
  int threads = 0;         // 0: one per hardware thread
};

struct WrinkleModel {
  int width = 0, height = 0;
  WrinkleDegrees degrees;
  // coefficients[(texel·2 + k)·terms + j]: component k (0 = x, 1 = y), term j in wrinkle_features order.
  std::vector<float> coefficients;

  // The tangent-space normal at a texel for a strain: (x, y) of the polynomials, scaled into the unit
  // disc if they leave it, z ≥ 0 renormalised.
  glm::dvec3 normal(size_t texel, const TextureStrain& strain) const;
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

// Coefficient textures for a fragment shader: coefficient i = k·terms + j (k the component, j the
// term) is channel i mod 4 (R, G, B, A) of texture i / 4; ceil(2·terms / 4) RGBA textures, unused
// channels 0. `scales[i]` is the largest |coefficient i| over the texels: the RGBA8 encoding stores
// byte = round(255 · (c / scales[i] + 1) / 2), decoded as c = scales[i] · (2 · byte / 255 − 1).
struct CoefficientTextures {
  int width = 0, height = 0;
  std::vector<std::vector<float>> rgba;           // per texture, row-major RGBA floats
  std::vector<std::vector<unsigned char>> rgba8;  // per texture, row-major RGBA bytes
  std::vector<float> scales;                      // per coefficient, 4 per texture
};
CoefficientTextures coefficient_textures(const WrinkleModel& model);

}  // namespace facewarp
