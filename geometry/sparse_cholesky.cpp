#include "geometry/sparse_cholesky.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <system_error>
#include <thread>
#include <vector>

namespace facewarp {

SparseCholesky::SparseCholesky() {
  cholmod().nmethods = 1;
  cholmod().method[0].ordering = CHOLMOD_AMD;
}

void SparseCholesky::analyze_as(const SparseCholesky& analysed) {
  if (&analysed == this) return;
  if (m_cholmodFactor) cholmod_free_factor(&m_cholmodFactor, &cholmod());
  m_cholmodFactor = analysed.m_cholmodFactor ? cholmod_copy_factor(analysed.m_cholmodFactor, &cholmod()) : nullptr;
  this->m_isInitialized = true;
  m_analysisIsOk = m_cholmodFactor != nullptr;
  m_factorizationIsOk = false;
  m_info = m_analysisIsOk ? Eigen::Success : Eigen::NumericalIssue;
}

bool SparseCholesky::solve_in_place(Eigen::MatrixXd& x, int threads) const {
  const size_t n = static_cast<size_t>(x.rows()), columns = static_cast<size_t>(x.cols());
  // Columns per solve call: the simplicial solve takes up to four at a time, and a small chunk keeps each
  // thread's workspace (three chunks of columns) small. The chunks are the same whatever the threads (each
  // thread takes whole chunks), so that the solution is the same to the last bit with any thread count.
  constexpr size_t chunk = 4;
  const size_t chunks = (columns + chunk - 1) / chunk;
  const size_t blocks = std::clamp<size_t>(static_cast<size_t>(std::max(threads, 1)), 1, std::max<size_t>(1, chunks));
  std::atomic<bool> failed = false;
  auto solve_block = [&](size_t block) {
    const size_t first = chunk * (chunks * block / blocks),
                 last = std::min(columns, chunk * (chunks * (block + 1) / blocks));
    cholmod_common common;
    cholmod_start(&common);
    cholmod_dense b{};
    b.nrow = b.d = n;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    cholmod_dense *solved = nullptr, *y = nullptr, *e = nullptr;
    for (size_t begin = first; begin < last && !failed; begin += chunk) {
      b.x = x.data() + begin * n;
      b.ncol = std::min(chunk, last - begin);
      b.nzmax = n * b.ncol;
      if (!cholmod_solve2(CHOLMOD_A, m_cholmodFactor, &b, nullptr, &solved, nullptr, &y, &e, &common))
        failed = true;
      else
        std::memcpy(b.x, solved->x, n * b.ncol * sizeof(double));
    }
    cholmod_free_dense(&solved, &common);
    cholmod_free_dense(&y, &common);
    cholmod_free_dense(&e, &common);
    cholmod_finish(&common);
  };
  std::vector<std::thread> helpers;
  try {
    for (size_t block = 1; block < blocks; ++block) helpers.emplace_back(solve_block, block);
  } catch (const std::system_error&) {  // no thread to be had: those started finish, the result is refused
    failed = true;
  }
  solve_block(0);
  for (auto& helper : helpers) helper.join();
  return !failed && x.allFinite();
}

}  // namespace facewarp
