// The interpolation system that the RBF deformer and the retargeting map share: radial kernel plus an
// affine part. Includes Eigen: for the .cpp files of those two only.
#pragma once

#include <Eigen/Dense>

#include "geometry/rbf_deformer.h"

namespace facewarp {

// The kernel in its conditionally positive definite form: −r for the linear kernel, r³ for the cubic.
inline double rbf_phi(RbfOptions::Kernel kernel, double r) {
  return kernel == RbfOptions::Kernel::linear ? -r : r * r * r;
}

// The saddle-point system [Φ + λI  P; Pᵀ 0] with P = [c 1] over the centres c (rows of `centres`): its
// last four rows are the side conditions Σ wᵢ = 0, Σ wᵢ cᵢᵀ = 0 that make the kernel part vanish on
// affine motions.
inline Eigen::MatrixXd rbf_saddle_system(RbfOptions::Kernel kernel, const Eigen::MatrixX3d& centres, double lambda) {
  const Eigen::Index m = centres.rows();
  Eigen::MatrixXd system = Eigen::MatrixXd::Zero(m + 4, m + 4);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) system(i, j) = rbf_phi(kernel, (centres.row(i) - centres.row(j)).norm());
    system(i, i) += lambda;
    system.block(i, m, 1, 3) = centres.row(i);
    system(i, m + 3) = 1.0;
  }
  system.bottomLeftCorner(4, m) = system.topRightCorner(m, 4).transpose();
  return system;
}

}  // namespace facewarp
