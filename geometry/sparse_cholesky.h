// A sparse Cholesky factor of a symmetric positive definite matrix (CHOLMOD's simplicial LLᵀ with AMD
// ordering: on a mesh's Laplacian-like systems it costs less than the supernodal factor with BLAS, or METIS
// ordering), with a solve for many dense right-hand sides split over threads. Includes CHOLMOD's headers:
// for the geometry library's .cpp files only.
#pragma once

#include <Eigen/CholmodSupport>
#include <Eigen/Core>

namespace facewarp {

class SparseCholesky : public Eigen::CholmodSimplicialLLT<Eigen::SparseMatrix<double>> {
 public:
  SparseCholesky();
  // Takes the analysis (ordering and pattern) of another factor, for a matrix with the same pattern; then
  // factorize().
  void analyze_as(const SparseCholesky& analysed);
  // Solves in place for the columns of X, one block of columns per thread (each with its own CHOLMOD
  // workspace; the factor is only read). False if CHOLMOD failed or the solution is not finite.
  bool solve_in_place(Eigen::MatrixXd& x, int threads = 1) const;
};

}  // namespace facewarp
