// Retargeting by a radial-basis map with an affine part. The system is solved in unit coordinates (the
// centres' centroid at the origin, RMS radius 1) so that its conditioning does not depend on the units.
#include "geometry/retarget.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>

#include "geometry/rbf_system.h"
#include "geometry/rigid_transform.h"

namespace facewarp {
namespace {

bool is_finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

}  // namespace

glm::dvec3 RbfMap::operator()(const glm::dvec3& x) const {
  glm::dvec3 result = linear_ * x + offset_;
  for (size_t j = 0; j < centres_.size(); ++j) result += rbf_phi(kernel_, glm::length(x - centres_[j])) * weights_[j];
  return result;
}

Expected<RbfSystem> RbfSystem::make(std::span<const glm::dvec3> centres, RbfOptions::Kernel kernel,
                                    double regularization) {
  if (!std::isfinite(regularization) || regularization < 0.0)
    return Error{fmt::format("RBF map: regularization must be finite and ≥ 0, got {}", regularization)};
  const size_t n = centres.size();
  if (n < 4) return Error{fmt::format("RBF map: {} markers given; at least 4, not coplanar, are needed", n)};
  for (size_t i = 0; i < n; ++i)
    if (!is_finite(centres[i])) return Error{fmt::format("RBF map: marker {} is not finite", i)};
  glm::dvec3 centre(0.0);
  for (const auto& c : centres) centre += c;
  centre /= static_cast<double>(n);
  double sum_squares = 0.0;
  for (const auto& c : centres) sum_squares += glm::dot(c - centre, c - centre);
  const double scale = std::sqrt(sum_squares / static_cast<double>(n));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (glm::distance(centres[i], centres[j]) <= 1e-9 * scale)
        return Error{fmt::format("RBF map: markers {} and {} coincide", i, j)};
  Eigen::MatrixX3d unit(static_cast<Eigen::Index>(n), 3);
  for (size_t i = 0; i < n; ++i) {
    glm::dvec3 u = (centres[i] - centre) / scale;
    unit.row(static_cast<Eigen::Index>(i)) << u.x, u.y, u.z;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(unit.transpose() * unit);
  if (double thickness = (unit * axes.eigenvectors().col(0)).cwiseAbs().maxCoeff(); thickness <= 1e-8)
    return Error{fmt::format("RBF map: the {} markers are coplanar, so the affine part is undetermined", n)};

  const auto m = static_cast<Eigen::Index>(n);
  const double lambda = regularization / (kernel == RbfOptions::Kernel::linear ? scale : scale * scale * scale);
  Eigen::MatrixXd system = rbf_saddle_system(kernel, unit, lambda);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(system);
  if (double rcond = lu.rcond(); !(rcond > 1e-14))
    return Error{
        fmt::format("RBF map: the system of the {} markers is numerically singular (reciprocal condition "
                    "{:.2g}); are some nearly coincident or nearly coplanar?",
                    n, rcond)};
  Eigen::MatrixXd inverse = lu.inverse();
  RbfSystem result;
  result.kernel_ = kernel;
  result.centres_.assign(centres.begin(), centres.end());
  result.centre_ = centre;
  result.scale_ = scale;
  result.inverse_.resize(static_cast<size_t>((m + 4) * (m + 4)));
  for (Eigen::Index r = 0; r < m + 4; ++r)
    for (Eigen::Index c = 0; c < m + 4; ++c) result.inverse_[static_cast<size_t>(r * (m + 4) + c)] = inverse(r, c);
  return result;
}

RbfMap RbfSystem::map(std::span<const glm::dvec3> values) const {
  const size_t n = centres_.size(), size = n + 4;
  // Coefficients in unit coordinates: [w; A_u; b_u] = inverse · [values; 0].
  std::vector<glm::dvec3> coefficients(size, glm::dvec3(0.0));
  for (size_t r = 0; r < size; ++r)
    for (size_t c = 0; c < n; ++c) coefficients[r] += inverse_[r * size + c] * values[c];
  RbfMap map;
  map.kernel_ = kernel_;
  map.centres_ = centres_;
  // With u = (x − centre) / scale: φ_u(|u − u_j|) = φ(|x − c_j|) / scale^k, and A_u u + b_u = A_u/scale
  // (x − centre) + b_u.
  const double kernel_scale = kernel_ == RbfOptions::Kernel::linear ? scale_ : scale_ * scale_ * scale_;
  map.weights_.resize(n);
  for (size_t j = 0; j < n; ++j) map.weights_[j] = coefficients[j] / kernel_scale;
  for (int axis = 0; axis < 3; ++axis) map.linear_[axis] = coefficients[n + static_cast<size_t>(axis)] / scale_;
  map.offset_ = coefficients[n + 3] - map.linear_ * centre_;
  return map;
}

Expected<RetargetResult> retarget(const std::vector<std::vector<glm::dvec3>>& performer,
                                  std::span<const glm::dvec3> model_rest, std::span<const glm::dvec3> completed_rest,
                                  const RetargetOptions& options) {
  const int frame_count = static_cast<int>(performer.size());
  if (options.neutral_frame_index < 0 || options.neutral_frame_index >= frame_count)
    return Error{fmt::format("retargeting: the neutral frame index {} is outside the take's {} frames",
                             options.neutral_frame_index, frame_count)};
  for (int f = 0; f < frame_count; ++f)
    if (performer[static_cast<size_t>(f)].size() != model_rest.size())
      return Error{fmt::format("retargeting: frame index {} has {} performer markers for {} model markers", f,
                               performer[static_cast<size_t>(f)].size(), model_rest.size())};
  const auto& neutral = performer[static_cast<size_t>(options.neutral_frame_index)];
  auto system = RbfSystem::make(neutral, options.kernel, options.regularization);
  if (!system) return Error{"retargeting, performer's neutral layout: " + system.error().message};
  RetargetResult result;
  result.map = system->map(model_rest);

  // Completion: each completed marker's k nearest carried markers (at rest) and their inverse-square
  // distance weights, fixed for the take.
  const size_t neighbours = std::min<size_t>(completion_neighbours, model_rest.size());
  std::vector<std::vector<std::pair<size_t, double>>> weights(completed_rest.size());
  for (size_t j = 0; j < completed_rest.size(); ++j) {
    std::vector<std::pair<double, size_t>> by_distance;
    for (size_t i = 0; i < model_rest.size(); ++i)
      by_distance.push_back({glm::distance(completed_rest[j], model_rest[i]), i});
    std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(neighbours),
                      by_distance.end());
    double sum = 0.0;
    for (size_t k = 0; k < neighbours; ++k) {
      auto [distance, i] = by_distance[k];
      if (distance == 0.0) {
        weights[j] = {{i, 1.0}};
        sum = 1.0;
        break;
      }
      weights[j].push_back({i, 1.0 / (distance * distance)});
      sum += 1.0 / (distance * distance);
    }
    for (auto& [i, w] : weights[j]) w /= sum;
  }
  // Each carried marker moves by the map's image of its motion: y(t) = m + F(x(t)) − F(x_neutral), so that
  // the neutral frame lands on the model's markers even where a smoothing map leaves a residual there.
  std::vector<glm::dvec3> offset(model_rest.size());
  for (size_t i = 0; i < model_rest.size(); ++i) offset[i] = model_rest[i] - result.map(neutral[i]);
  result.frames.reserve(performer.size());
  std::vector<glm::dvec3> carried(model_rest.size());
  for (const auto& frame : performer) {
    for (size_t i = 0; i < frame.size(); ++i) {
      if (!is_finite(frame[i]))
        return Error{
            fmt::format("retargeting: performer marker {} is missing at frame index {}", i, &frame - performer.data())};
      carried[i] = result.map(frame[i]) + offset[i];
    }
    std::vector<glm::dvec3> positions = carried;
    if (!completed_rest.empty()) {
      const RigidTransform rigid = best_rigid_transform(model_rest, carried);
      for (size_t j = 0; j < completed_rest.size(); ++j) {
        glm::dvec3 p = rigid.apply(completed_rest[j]);
        for (const auto& [i, w] : weights[j]) p += w * (carried[i] - rigid.apply(model_rest[i]));
        positions.push_back(p);
      }
    }
    result.frames.push_back(std::move(positions));
  }
  // The least-squares affine map from the neutral layout to the model's, for the shape figure.
  const auto n = static_cast<Eigen::Index>(model_rest.size());
  Eigen::MatrixXd from(n, 4), to(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const glm::dvec3& p = neutral[static_cast<size_t>(i)];
    const glm::dvec3& q = model_rest[static_cast<size_t>(i)];
    from.row(i) << p.x, p.y, p.z, 1.0;
    to.row(i) << q.x, q.y, q.z;
  }
  const Eigen::MatrixXd affine = from.colPivHouseholderQr().solve(to);
  const Eigen::MatrixXd affine_image = from * affine;
  double sum = 0.0, affine_sum = 0.0;
  for (size_t i = 0; i < model_rest.size(); ++i) {
    double distance = glm::length(offset[i]);
    const auto row = static_cast<Eigen::Index>(i);
    double affine_distance = (affine_image.row(row) - to.row(row)).norm();
    sum += distance;
    affine_sum += affine_distance;
    result.neutral_max_distance = std::max(result.neutral_max_distance, distance);
    result.affine_max_distance = std::max(result.affine_max_distance, affine_distance);
  }
  result.neutral_mean_distance = sum / static_cast<double>(model_rest.size());
  result.affine_mean_distance = affine_sum / static_cast<double>(model_rest.size());
  return result;
}

}  // namespace facewarp
