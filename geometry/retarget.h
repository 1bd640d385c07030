// Retargeting a performer's markers onto a model: a radial-basis map with an affine part, fitted from
// the performer's neutral marker layout (one frame of the take) to the model's rest markers, applied to
// every frame; model markers the take does not carry follow the retargeted markers: their rigid motion,
// plus a weighted mean of the non-rigid displacements of the nearest retargeted markers.
#pragma once

#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/rbf_deformer.h"

namespace facewarp {

// F(x) = Σ_j w_j φ(|x − c_j|) + A x + b, with Σ_j w_j = 0 and Σ_j w_j c_jᵀ = 0.
class RbfMap {
 public:
  glm::dvec3 operator()(const glm::dvec3& x) const;

 private:
  friend class RbfSystem;
  RbfOptions::Kernel kernel_ = RbfOptions::Kernel::cubic;
  std::vector<glm::dvec3> centres_, weights_;
  glm::dmat3 linear_{1.0};  // A
  glm::dvec3 offset_{0.0};  // b
};

// The interpolation system for fixed centres, factorised once; each map() solves for new values.
class RbfSystem {
 public:
  // Fails, naming the centres at fault: fewer than 4 centres, two coincident, all coplanar, non-finite,
  // or a negative or non-finite regularization. `regularization` λ ≥ 0 smooths (0 interpolates exactly),
  // with the sign that keeps the system definite for the kernel, as in RbfOptions.
  static Expected<RbfSystem> make(std::span<const glm::dvec3> centres, RbfOptions::Kernel kernel,
                                  double regularization = 0.0);
  // The map with F(c_i) ≈ values[i] (exactly when λ = 0); one value per centre.
  RbfMap map(std::span<const glm::dvec3> values) const;

 private:
  RbfOptions::Kernel kernel_ = RbfOptions::Kernel::cubic;
  std::vector<glm::dvec3> centres_;
  glm::dvec3 centre_{0.0};
  double scale_ = 1.0;
  std::vector<double> inverse_;  // the (n + 4)² inverse of the system matrix, row-major (n is small)
};

// How many of the nearest retargeted markers a completed marker follows.
constexpr int completion_neighbours = 4;

struct RetargetOptions {
  int neutral_frame_index = 0;  // the frame of the take with the performer's neutral face
  // φ(r) = r³ by default: the map is C2, so a marker moving near its neutral position moves by the map's
  // smooth Jacobian (φ = r would add a cone of |motion| × weight in a fixed direction).
  RbfOptions::Kernel kernel = RbfOptions::Kernel::cubic;
  double regularization = 0.0;
};

struct RetargetResult {
  // frames[f]: the model's markers at frame f: first the carried markers (one per performer column,
  // F(performer position)), then the completed ones (in the order of `completed_rest`).
  std::vector<std::vector<glm::dvec3>> frames;
  RbfMap map;  // performer space → model space
  // The map's residual at the neutral layout, |F(neutral) − model rest| per carried marker (0 up to
  // rounding when λ = 0; a smoothing map's residual is kept as each marker's constant offset), and the
  // same for the best (least-squares) affine map from the
  // neutral layout to the model's: how much the performer's face differs in shape from the model's
  // beyond pose, scale and shear, which the radial part takes up. Model units.
  double neutral_mean_distance = 0.0, neutral_max_distance = 0.0;
  double affine_mean_distance = 0.0, affine_max_distance = 0.0;
};

// performer[f][i]: performer marker i at frame f (finite: fill gaps first); model_rest[i] its model
// counterpart at rest; completed_rest: the rest positions of model markers without a performer marker.
// A carried marker moves by the map's image of the performer's motion, m + F(x(t)) − F(x_neutral): with
// λ = 0 that is F(x(t)) itself; with λ > 0 the map is smoother than the layouts' differences (pairs that are
// only near each other, as matching by place gives) and the neutral frame still lands on the model.
// A completed marker at rest position q moves to R q + t + Σ_k w_k (y_k − (R m_k + t)), where (R, t) is
// the frame's best rigid motion of the retargeted markers y from their rest positions m (Kabsch), and
// w_k ∝ 1/|q − m_k|² over its completion_neighbours nearest m_k (sum 1). So completed markers follow
// rigid motion exactly, and their non-rigid displacement is a convex combination of their neighbours':
// nothing is extrapolated beyond the take's markers (as an interpolant's affine part would: a jaw opening
// would stretch the forehead above the highest take marker).
// Fails on a neutral frame outside the take, sizes that disagree, or a degenerate layout (see
// RbfSystem::make), naming the marker by index.
Expected<RetargetResult> retarget(const std::vector<std::vector<glm::dvec3>>& performer,
                                  std::span<const glm::dvec3> model_rest, std::span<const glm::dvec3> completed_rest,
                                  const RetargetOptions& options = {});

}  // namespace facewarp
