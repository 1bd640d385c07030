// RBF deformer: the saddle-point system is built in unit coordinates centred on the markers (polyharmonic
// kernels are scale-invariant, so only the conditioning changes), factorised once, and its marker-to-
// coefficient map kept. Each frame is one small product plus per-vertex sums over ParallelFor threads.
#include "geometry/rbf_deformer.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "geometry/mesh_deformer.h"
#include "geometry/parallel.h"
#include "geometry/rbf_system.h"

namespace facewarp {
namespace {

// Vertices are processed in blocks of this many, stored structure-of-arrays, so that the inner loops run
// over vertices (vectorisable without reassociating sums) and a block's accumulators stay in L1.
constexpr std::size_t block_size = 64;
constexpr std::size_t min_vertices_per_thread = 2048;
// Eigen's array operations vectorise the square roots, which GCC's loops would not without -fno-math-errno.
using BlockArray = Eigen::Array<double, block_size, 1>;
using ConstBlock = Eigen::Map<const BlockArray>;

using Kernel = RbfOptions::Kernel;

// Kernels in their conditionally positive definite sign (−r for the biharmonic one), in unit coordinates;
// the sign does not change the interpolant, but it is the one the ridge λ must be added to. R is a
// double or a block array.
template <Kernel kernel, class R>
R phi(const R& r) {
  if constexpr (kernel == Kernel::linear)
    return -r;
  else
    return r * r * r;
}

// ∇φ(|d|) = (φ'(r) / r) d; this is φ'(r) / r, with the linear kernel's undefined cone tip taken as 0.
template <Kernel kernel, class R>
R phi_gradient_factor(const R& r) {
  if constexpr (kernel == Kernel::linear)
    return (r > 0.0).select(-r.inverse(), 0.0);
  else
    return 3.0 * r;
}

// Where the unit coordinates of the system are: the markers' centroid and RMS distance from it.
struct MarkerFrame {
  glm::dvec3 centre{0.0};
  double scale = 0.0;
};

MarkerFrame marker_frame(std::span<const glm::dvec3> markers) {
  MarkerFrame frame;
  for (const auto& c : markers) frame.centre += c;
  frame.centre /= static_cast<double>(markers.size());
  double sum_squares = 0.0;
  for (const auto& c : markers) sum_squares += glm::dot(c - frame.centre, c - frame.centre);
  frame.scale = std::sqrt(sum_squares / static_cast<double>(markers.size()));
  return frame;
}

std::string format_point(const glm::dvec3& p) {
  return fmt::format("({:.6g}, {:.6g}, {:.6g})", p.x, p.y, p.z);
}

bool is_finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

void check_input(std::span<const glm::dvec3> markers, std::span<const glm::dvec3> vertices, const RbfOptions& options) {
  if (!std::isfinite(options.regularization) || options.regularization < 0.0)
    throw DataError(fmt::format("RBF deformer: regularization must be finite and ≥ 0, got {}", options.regularization));
  if (options.threads < 0) throw DataError(fmt::format("RBF deformer: threads must be ≥ 0, got {}", options.threads));
  if (markers.size() < 4)
    throw DataError(
        fmt::format("RBF deformer: {} markers given, at least 4 (not coplanar) are needed to determine "
                    "the affine part",
                    markers.size()));
  for (std::size_t i = 0; i < markers.size(); ++i)
    if (!is_finite(markers[i]))
      throw DataError(fmt::format("RBF deformer: rest marker {} is not finite: {}", i, format_point(markers[i])));
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (!is_finite(vertices[i]))
      throw DataError(fmt::format("RBF deformer: rest vertex {} is not finite: {}", i, format_point(vertices[i])));
}

// Coincident markers make two interpolation conditions contradict (or repeat) each other; coplanar ones
// leave the affine part's component along the plane normal free. Both make the system singular.
void check_marker_layout(std::span<const glm::dvec3> markers, const MarkerFrame& frame) {
  const double tolerance = 1e-9 * frame.scale;
  std::string pairs;
  std::size_t pair_count = 0;
  for (std::size_t i = 0; i < markers.size(); ++i)
    for (std::size_t j = i + 1; j < markers.size(); ++j)
      if (glm::distance(markers[i], markers[j]) <= tolerance) {
        if (pair_count < 8)
          pairs += fmt::format("{}{} and {} at {}", pair_count ? "; " : "", i, j, format_point(markers[i]));
        else if (pair_count == 8)
          pairs += "; …";
        ++pair_count;
      }
  if (pair_count > 0)
    throw DataError(fmt::format("RBF deformer: {} pair(s) of rest markers coincide: {}", pair_count, pairs));

  // Principal axes of the unit-size layout; how far the markers lie from the main axis, and from the
  // plane of the two main axes, decides.
  Eigen::MatrixX3d centred(static_cast<Eigen::Index>(markers.size()), 3);
  for (std::size_t i = 0; i < markers.size(); ++i) {
    glm::dvec3 d = (markers[i] - frame.centre) / frame.scale;
    centred.row(static_cast<Eigen::Index>(i)) << d.x, d.y, d.z;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(centred.transpose() * centred);
  const Eigen::Vector3d main_axis = axes.eigenvectors().col(2), normal = axes.eigenvectors().col(0);
  const Eigen::MatrixX3d off_axis = centred - (centred * main_axis) * main_axis.transpose();
  if (off_axis.rowwise().norm().maxCoeff() <= 1e-8)
    throw DataError(
        fmt::format("RBF deformer: the {} rest markers are collinear (along {}): the affine part of the "
                    "deformation is then undetermined; add markers off that line",
                    markers.size(), format_point({main_axis(0), main_axis(1), main_axis(2)})));
  if (double thickness = (centred * normal).cwiseAbs().maxCoeff(); thickness <= 1e-8)
    throw DataError(
        fmt::format("RBF deformer: the {} rest markers are coplanar (all within {:.3g} of the plane "
                    "through {} with normal {}): the affine part of the deformation is then "
                    "undetermined; add a marker off that plane",
                    markers.size(), thickness * frame.scale, format_point(frame.centre),
                    format_point({normal(0), normal(1), normal(2)})));
}

}  // namespace

struct RbfDeformer::Impl {
  Impl(std::span<const glm::dvec3> markers, std::span<const glm::dvec3> vertices, const RbfOptions& options_in,
       const MarkerFrame& frame);

  template <Kernel kernel>
  void sum_kernels(std::size_t block_begin, std::size_t block_end, std::span<glm::dvec3> out) const;
  void sum_influence(std::size_t block_begin, std::size_t block_end, std::span<glm::dvec3> out) const;
  template <Kernel kernel>
  void jacobians(std::size_t block_begin, std::size_t block_end, std::span<glm::dmat3> out) const;
  void for_blocks(const std::function<void(std::size_t, std::size_t)>& linear,
                  const std::function<void(std::size_t, std::size_t)>& cubic) {
    parallel.run(block_count, options.kernel == Kernel::linear ? linear : cubic);
  }
  glm::dvec3 affine_displacement(const glm::dvec3& p) const { return affine * (p - centre) + offset; }

  RbfOptions options;
  std::size_t marker_count = 0, vertex_count = 0, block_count = 0;
  glm::dvec3 centre{0.0};
  double scale = 1.0;  // RMS distance of the rest markers from their centroid
  std::vector<glm::dvec3> rest_markers, rest_vertices;
  Eigen::MatrixX3d unit_markers;  // (c − centre) / scale
  // Per block: x[block_size], y[block_size], z[block_size] of (v − centre) / scale, zero-padded.
  std::vector<double> unit_vertices;
  // (m + 4) × m: interpolant coefficients (kernel weights in unit coordinates, then the affine rows
  // for unit x, y, z and 1) = coefficient_map · marker displacements.
  Eigen::MatrixXd coefficient_map;
  Eigen::MatrixXd affine_tail;  // m × 4: [u 1] of the markers
  // 4 × m: least-squares affine fit of the marker displacements. The fit is taken out before the solve:
  // for an affine motion the kernel weights then come from a rounding-level residual and vanish, instead
  // of carrying the cond(system)·ε noise of the solve, which the cubic kernel amplifies far from the
  // markers (1e-9 → 1e-13 scene units in the tests).
  Eigen::MatrixXd affine_fit_map;
  // Per block, per marker: block_size floats of that marker's influence on the block's vertices, i.e. the
  // cardinal function of the marker. Applied to the non-affine residual only (see deform()).
  std::vector<float> influence;

  // Per frame.
  Eigen::MatrixX3d displacements, coefficients, residuals;
  Eigen::Matrix<double, 4, 3> affine_fit;
  glm::dmat3 affine{0.0};  // the affine part: displacement = affine · (p − centre) + offset
  glm::dvec3 offset{0.0};

  std::vector<glm::dmat3> jacobian_buffer;  // for deform_normals

  ParallelFor parallel;
};

RbfDeformer::Impl::Impl(std::span<const glm::dvec3> markers, std::span<const glm::dvec3> vertices,
                        const RbfOptions& options_in, const MarkerFrame& frame)
    : options(options_in),
      marker_count(markers.size()),
      vertex_count(vertices.size()),
      block_count((vertices.size() + block_size - 1) / block_size),
      centre(frame.centre),
      scale(frame.scale),
      rest_markers(markers.begin(), markers.end()),
      rest_vertices(vertices.begin(), vertices.end()),
      parallel([&] {
        int requested = options_in.threads > 0 ? options_in.threads
                                               : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
        auto useful = static_cast<int>(
            std::max<std::size_t>(1, (vertices.size() + min_vertices_per_thread - 1) / min_vertices_per_thread));
        return std::min(requested, useful);
      }()) {
  const auto m = static_cast<Eigen::Index>(marker_count);
  unit_markers.resize(m, 3);
  for (Eigen::Index i = 0; i < m; ++i) {
    glm::dvec3 u = (markers[static_cast<std::size_t>(i)] - centre) / scale;
    unit_markers.row(i) << u.x, u.y, u.z;
  }
  unit_vertices.assign(block_count * 3 * block_size, 0.0);
  for (std::size_t i = 0; i < vertex_count; ++i) {
    glm::dvec3 u = (vertices[i] - centre) / scale;
    double* block = &unit_vertices[i / block_size * 3 * block_size];
    std::size_t v = i % block_size;
    block[v] = u.x;
    block[block_size + v] = u.y;
    block[2 * block_size + v] = u.z;
  }

  const double lambda = options.regularization / (options.kernel == Kernel::linear ? scale : scale * scale * scale);
  Eigen::MatrixXd system = rbf_saddle_system(options.kernel, unit_markers, lambda);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(system);
  if (double rcond = lu.rcond(); !(rcond > 1e-14))
    throw DataError(
        fmt::format("RBF deformer: the interpolation system of the {} rest markers is numerically "
                    "singular (reciprocal condition {:.2g}); are some markers nearly coincident or "
                    "nearly coplanar?",
                    marker_count, rcond));
  Eigen::MatrixXd right_side = Eigen::MatrixXd::Zero(m + 4, m);
  right_side.topRows(m).setIdentity();
  coefficient_map = lu.solve(right_side);
  affine_tail = system.topRightCorner(m, 4);
  // Normal equations suffice: in unit coordinates PᵀP is diag(m · covariance, m), well conditioned for
  // any layout that passed the coplanarity check.
  const Eigen::Matrix4d normal_matrix = affine_tail.transpose() * affine_tail;
  affine_fit_map = normal_matrix.ldlt().solve(affine_tail.transpose());

  displacements.setZero(m, 3);
  coefficients.setZero(m + 4, 3);
  residuals.setZero(m, 3);

  if (vertex_count * marker_count * sizeof(float) > options.max_influence_bytes) return;
  // Row of the influence matrix of vertex x: k(x)ᵀ · coefficient_map, k(x) = [φ(|x − cⱼ|)…, x, 1].
  influence.resize(block_count * marker_count * block_size);
  const auto precompute = [&](std::size_t begin, std::size_t end) {
    Eigen::MatrixXd k(block_size, m + 4), r(block_size, m);
    for (std::size_t b = begin; b < end; ++b) {
      const double* x = &unit_vertices[b * 3 * block_size];
      for (std::size_t v = 0; v < block_size; ++v) {
        auto row = static_cast<Eigen::Index>(v);
        Eigen::RowVector3d u(x[v], x[block_size + v], x[2 * block_size + v]);
        for (Eigen::Index j = 0; j < m; ++j) k(row, j) = rbf_phi(options.kernel, (u - unit_markers.row(j)).norm());
        k.block(row, m, 1, 3) = u;
        k(row, m + 3) = 1.0;
      }
      r.noalias() = k * coefficient_map;
      float* out = &influence[b * marker_count * block_size];
      for (Eigen::Index j = 0; j < m; ++j)
        for (std::size_t v = 0; v < block_size; ++v)
          out[static_cast<std::size_t>(j) * block_size + v] = static_cast<float>(r(static_cast<Eigen::Index>(v), j));
    }
  };
  parallel.run(block_count, std::cref(precompute));
}

template <Kernel kernel>
void RbfDeformer::Impl::sum_kernels(std::size_t block_begin, std::size_t block_end, std::span<glm::dvec3> out) const {
  const auto m = static_cast<Eigen::Index>(marker_count);
  for (std::size_t b = block_begin; b < block_end; ++b) {
    const double* block = &unit_vertices[b * 3 * block_size];
    ConstBlock x(block), y(block + block_size), z(block + 2 * block_size);
    BlockArray sum_x = BlockArray::Zero(), sum_y = BlockArray::Zero(), sum_z = BlockArray::Zero();
    for (Eigen::Index j = 0; j < m; ++j) {
      BlockArray f = phi<kernel>(BlockArray(
          ((x - unit_markers(j, 0)).square() + (y - unit_markers(j, 1)).square() + (z - unit_markers(j, 2)).square())
              .sqrt()));
      sum_x += coefficients(j, 0) * f;
      sum_y += coefficients(j, 1) * f;
      sum_z += coefficients(j, 2) * f;
    }
    std::size_t first = b * block_size, count = std::min(block_size, vertex_count - first);
    for (std::size_t v = 0; v < count; ++v) {
      const glm::dvec3& p = rest_vertices[first + v];
      auto i = static_cast<Eigen::Index>(v);
      out[first + v] = p + affine_displacement(p) + glm::dvec3(sum_x(i), sum_y(i), sum_z(i));
    }
  }
}

void RbfDeformer::Impl::sum_influence(std::size_t block_begin, std::size_t block_end, std::span<glm::dvec3> out) const {
  const double* residual_x = residuals.col(0).data();
  const double* residual_y = residuals.col(1).data();
  const double* residual_z = residuals.col(2).data();
  for (std::size_t b = block_begin; b < block_end; ++b) {
    const float* rows = &influence[b * marker_count * block_size];
    double sum_x[block_size] = {}, sum_y[block_size] = {}, sum_z[block_size] = {};
    for (std::size_t j = 0; j < marker_count; ++j) {
      const float* row = rows + j * block_size;
      const double rx = residual_x[j], ry = residual_y[j], rz = residual_z[j];
      for (std::size_t v = 0; v < block_size; ++v) {
        double r = row[v];
        sum_x[v] += r * rx;
        sum_y[v] += r * ry;
        sum_z[v] += r * rz;
      }
    }
    std::size_t first = b * block_size, count = std::min(block_size, vertex_count - first);
    for (std::size_t v = 0; v < count; ++v) {
      const glm::dvec3& p = rest_vertices[first + v];
      out[first + v] = p + affine_displacement(p) + glm::dvec3(sum_x[v], sum_y[v], sum_z[v]);
    }
  }
}

template <Kernel kernel>
void RbfDeformer::Impl::jacobians(std::size_t block_begin, std::size_t block_end, std::span<glm::dmat3> out) const {
  const auto m = static_cast<Eigen::Index>(marker_count);
  for (std::size_t b = block_begin; b < block_end; ++b) {
    const double* block = &unit_vertices[b * 3 * block_size];
    ConstBlock x(block), y(block + block_size), z(block + 2 * block_size);
    // jacobian[3 k + l]: ∂(kernel part of displacement k)/∂(unit coordinate l), per vertex of the block.
    BlockArray jacobian[9];
    for (auto& entry : jacobian) entry.setZero();
    for (Eigen::Index j = 0; j < m; ++j) {
      const BlockArray dx = x - unit_markers(j, 0), dy = y - unit_markers(j, 1), dz = z - unit_markers(j, 2);
      const BlockArray g = phi_gradient_factor<kernel>(BlockArray((dx.square() + dy.square() + dz.square()).sqrt()));
      for (int k = 0; k < 3; ++k) {
        const BlockArray wg = coefficients(j, k) * g;
        jacobian[3 * k] += wg * dx;
        jacobian[3 * k + 1] += wg * dy;
        jacobian[3 * k + 2] += wg * dz;
      }
    }
    std::size_t first = b * block_size, count = std::min(block_size, vertex_count - first);
    for (std::size_t v = 0; v < count; ++v) {
      glm::dmat3 map = glm::dmat3(1.0) + affine;
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) map[l][k] += jacobian[3 * k + l](static_cast<Eigen::Index>(v)) / scale;
      out[first + v] = map;
    }
  }
}

RbfDeformer::RbfDeformer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RbfDeformer::~RbfDeformer() = default;
RbfDeformer::RbfDeformer(RbfDeformer&&) noexcept = default;
RbfDeformer& RbfDeformer::operator=(RbfDeformer&&) noexcept = default;

int RbfDeformer::marker_count() const {
  return static_cast<int>(impl_->marker_count);
}
int RbfDeformer::vertex_count() const {
  return static_cast<int>(impl_->vertex_count);
}
bool RbfDeformer::precomputed_influence() const {
  return !impl_->influence.empty();
}

void RbfDeformer::deform(std::span<const glm::dvec3> markers, std::span<glm::dvec3> vertices_out) {
  Impl& d = *impl_;
  if (markers.size() != d.marker_count || vertices_out.size() != d.vertex_count)
    throw std::logic_error(
        fmt::format("RbfDeformer::deform: {} markers and {} output vertices given, {} and {} expected", markers.size(),
                    vertices_out.size(), d.marker_count, d.vertex_count));
  for (std::size_t i = 0; i < d.marker_count; ++i) {
    if (!is_finite(markers[i]))
      throw std::logic_error(fmt::format("RbfDeformer::deform: marker {} is not finite: {} (fill gaps first)", i,
                                         format_point(markers[i])));
    glm::dvec3 displacement = markers[i] - d.rest_markers[i];
    d.displacements.row(static_cast<Eigen::Index>(i)) << displacement.x, displacement.y, displacement.z;
  }
  // Affine fit first (see Impl::affine_fit_map), then the kernel weights and the interpolant's own
  // correction of the affine part from what the fit leaves.
  d.affine_fit.noalias() = d.affine_fit_map.lazyProduct(d.displacements);
  d.residuals.noalias() = d.displacements - d.affine_tail.lazyProduct(d.affine_fit);
  d.coefficients.noalias() = d.coefficient_map.lazyProduct(d.residuals);
  d.coefficients.bottomRows(4) += d.affine_fit;
  const auto m = static_cast<Eigen::Index>(d.marker_count);
  for (int l = 0; l < 3; ++l)
    for (int k = 0; k < 3; ++k) d.affine[l][k] = d.coefficients(m + l, k) / d.scale;
  d.offset = {d.coefficients(m + 3, 0), d.coefficients(m + 3, 1), d.coefficients(m + 3, 2)};

  // The loop bodies go to ParallelFor by reference, which std::function stores without allocating.
  if (d.influence.empty()) {
    const auto linear = [&](std::size_t b, std::size_t e) { d.sum_kernels<Kernel::linear>(b, e, vertices_out); };
    const auto cubic = [&](std::size_t b, std::size_t e) { d.sum_kernels<Kernel::cubic>(b, e, vertices_out); };
    if (d.options.kernel == Kernel::linear)
      d.parallel.run(d.block_count, std::cref(linear));
    else
      d.parallel.run(d.block_count, std::cref(cubic));
    return;
  }
  // The float rows carry only what the interpolant's affine part leaves, so affine motions stay exact in
  // double and rounding scales with the non-affine motion. At a marker its row is the unit vector (exact
  // in float), so markers are still interpolated exactly.
  d.residuals.noalias() = d.displacements - d.affine_tail.lazyProduct(d.coefficients.bottomRows(4));
  const auto influence = [&](std::size_t b, std::size_t e) { d.sum_influence(b, e, vertices_out); };
  d.parallel.run(d.block_count, std::cref(influence));
}

void RbfDeformer::deform_gradients(std::span<glm::dmat3> out) {
  Impl& d = *impl_;
  if (out.size() != d.vertex_count)
    throw std::logic_error(fmt::format("RbfDeformer::deform_gradients: {} outputs given, {} expected", out.size(),
                                       d.vertex_count));
  d.for_blocks([&](std::size_t b, std::size_t e) { d.jacobians<Kernel::linear>(b, e, out); },
               [&](std::size_t b, std::size_t e) { d.jacobians<Kernel::cubic>(b, e, out); });
}

void RbfDeformer::deform_normals(std::span<const glm::dvec3> rest_normals, std::span<glm::dvec3> normals_out) {
  Impl& d = *impl_;
  if (rest_normals.size() != d.vertex_count || normals_out.size() != d.vertex_count)
    throw std::logic_error(fmt::format("RbfDeformer::deform_normals: {} rest normals and {} outputs given, {} expected",
                                       rest_normals.size(), normals_out.size(), d.vertex_count));
  d.jacobian_buffer.resize(d.vertex_count);
  deform_gradients(d.jacobian_buffer);
  for (std::size_t v = 0; v < d.vertex_count; ++v) normals_out[v] = deformed_normal(d.jacobian_buffer[v], rest_normals[v]);
}

Expected<RbfDeformer> make_rbf_deformer(std::span<const glm::dvec3> rest_markers,
                                        std::span<const glm::dvec3> rest_vertices, RbfOptions options) {
  return catch_data_errors([&] {
    check_input(rest_markers, rest_vertices, options);
    MarkerFrame frame = marker_frame(rest_markers);
    check_marker_layout(rest_markers, frame);
    return RbfDeformer(std::make_unique<RbfDeformer::Impl>(rest_markers, rest_vertices, options, frame));
  });
}

}  // namespace facewarp
