// Template fit: Umeyama's closed form for the similarity, then the shared RBF saddle-point system
// (geometry/rbf_system.h) on the similarity's landmark residuals, solved in unit coordinates of the
// mapped landmarks so that the smoothness and the conditioning do not depend on the units.
#include "geometry/template_fit.h"

#include <cmath>
#include <string>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>

#include "geometry/rbf_system.h"

namespace facewarp {
namespace {

constexpr auto kernel = RbfOptions::Kernel::linear;

bool is_finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

std::string format_point(const glm::dvec3& p) {
  return fmt::format("({:.6g}, {:.6g}, {:.6g})", p.x, p.y, p.z);
}

glm::dvec3 mean(std::span<const glm::dvec3> points) {
  glm::dvec3 sum(0.0);
  for (const auto& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

// Throws unless the points span at least a plane: their spread off their main axis, relative to their
// RMS radius, must exceed rounding level.
void check_not_collinear(std::span<const glm::dvec3> points, const char* what) {
  const glm::dvec3 centre = mean(points);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d(p.x - centre.x, p.y - centre.y, p.z - centre.z);
    scatter += d * d.transpose();
  }
  if (!(scatter.trace() > 0.0))
    throw DataError(fmt::format("similarity transform: all {} {} points coincide at {}", points.size(), what,
                                format_point(centre)));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(scatter);
  const Eigen::Vector3d spread = axes.eigenvalues();  // ascending
  if (spread(1) <= 1e-18 * spread(2)) {
    const Eigen::Vector3d axis = axes.eigenvectors().col(2);
    throw DataError(
        fmt::format("similarity transform: the {} {} points are collinear (along {} through {}), so the rotation about "
                    "that line is undetermined; use at least 3 points that are not on one line",
                    points.size(), what, format_point({axis(0), axis(1), axis(2)}), format_point(centre)));
  }
}

SimilarityTransform umeyama(std::span<const glm::dvec3> from, std::span<const glm::dvec3> to) {
  if (from.size() != to.size())
    throw DataError(fmt::format("similarity transform: {} source points for {} target points", from.size(), to.size()));
  if (from.size() < 3)
    throw DataError(fmt::format("similarity transform: {} point pairs given, at least 3 are needed", from.size()));
  for (size_t i = 0; i < from.size(); ++i) {
    if (!is_finite(from[i]))
      throw DataError(fmt::format("similarity transform: source point {} is not finite: {}", i, format_point(from[i])));
    if (!is_finite(to[i]))
      throw DataError(fmt::format("similarity transform: target point {} is not finite: {}", i, format_point(to[i])));
  }
  check_not_collinear(from, "source");
  check_not_collinear(to, "target");

  const glm::dvec3 from_mean = mean(from), to_mean = mean(to);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // Σ (to − μ_to)(from − μ_from)ᵀ
  double from_variance = 0.0;
  for (size_t i = 0; i < from.size(); ++i) {
    const glm::dvec3 x = from[i] - from_mean, y = to[i] - to_mean;
    covariance += Eigen::Vector3d(y.x, y.y, y.z) * Eigen::Vector3d(x.x, x.y, x.z).transpose();
    from_variance += glm::dot(x, x);
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d sign(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) sign(2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();

  SimilarityTransform result;
  result.scale = svd.singularValues().dot(sign) / from_variance;
  for (int column = 0; column < 3; ++column)
    for (int row = 0; row < 3; ++row) result.rotation[column][row] = rotation(row, column);
  result.translation = to_mean - result.scale * (result.rotation * from_mean);
  return result;
}

double rms_distance(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sum += glm::dot(a[i] - b[i], a[i] - b[i]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

// The non-rigid correction: displacement(x) = Σ wⱼ φ(|u − uⱼ|) + A u + b with u = (x − centre) / scale.
struct Correction {
  glm::dvec3 centre{0.0};
  double scale = 1.0;
  Eigen::MatrixX3d unit_centres;
  Eigen::MatrixX3d coefficients;  // m kernel weights, then the rows of u_x, u_y, u_z and 1

  glm::dvec3 operator()(const glm::dvec3& x) const {
    const glm::dvec3 u = (x - centre) / scale;
    const Eigen::RowVector3d unit(u.x, u.y, u.z);
    const Eigen::Index m = unit_centres.rows();
    Eigen::RowVector3d d = unit * coefficients.middleRows(m, 3) + coefficients.row(m + 3);
    for (Eigen::Index j = 0; j < m; ++j)
      d += rbf_phi(kernel, (unit - unit_centres.row(j)).norm()) * coefficients.row(j);
    return x + glm::dvec3(d(0), d(1), d(2));
  }
};

Correction fit_correction(std::span<const glm::dvec3> centres, std::span<const glm::dvec3> targets, double smoothness) {
  const size_t n = centres.size();
  Correction correction;
  correction.centre = mean(centres);
  double sum_squares = 0.0;
  for (const auto& c : centres) sum_squares += glm::dot(c - correction.centre, c - correction.centre);
  correction.scale = std::sqrt(sum_squares / static_cast<double>(n));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (glm::distance(centres[i], centres[j]) <= 1e-9 * correction.scale)
        throw DataError(
            fmt::format("template fit: landmarks {} and {} coincide at {}", i, j, format_point(centres[i])));

  const auto m = static_cast<Eigen::Index>(n);
  correction.unit_centres.resize(m, 3);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m + 4, 3);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 u = (centres[i] - correction.centre) / correction.scale, r = targets[i] - centres[i];
    correction.unit_centres.row(static_cast<Eigen::Index>(i)) << u.x, u.y, u.z;
    rhs.row(static_cast<Eigen::Index>(i)) << r.x, r.y, r.z;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(correction.unit_centres.transpose() * correction.unit_centres);
  if (double thickness = (correction.unit_centres * axes.eigenvectors().col(0)).cwiseAbs().maxCoeff();
      thickness <= 1e-8) {
    const Eigen::Vector3d normal = axes.eigenvectors().col(0);
    throw DataError(fmt::format(
        "template fit: the {} landmarks are coplanar (normal {}), so the non-rigid correction's affine part "
        "is undetermined; add a landmark off that plane (e.g. the nose tip) or fit the similarity only",
        n, format_point({normal(0), normal(1), normal(2)})));
  }
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(rbf_saddle_system(kernel, correction.unit_centres, smoothness));
  if (double rcond = lu.rcond(); !(rcond > 1e-14))
    throw DataError(fmt::format(
        "template fit: the system of the {} landmarks is numerically singular (reciprocal condition {:.2g}); "
        "are some nearly coincident or nearly coplanar?",
        n, rcond));
  correction.coefficients = lu.solve(rhs);
  return correction;
}

}  // namespace

Expected<SimilarityTransform> best_similarity_transform(std::span<const glm::dvec3> from,
                                                        std::span<const glm::dvec3> to) {
  return catch_data_errors([&] { return umeyama(from, to); });
}

Expected<TemplateFit> fit_template(std::span<const glm::dvec3> template_landmarks,
                                   std::span<const glm::dvec3> target_landmarks,
                                   std::span<const glm::dvec3> template_markers, const TemplateFitOptions& options) {
  return catch_data_errors([&] {
    if (!std::isfinite(options.smoothness) || options.smoothness < 0.0)
      throw DataError(fmt::format("template fit: smoothness must be finite and ≥ 0, got {}", options.smoothness));
    for (size_t i = 0; i < template_markers.size(); ++i)
      if (!is_finite(template_markers[i]))
        throw DataError(
            fmt::format("template fit: template marker {} is not finite: {}", i, format_point(template_markers[i])));
    TemplateFit fit;
    try {
      fit.similarity = umeyama(template_landmarks, target_landmarks);
    } catch (const DataError& e) {
      throw DataError(std::string("template fit, landmarks: ") + e.what());
    }
    std::vector<glm::dvec3> mapped_landmarks;
    for (const auto& p : template_landmarks) mapped_landmarks.push_back(fit.similarity.apply(p));
    fit.landmark_rms_similarity = rms_distance(mapped_landmarks, target_landmarks);
    for (const auto& p : template_markers) fit.markers.push_back(fit.similarity.apply(p));
    fit.landmark_rms = fit.landmark_rms_similarity;
    if (!options.non_rigid || template_landmarks.size() < 5) return fit;

    const Correction correction = fit_correction(mapped_landmarks, target_landmarks, options.smoothness);
    for (auto& p : fit.markers) p = correction(p);
    for (auto& p : mapped_landmarks) p = correction(p);
    fit.landmark_rms = rms_distance(mapped_landmarks, target_landmarks);
    return fit;
  });
}

std::vector<glm::dvec3> project_onto_surface(const TriangleBvh& bvh, std::span<const glm::dvec3> points) {
  std::vector<glm::dvec3> result;
  result.reserve(points.size());
  for (const auto& p : points) result.push_back(bvh.closest_point(p).position);
  return result;
}

}  // namespace facewarp
