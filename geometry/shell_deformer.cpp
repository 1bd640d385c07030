// Thin-shell deformer: the system is built on the region's triangles with UV seams welded (a seam must not
// cut the shell), the markers enter as linear constraints C d = D, and the constrained minimiser of
// dᵀ (L M⁻¹ L + α L) d is found without the bending energy's own matrix (its factor would be three times
// the Laplacian's): the energy is L M⁻¹ (L + α M), so its pseudo-inverse applied to Cᵀ takes a solve with
// the Laplacian (grounded on each piece) and one with L + α M, both sparse Cholesky factors of the mesh's
// 1-ring pattern, and a small dense system for the markers' multipliers and each piece's constant. The rows
// of the resulting W are the per-vertex weights, truncated and renormalised; their gradients come from the
// triangles' linear interpolation, averaged at the vertices by area.
#include "geometry/shell_deformer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "geometry/cotangent_laplacian.h"
#include "geometry/disjoint_sets.h"
#include "geometry/mesh_setup.h"
#include "geometry/sparse_cholesky.h"

namespace facewarp {
namespace {

// An orthonormal tangent frame (e1, e2) with e1 × e2 = n for a unit n (Duff et al., "Building an
// orthonormal basis, revisited", 2017); any frame for n = 0.
std::array<glm::dvec3, 2> tangent_frame(const glm::dvec3& n) {
  if (glm::dot(n, n) == 0.0) return {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)};
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
  return {glm::dvec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), glm::dvec3(b, sign + n.y * n.y * a, -n.y)};
}

}  // namespace

Expected<ShellDeformer> make_shell_deformer(const Mesh& rest, std::span<const SurfacePoint> markers,
                                            std::span<const std::string> names, const std::vector<bool>& region,
                                            const ShellOptions& options) {
  return catch_data_errors([&] {
    const auto start = std::chrono::steady_clock::now();
    const size_t n = rest.positions.size();
    const int marker_count = static_cast<int>(markers.size());
    auto name = [&](int m) {
      return m < static_cast<int>(names.size()) ? fmt::format("'{}'", names[m]) : fmt::format("{}", m);
    };
    if (marker_count < 3)
      throw DataError(fmt::format("shell deformer: {} markers given, at least 3 are needed", marker_count));
    if (!region.empty() && region.size() != n)
      throw DataError(fmt::format("shell deformer: region has {} entries for {} vertices", region.size(), n));
    if (!(options.stretch >= 0.0) || !std::isfinite(options.stretch))
      throw DataError(fmt::format("shell deformer: stretch must be finite and >= 0, not {}", options.stretch));
    if (options.weights_per_vertex < 0)
      throw DataError(
          fmt::format("shell deformer: weights per vertex must be >= 0, not {}", options.weights_per_vertex));
    if (!options.ignored.empty() && options.ignored.size() != markers.size())
      throw DataError(
          fmt::format("shell deformer: {} ignored flags for {} markers", options.ignored.size(), markers.size()));
    if (!options.keep.empty() && options.keep.size() != n)
      throw DataError(fmt::format("shell deformer: {} fade entries for {} vertices", options.keep.size(), n));
    auto in_region = [&](int v) { return region.empty() || region[v]; };

    // Welded vertices along UV seams, and the region's triangles on them.
    const WeldMap weld = weld_uv_seams(rest);
    const int welded = weld.welded_count();
    std::vector<glm::dvec3> rest_normals = vertex_normals(rest, weld);
    const double diagonal = rest.bounding_diagonal();
    std::vector<int> region_triangle(rest.triangles.size(), -1);  // file triangle → index into `triangles`
    std::vector<std::array<int, 3>> triangles;
    for (size_t t = 0; t < rest.triangles.size(); ++t) {
      const auto& c = rest.triangles[t];
      if (!in_region(c[0]) || !in_region(c[1]) || !in_region(c[2])) continue;
      std::array<int, 3> w = {weld.welded_of[c[0]], weld.welded_of[c[1]], weld.welded_of[c[2]]};
      if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
      const glm::dvec3 &a = rest.positions[c[0]], &b = rest.positions[c[1]], &d = rest.positions[c[2]];
      if (glm::length(glm::cross(b - a, d - a)) <= 1e-14 * diagonal * diagonal) continue;
      region_triangle[t] = static_cast<int>(triangles.size());
      triangles.push_back(w);
    }
    {  // Non-manifold edges make the Laplacian meaningless there.
      std::unordered_map<uint64_t, int> uses;
      for (const auto& t : triangles)
        for (int k = 0; k < 3; ++k) {
          auto [a, b] = std::minmax(t[k], t[(k + 1) % 3]);
          if (++uses[edge_key(a, b)] == 3)
            throw DataError(fmt::format(
                "shell deformer: the region is not manifold: the edge between vertices {} and {} has 3 or more "
                "triangles",
                weld.first_of[a], weld.first_of[b]));
        }
    }

    // Pieces of the region and the markers on them.
    std::vector<int> parent(welded);
    std::iota(parent.begin(), parent.end(), 0);
    std::vector<char> used(welded, 0);
    for (const auto& t : triangles) {
      for (int k = 0; k < 3; ++k) used[t[k]] = 1;
      parent[find_root(parent, t[1])] = find_root(parent, t[0]);
      parent[find_root(parent, t[2])] = find_root(parent, t[0]);
    }
    ShellDeformer deformer;
    ShellReport& report = deformer.report_;
    std::vector<int> active;  // markers that constrain the shell
    std::vector<char> piece_has_marker(welded, 0);
    for (int m = 0; m < marker_count; ++m) {
      const SurfacePoint& p = markers[m];
      if (p.triangle < 0 || p.triangle >= static_cast<int>(rest.triangles.size()))
        throw DataError(fmt::format("shell deformer: marker {} is not on the mesh", name(m)));
      deformer.rest_markers_.push_back(evaluate(rest, p));
      if (!options.ignored.empty() && options.ignored[m]) {
        report.ignored_markers.push_back(m);
        continue;
      }
      deformer.rigid_markers_.push_back(m);
      if (region_triangle[p.triangle] < 0) {
        report.markers_off_region.push_back(m);
        continue;
      }
      active.push_back(m);
      piece_has_marker[find_root(parent, triangles[region_triangle[p.triangle]][0])] = 1;
    }
    // Local unknowns: welded vertices on a piece with a marker.
    std::vector<int> local(welded, -1), welded_of_local;
    std::vector<int> piece_size(welded, 0);
    for (int v = 0; v < welded; ++v)
      if (used[v]) ++piece_size[find_root(parent, v)];
    int unknowns = 0;
    for (int v = 0; v < welded; ++v) {
      if (!used[v]) continue;
      int root = find_root(parent, v);
      if (piece_has_marker[root]) {
        local[v] = unknowns++;
        welded_of_local.push_back(v);
      } else if (root == v) {
        report.markerless_pieces.push_back({piece_size[root], weld.first_of[v]});
      }
    }
    if (active.size() < 1) throw DataError("shell deformer: no marker lies on the region");
    if (deformer.rigid_markers_.size() < 3)
      throw DataError(
          fmt::format("shell deformer: {} markers left once the ignored ones are out, at least 3 are needed",
                      deformer.rigid_markers_.size()));
    if (report.ignored_markers.empty()) deformer.rigid_markers_.clear();  // all of them
    // Two markers on one point can not both be met.
    double edge_sum = 0.0;
    int edge_count = 0;
    for (const auto& t : triangles)
      for (int k = 0; k < 3; ++k) {
        edge_sum += glm::distance(rest.positions[weld.first_of[t[k]]], rest.positions[weld.first_of[t[(k + 1) % 3]]]);
        ++edge_count;
      }
    const double h = edge_sum / edge_count;
    for (size_t a = 0; a < active.size(); ++a)
      for (size_t b = a + 1; b < active.size(); ++b)
        if (glm::distance(deformer.rest_markers_[active[a]], deformer.rest_markers_[active[b]]) < 1e-3 * h)
          throw DataError(fmt::format("shell deformer: markers {} and {} are on the same point of the surface",
                                      name(active[a]), name(active[b])));

    // The energy's parts: L (cotangent Laplacian, positive semi-definite), M (lumped mass).
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(unknowns);
    for (const auto& t : triangles) {
      if (local[t[0]] < 0) continue;
      add_cotangent_triangle({rest.positions[weld.first_of[t[0]]], rest.positions[weld.first_of[t[1]]],
                              rest.positions[weld.first_of[t[2]]]},
                             {local[t[0]], local[t[1]], local[t[2]]}, entries, mass);
    }
    Eigen::SparseMatrix<double> laplacian(unknowns, unknowns);
    laplacian.setFromTriplets(entries.begin(), entries.end());
    const double alpha = options.stretch / (h * h);

    // Each piece's first unknown grounds its Laplacian: L_g is L with that row and column the identity's.
    std::vector<int> piece_of(unknowns), piece_of_root(welded, -1);
    std::vector<char> grounded(unknowns, 0);
    int pieces = 0;
    for (int l = 0; l < unknowns; ++l) {
      int& piece = piece_of_root[find_root(parent, welded_of_local[l])];
      if (piece < 0) {
        piece = pieces++;
        grounded[l] = 1;
      }
      piece_of[l] = piece;
    }
    Eigen::SparseMatrix<double> grounded_laplacian = laplacian;
    for (int j = 0; j < unknowns; ++j)
      for (Eigen::SparseMatrix<double>::InnerIterator it(grounded_laplacian, j); it; ++it)
        if (grounded[j] || grounded[it.row()]) it.valueRef() = it.row() == j ? 1.0 : 0.0;
    // With α > 0, A = L + α M as well (definite); with α = 0 the second solve is L_g's again.
    Eigen::SparseMatrix<double> stretched;
    if (alpha > 0.0) {
      stretched = laplacian;
      stretched.diagonal() += alpha * mass;
    }
    deformer.parallel_ = std::make_unique<ParallelFor>(options.threads);
    ParallelFor& parallel = *deformer.parallel_;
    const int threads = parallel.threads();
    auto solved = [](bool ok) {
      if (!ok) throw DataError("shell deformer: the shell's system could not be solved");
    };
    SparseCholesky laplacian_factor, stretched_factor;  // one pattern (L_g keeps L's entries), one analysis
    laplacian_factor.analyzePattern(grounded_laplacian);
    if (alpha > 0.0) {
      stretched_factor.analyze_as(laplacian_factor);
      if (stretched_factor.info() == Eigen::Success) stretched_factor.factorize(stretched);
    }
    if (laplacian_factor.info() == Eigen::Success) laplacian_factor.factorize(grounded_laplacian);
    if (laplacian_factor.info() != Eigen::Success || (alpha > 0.0 && stretched_factor.info() != Eigen::Success))
      throw DataError("shell deformer: the shell's system is singular (is the region's Laplacian degenerate?)");

    // The minimiser of dᵀ K d with K = L M⁻¹ L + α L = L M⁻¹ (L + α M), subject to C d = D: K d = Cᵀ λ,
    // so d = K⁺ Cᵀ λ plus a constant on each piece, with Σ λ = 0 over each piece's markers (a constant
    // displacement costs nothing). K⁺ Cᵀ takes one solve with L_g (X: L X = Cᵀ − e_ground on each piece's
    // markers' columns, which the constraint Σ λ = 0 cancels), then one of M X less its mean over the piece
    // (a constant in X only adds a constant to d) with A, or with α = 0 with L_g again. Without the mean,
    // A's solve would carry a constant of 1/α in every column.
    const int constraints = static_cast<int>(active.size());
    std::vector<int> marker_piece(constraints);
    std::vector<std::vector<int>> piece_markers(pieces);
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(unknowns, constraints);
    for (int r = 0; r < constraints; ++r) {
      const SurfacePoint& p = markers[active[r]];
      const auto& t = triangles[region_triangle[p.triangle]];
      marker_piece[r] = piece_of[local[t[0]]];
      piece_markers[marker_piece[r]].push_back(r);
      for (int k = 0; k < 3; ++k)
        if (!grounded[local[t[k]]]) g(local[t[k]], r) += p.barycentric[k];
    }
    solved(laplacian_factor.solve_in_place(g, threads));
    std::vector<double> piece_mass(pieces, 0.0);
    for (int l = 0; l < unknowns; ++l) piece_mass[piece_of[l]] += mass[l];
    parallel.run(constraints, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        double* column = g.col(static_cast<Eigen::Index>(r)).data();
        const int piece = marker_piece[r];
        double moment = 0.0;
        for (int l = 0; l < unknowns; ++l)
          if (piece_of[l] == piece) moment += mass[l] * column[l];
        const double mean = moment / piece_mass[piece];
        for (int l = 0; l < unknowns; ++l)
          if (piece_of[l] == piece) column[l] = alpha == 0.0 && grounded[l] ? 0.0 : mass[l] * (column[l] - mean);
      }
    });
    solved((alpha == 0.0 ? laplacian_factor : stretched_factor).solve_in_place(g, threads));

    // The multipliers on the constraint Σ λ = 0 per piece: λ = P μ with P an orthonormal basis of it (per
    // piece, the columns of the Householder reflection that takes its first marker's axis to the piece's
    // mean direction, but that one), so that Pᵀ (C G) P μ = Pᵀ D is symmetric and definite for independent
    // markers; each piece's constant is then the mean over its markers of D − C G λ.
    Eigen::MatrixXd cg(constraints, constraints);
    for (int q = 0; q < constraints; ++q) {
      const SurfacePoint& p = markers[active[q]];
      const auto& t = triangles[region_triangle[p.triangle]];
      cg.row(q) = p.barycentric[0] * g.row(local[t[0]]) + p.barycentric[1] * g.row(local[t[1]]) +
                  p.barycentric[2] * g.row(local[t[2]]);
    }
    Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(constraints, constraints - pieces);
    for (int piece = 0, column = 0; piece < pieces; ++piece) {
      const std::vector<int>& on = piece_markers[piece];
      Eigen::VectorXd u = Eigen::VectorXd::Zero(constraints);
      for (int r : on) u[r] = 1.0 / std::sqrt(static_cast<double>(on.size()));
      u[on[0]] -= 1.0;
      const double uu = u.squaredNorm();
      for (size_t k = 1; k < on.size(); ++k, ++column) {
        basis.col(column) = (-2.0 * u[on[k]] / uu) * u;
        basis(on[k], column) += 1.0;
      }
    }
    Eigen::MatrixXd reduced = basis.transpose() * cg * basis;
    reduced = 0.5 * (reduced + reduced.transpose()).eval();
    // Independence judged on the system scaled to a unit diagonal.
    const Eigen::VectorXd reduced_diagonal = reduced.diagonal();
    const bool positive = (reduced_diagonal.array() > 0.0).all();
    const Eigen::VectorXd unit = positive ? reduced_diagonal.cwiseSqrt().cwiseInverse().eval() : reduced_diagonal;
    Eigen::LLT<Eigen::MatrixXd> cholesky(unit.asDiagonal() * reduced * unit.asDiagonal());
    if (!positive || cholesky.info() != Eigen::Success || (reduced.size() > 0 && !(cholesky.rcond() >= 1e-12)))
      throw DataError(
          "shell deformer: the markers' constraints are dependent (more than three markers in one triangle, or "
          "two on one vertex)");
    // λ = T D with T = P (Pᵀ C G P)⁻¹ Pᵀ; a piece's constant: the mean over its markers of (I − C G T) D.
    const Eigen::MatrixXd multipliers =
        basis * (unit.asDiagonal() * cholesky.solve(unit.asDiagonal() * basis.transpose()));
    const Eigen::MatrixXd residual = Eigen::MatrixXd::Identity(constraints, constraints) - cg * multipliers;
    Eigen::MatrixXd constants = Eigen::MatrixXd::Zero(pieces, constraints);
    for (int r = 0; r < constraints; ++r)
      constants.row(marker_piece[r]) += residual.row(r) / static_cast<double>(piece_markers[marker_piece[r]].size());
    // W = G T + 1_piece constants (a row per unknown, a column per marker), in G's place a block of rows at a
    // time. The blocks are the same whatever the threads (a product's rounding depends on its shape), so that
    // the weights are the same to the last bit with any thread count.
    Eigen::MatrixXd& w = g;
    constexpr Eigen::Index rows_per_block = 64;
    const auto row_blocks = static_cast<size_t>((unknowns + rows_per_block - 1) / rows_per_block);
    parallel.run(row_blocks, [&](size_t begin, size_t end) {
      for (size_t b = begin; b < end; ++b) {
        const auto first = static_cast<Eigen::Index>(b) * rows_per_block;
        const auto count = std::min<Eigen::Index>(rows_per_block, unknowns - first);
        Eigen::MatrixXd block = w.middleRows(first, count) * multipliers;
        for (Eigen::Index v = 0; v < count; ++v) block.row(v) += constants.row(piece_of[first + v]);
        w.middleRows(first, count) = block;
      }
    });

    // Per local vertex, its weights' gradient as a combination of the weights at its 1-ring (the
    // area-weighted average over its triangles of their linear interpolation), taken along the vertex's
    // rest tangent frame: slope_r(v) = Σ_u c_u w(u, r).
    std::vector<std::vector<std::pair<int, glm::dvec2>>> slope_of(unknowns);
    {
      std::vector<std::vector<std::pair<int, double>>> incident(unknowns);  // (triangle, area)
      for (size_t ti = 0; ti < triangles.size(); ++ti)
        if (local[triangles[ti][0]] >= 0) {
          const auto& t = triangles[ti];
          const glm::dvec3 &a = rest.positions[weld.first_of[t[0]]], &b = rest.positions[weld.first_of[t[1]]],
                           &d = rest.positions[weld.first_of[t[2]]];
          for (int k = 0; k < 3; ++k)
            incident[local[t[k]]].emplace_back(static_cast<int>(ti), 0.5 * glm::length(glm::cross(b - a, d - a)));
        }
      deformer.parallel_->run(unknowns, [&](size_t begin, size_t end) {
        for (size_t v = begin; v < end; ++v) {
          double area = 0.0;
          for (auto [ti, a] : incident[v]) area += a;
          const auto frame = tangent_frame(rest_normals[weld.first_of[welded_of_local[v]]]);
          auto& terms = slope_of[v];
          for (auto [ti, a] : incident[v]) {
            const auto& t = triangles[ti];
            glm::dvec3 p[3] = {rest.positions[weld.first_of[t[0]]], rest.positions[weld.first_of[t[1]]],
                               rest.positions[weld.first_of[t[2]]]};
            glm::dvec3 normal = glm::cross(p[1] - p[0], p[2] - p[0]);
            const double twice_area = glm::length(normal);
            normal /= twice_area;
            for (int k = 0; k < 3; ++k) {
              // ∇ of corner k's hat function, averaged by area.
              const glm::dvec3 hat = (a / area) * glm::cross(normal, p[(k + 2) % 3] - p[(k + 1) % 3]) / twice_area;
              const glm::dvec2 along(glm::dot(hat, frame[0]), glm::dot(hat, frame[1]));
              const int u = local[t[k]];
              auto found = std::find_if(terms.begin(), terms.end(), [&](const auto& term) { return term.first == u; });
              if (found == terms.end())
                terms.emplace_back(u, along);
              else
                found->second += along;
            }
          }
        }
      });
    }
    std::vector<char> keeps_all(unknowns, 0);
    for (int r = 0; r < constraints; ++r)
      for (int v : triangles[region_triangle[markers[active[r]].triangle]]) keeps_all[local[v]] = 1;
    // The fade beyond the region, per local vertex, and its slopes (as the weights' are taken).
    std::vector<double> fade(options.keep.empty() ? 0 : unknowns, 1.0);
    std::vector<glm::dvec2> fade_slope(fade.size(), glm::dvec2(0.0));
    if (!fade.empty()) {
      for (int l = 0; l < unknowns; ++l) fade[l] = options.keep[weld.first_of[welded_of_local[l]]];
      for (int l = 0; l < unknowns; ++l)
        for (const auto& [u, coefficient] : slope_of[l]) fade_slope[l] += coefficient * fade[u];
    }

    // Per file vertex (seam copies share their welded vertex's row), straight into the CSR arrays: its
    // largest weights, their slopes, and the packed copy the per-frame sum reads.
    ShellWeights& weights = deformer.weights_;
    auto local_of_file = [&](size_t f) {
      const int l = local[weld.welded_of[f]];
      return l >= 0 && in_region(static_cast<int>(f)) ? l : -1;
    };
    const int kept = options.weights_per_vertex > 0 ? std::min(options.weights_per_vertex, constraints) : constraints;
    weights.offsets.assign(n + 1, 0);
    deformer.full_row_.assign(n, 0);
    for (size_t f = 0; f < n; ++f) {
      const int l = local_of_file(f);
      const int count = l < 0 ? 0 : keeps_all[l] ? constraints : kept;
      weights.offsets[f + 1] = weights.offsets[f] + count;
      deformer.full_row_[f] = l >= 0 && count == constraints;
      if (l < 0)
        ++report.rigid_vertices;
      else
        ++report.solved_vertices;
      if (l >= 0 && !fade.empty() && fade[l] < 1.0) ++report.faded_vertices;
    }
    const size_t entries_count = static_cast<size_t>(weights.offsets[n]);
    weights.markers.resize(entries_count);
    weights.weights.resize(entries_count);
    weights.slopes.resize(entries_count);
    deformer.packed_.resize(entries_count);
    parallel.run(n, [&](size_t begin, size_t end) {
      std::vector<int> order;
      std::vector<double> weight_of(constraints);
      std::vector<glm::dvec2> slopes;
      for (size_t f = begin; f < end; ++f) {
        const int v = local_of_file(f);
        if (v < 0) continue;
        const int first = weights.offsets[f], keep = weights.offsets[f + 1] - first;
        for (int r = 0; r < constraints; ++r) weight_of[r] = w(v, r);
        order.resize(constraints);
        std::iota(order.begin(), order.end(), 0);
        if (keep < constraints) {
          std::partial_sort(order.begin(), order.begin() + keep, order.end(),
                            [&](int a, int b) { return std::abs(weight_of[a]) > std::abs(weight_of[b]); });
          order.resize(keep);
        }
        slopes.clear();
        double sum = 0.0;
        glm::dvec2 slope_sum(0.0);
        for (int r : order) {
          glm::dvec2 slope(0.0);
          for (const auto& [u, coefficient] : slope_of[v]) slope += coefficient * w(u, r);
          slopes.push_back(slope);
          sum += weight_of[r];
          slope_sum += slope;
        }
        // A truncated row renormalised, its slopes those of the renormalised weights
        // (∇(w/S) = (∇w − (w/S) ∇S) / S), so that a uniform displacement stays a translation. Full rows
        // (among them the markers' own triangles, which keep the markers exact) sum to one as solved.
        for (int j = 0; j < keep; ++j) {
          double weight = weight_of[order[j]];
          glm::dvec2 slope = slopes[j];
          if (keep < constraints) {
            weight /= sum;
            slope = (slope - weight * slope_sum) / sum;
          }
          if (!fade.empty()) {  // the faded field s w: ∇(s w) = s ∇w + w ∇s
            slope = fade[v] * slope + weight * fade_slope[v];
            weight *= fade[v];
          }
          const size_t e = static_cast<size_t>(first + j);
          weights.markers[e] = active[order[j]];
          weights.weights[e] = weight;
          weights.slopes[e] = glm::vec2(slope);
          deformer.packed_[e] = {static_cast<float>(weight), weights.slopes[e].x, weights.slopes[e].y, 0.0f};
        }
      }
    });
    report.mean_weights_per_vertex =
        report.solved_vertices > 0 ? static_cast<double>(entries_count) / report.solved_vertices : 0.0;

    deformer.lane_displacements_.assign(marker_count, {});
    weights.tangents.reserve(n);
    for (const glm::dvec3& normal : rest_normals) weights.tangents.push_back(tangent_frame(normal));
    deformer.placed_ = placed_vertices(n, {});
    deformer.rest_positions_ = rest.positions;
    deformer.rest_normals_ = std::move(rest_normals);
    deformer.positions_ = rest.positions;
    deformer.normals_ = deformer.rest_normals_;
    deformer.frame_.displacements.assign(marker_count, glm::dvec3(0.0));
    report.precompute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return deformer;
  });
}

void shell_frame(std::span<const glm::dvec3> rest_markers, std::span<const glm::dvec3> markers,
                 std::span<const int> rigid_markers, ShellFrame& frame) {
  if (markers.size() != rest_markers.size())
    throw std::logic_error(
        fmt::format("shell deformer: {} markers given, {} expected", markers.size(), rest_markers.size()));
  frame.rigid = rigid_markers.empty()
                    ? best_rigid_transform(rest_markers, markers)
                    : best_rigid_transform(rest_markers, markers, rigid_markers, frame.rest_scratch, frame.scratch);
  frame.displacements.resize(markers.size());
  const glm::dmat3 inverse_rotation = glm::transpose(frame.rigid.rotation);
  for (size_t m = 0; m < markers.size(); ++m)
    frame.displacements[m] = inverse_rotation * (markers[m] - frame.rigid.translation) - rest_markers[m];
}

void ShellDeformer::deform(std::span<const glm::dvec3> markers) {
  shell_frame(rest_markers_, markers, rigid_markers_, frame_);
  for (size_t m = 0; m < markers.size(); ++m) {
    lane_displacements_[m] = to_lanes(frame_.displacements[m]);
  }
  // The loop body captures only `this`, so that std::function keeps it without allocating.
  parallel_->run(placed_.size(), [this](size_t begin, size_t end) { deform_range(begin, end); });
}

void ShellDeformer::skip_vertices(const std::vector<bool>& skipped) {
  placed_ = placed_vertices(positions_.size(), skipped);
}

// Built for the instruction sets with fused multiply-add as well, chosen when the program starts.
__attribute__((target_clones("arch=x86-64-v3", "default"))) void ShellDeformer::deform_range(size_t begin, size_t end) {
  const RigidTransform& rigid = frame_.rigid;
  for (size_t k = begin; k < end; ++k) {
    const int i = placed_[k];
    const int first = weights_.offsets[i], last = weights_.offsets[i + 1];
    if (first == last) {
      positions_[i] = rigid.apply(rest_positions_[i]);
      normals_[i] = rigid.rotation * rest_normals_[i];
      continue;
    }
    // Two entries at a time in eight lanes (one AVX register), their halves added at the end.
    Float8 d8 = {}, along_e1_8 = {}, along_e2_8 = {};
    int j = first;
    for (; j + 1 < last; j += 2) {
      Float8 entries;  // (w, slope.x, slope.y, 0) of entries j and j + 1
      std::memcpy(&entries, &packed_[j], sizeof entries);
      const Float8 displacements =
          __builtin_shufflevector(load_lanes(lane_displacements_[weights_.markers[j]]),
                                  load_lanes(lane_displacements_[weights_.markers[j + 1]]), 0, 1, 2, 3, 4, 5, 6, 7);
      d8 += __builtin_shufflevector(entries, entries, 0, 0, 0, 0, 4, 4, 4, 4) * displacements;
      along_e1_8 += __builtin_shufflevector(entries, entries, 1, 1, 1, 1, 5, 5, 5, 5) * displacements;
      along_e2_8 += __builtin_shufflevector(entries, entries, 2, 2, 2, 2, 6, 6, 6, 6) * displacements;
    }
    auto halves = [](Float8 lanes) {
      return __builtin_shufflevector(lanes, lanes, 0, 1, 2, 3) + __builtin_shufflevector(lanes, lanes, 4, 5, 6, 7);
    };
    Float4 d = halves(d8), along_e1 = halves(along_e1_8), along_e2 = halves(along_e2_8);
    if (j < last) {
      const Float4 entry = load_lanes(packed_[j]);
      const Float4 displacement = load_lanes(lane_displacements_[weights_.markers[j]]);
      d += entry[0] * displacement;
      along_e1 += entry[1] * displacement;
      along_e2 += entry[2] * displacement;
    }
    glm::dvec3 offset = first_three(d);
    if (full_row_[i]) {
      offset = glm::dvec3(0.0);
      for (int e = first; e < last; ++e) offset += weights_.weights[e] * frame_.displacements[weights_.markers[e]];
    }
    positions_[i] = rigid.apply(rest_positions_[i] + offset);
    // cof(F) n = F e1 × F e2 for n = e1 × e2: the normal needs only F's tangent images.
    const auto& [e1, e2] = weights_.tangents[i];
    glm::dvec3 normal = glm::cross(e1 + first_three(along_e1), e2 + first_three(along_e2));
    const double length = glm::length(normal);
    normals_[i] = rigid.rotation * (length > 0.0 ? normal * (1.0 / length) : rest_normals_[i]);
  }
}

std::array<glm::dvec3, 2> ShellDeformer::tangent_images(size_t i) const {
  auto [e1, e2] = weights_.tangents[i];
  for (int j = weights_.offsets[i]; j < weights_.offsets[i + 1]; ++j) {
    const glm::dvec3& displacement = frame_.displacements[weights_.markers[j]];
    e1 += static_cast<double>(weights_.slopes[j].x) * displacement;
    e2 += static_cast<double>(weights_.slopes[j].y) * displacement;
  }
  return {e1, e2};
}

void ShellDeformer::texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                                   std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) {
  strains.resize(derivatives.size());
  axes.resize(derivatives.size());
  const glm::dmat3& rotation = frame_.rigid.rotation;
  for (size_t i = 0; i < derivatives.size() && i < positions_.size(); ++i) {
    // F on the tangent plane (the identity along the normal, which no tangent vector sees).
    const auto& [e1, e2] = weights_.tangents[i];
    const auto [f1, f2] = tangent_images(i);
    const glm::dmat3 local = glm::dmat3(1.0) + glm::outerProduct(f1 - e1, e1) + glm::outerProduct(f2 - e2, e2);
    gradient_texture_frame(rotation * local, rotation, rest_normals_[i], derivatives[i], options, strains[i], axes[i]);
  }
}

}  // namespace facewarp
