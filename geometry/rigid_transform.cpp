#include "geometry/rigid_transform.h"

#include <Eigen/Dense>

namespace facewarp {

RigidTransform best_rigid_transform(std::span<const glm::dvec3> from, std::span<const glm::dvec3> to) {
  RigidTransform result;
  size_t n = std::min(from.size(), to.size());
  if (n < 3) return result;
  glm::dvec3 from_centre(0.0), to_centre(0.0);
  for (size_t i = 0; i < n; ++i) {
    from_centre += from[i];
    to_centre += to[i];
  }
  from_centre /= static_cast<double>(n);
  to_centre /= static_cast<double>(n);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    glm::dvec3 a = from[i] - from_centre, b = to[i] - to_centre;
    covariance += Eigen::Vector3d(b.x, b.y, b.z) * Eigen::Vector3d(a.x, a.y, a.z).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) correction(2, 2) = -1.0;
  Eigen::Matrix3d rotation = svd.matrixU() * correction * svd.matrixV().transpose();
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) result.rotation[c][r] = rotation(r, c);  // glm is column-major
  result.translation = to_centre - result.rotation * from_centre;
  return result;
}

RigidTransform best_rigid_transform(std::span<const glm::dvec3> from, std::span<const glm::dvec3> to,
                                    std::span<const int> subset, std::vector<glm::dvec3>& from_scratch,
                                    std::vector<glm::dvec3>& to_scratch) {
  if (subset.empty()) return best_rigid_transform(from, to);
  from_scratch.resize(subset.size());
  to_scratch.resize(subset.size());
  for (size_t i = 0; i < subset.size(); ++i) {
    from_scratch[i] = from[subset[i]];
    to_scratch[i] = to[subset[i]];
  }
  return best_rigid_transform(from_scratch, to_scratch);
}

}  // namespace facewarp
