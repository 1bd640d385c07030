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

}  // namespace facewarp
