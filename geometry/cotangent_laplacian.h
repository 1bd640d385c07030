// The cotangent Laplacian and lumped mass of a triangle mesh, assembled triangle by triangle: for the thin
// shell and for the pieces that follow it. Includes Eigen's sparse module: for .cpp files only.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Sparse>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace facewarp {

// Adds one triangle (its corners' positions and their rows) to the Laplacian's entries (positive
// semi-definite: ½ cot of the opposite angle off the diagonal, negated) and a third of its area to each
// corner's mass.
inline void add_cotangent_triangle(const std::array<glm::dvec3, 3>& p, const std::array<int, 3>& rows,
                                   std::vector<Eigen::Triplet<double>>& entries, Eigen::VectorXd& mass) {
  const double twice_area = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
  for (int k = 0; k < 3; ++k) {
    const int i = rows[(k + 1) % 3], j = rows[(k + 2) % 3];
    const glm::dvec3 a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
    const double w = 0.5 * glm::dot(a, b) / twice_area;  // ½ cot of the angle at corner k
    entries.emplace_back(i, j, -w);
    entries.emplace_back(j, i, -w);
    entries.emplace_back(i, i, w);
    entries.emplace_back(j, j, w);
    mass[rows[k]] += twice_area / 6.0;
  }
}

// L M⁻¹ L + stretch L (the thin shell's bending plus stretching) for a symmetric L with sorted columns and
// the lumped mass M, assembled column by column with a dense accumulator: Σ_k L(:,k) L(k,j) / m_k.
inline Eigen::SparseMatrix<double> bending_energy(const Eigen::SparseMatrix<double>& laplacian,
                                                  const Eigen::VectorXd& mass, double stretch = 0.0) {
  using Index = Eigen::Index;
  const Index n = laplacian.cols();
  const double* value = laplacian.valuePtr();
  const int* row = laplacian.innerIndexPtr();
  const int* start = laplacian.outerIndexPtr();
  std::vector<double> sum(static_cast<size_t>(n), 0.0);
  std::vector<char> seen(static_cast<size_t>(n), 0);
  std::vector<int> touched;
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<size_t>(laplacian.nonZeros()) * 3);
  for (Index j = 0; j < n; ++j) {
    touched.clear();
    for (int a = start[j]; a < start[j + 1]; ++a) {
      const int k = row[a];
      const double lkj = value[a] / mass[k];
      for (int b = start[k]; b < start[k + 1]; ++b) {
        const int i = row[b];
        if (!seen[i]) {
          seen[i] = 1;
          touched.push_back(i);
        }
        sum[i] += value[b] * lkj;
      }
      if (stretch != 0.0) {
        if (!seen[k]) {
          seen[k] = 1;
          touched.push_back(k);
        }
        sum[k] += stretch * value[a];
      }
    }
    for (int i : touched) {
      entries.emplace_back(i, static_cast<int>(j), sum[i]);
      sum[i] = 0.0;
      seen[i] = 0;
    }
  }
  Eigen::SparseMatrix<double> energy(n, n);
  energy.setFromTriplets(entries.begin(), entries.end());
  return energy;
}

}  // namespace facewarp
