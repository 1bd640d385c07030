// Thin-shell deformer: the system is built on the region's triangles with UV seams welded (a seam must not
// cut the shell), the markers enter as linear constraints C d = D, and the constrained minimiser of
// dᵀ Q d is d = Z S⁻¹ D with Q̃ = Q + ρ CᵀC (the same minimiser on the constraint set, and definite once
// each piece holds a marker), Z = Q̃⁻¹ Cᵀ from one sparse Cholesky factorisation and S = C Z. The rows of
// W = Z S⁻¹ are the per-vertex weights, truncated and renormalised; their gradients come from the
// triangles' linear interpolation, averaged at the vertices by area.
#include "geometry/shell_deformer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include <dlfcn.h>

#include <fmt/format.h>
#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "geometry/cotangent_laplacian.h"
#include "geometry/disjoint_sets.h"
#include "geometry/mesh_setup.h"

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

// A threaded BLAS (OpenBLAS, when it provides the system's BLAS) runs single-threaded while this is in
// scope: under the solve's own blocks on every core, or beside other set-up work, its threads would
// oversubscribe the cores.
class SerialBlas {
 public:
  SerialBlas() {
    set_ = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    auto get = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    if (set_ && get) {
      threads_ = get();
      set_(1);
    } else {
      set_ = nullptr;
    }
  }
  ~SerialBlas() {
    if (set_) set_(threads_);
  }
  SerialBlas(const SerialBlas&) = delete;
  SerialBlas& operator=(const SerialBlas&) = delete;

 private:
  void (*set_)(int) = nullptr;
  int threads_ = 1;
};

// CHOLMOD's supernodal factor, its solve for many right-hand sides split over threads (each with its own
// CHOLMOD workspace, reused from one chunk of columns to the next; the factor is only read).
class SharedFactor : public Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> {
 public:
  // Q̃⁻¹ Bᵀ for a sparse B (a row per right-hand side), dense.
  Eigen::MatrixXd solve_columns(const Eigen::SparseMatrix<double>& transposed_rhs, int threads) const {
    const Eigen::SparseMatrix<double> rhs = transposed_rhs.transpose();
    const size_t n = static_cast<size_t>(rhs.rows());
    Eigen::MatrixXd x(rhs.rows(), rhs.cols());
    const int columns = static_cast<int>(rhs.cols());
    const int blocks = std::clamp(threads, 1, std::max(1, columns));
    constexpr int chunk = 16;  // columns per solve: enough for BLAS-3 blocks, a workspace that stays small
    std::vector<char> failed(static_cast<size_t>(blocks), 0);
    auto solve_block = [&](int block) {
      const int first = columns * block / blocks, last = columns * (block + 1) / blocks;
      if (first == last) return;
      cholmod_common common;
      cholmod_start(&common);
      std::vector<double> values(n * chunk, 0.0);
      cholmod_dense b{};
      b.nrow = b.d = n;
      b.x = values.data();
      b.xtype = CHOLMOD_REAL;
      b.dtype = CHOLMOD_DOUBLE;
      cholmod_dense *solved = nullptr, *y = nullptr, *e = nullptr;
      for (int begin = first; begin < last; begin += chunk) {
        const int count = std::min(chunk, last - begin);
        std::fill(values.begin(), values.end(), 0.0);
        for (int j = 0; j < count; ++j)
          for (Eigen::SparseMatrix<double>::InnerIterator it(rhs, begin + j); it; ++it)
            values[static_cast<size_t>(j) * n + static_cast<size_t>(it.row())] = it.value();
        b.ncol = static_cast<size_t>(count);
        b.nzmax = n * b.ncol;
        if (!cholmod_solve2(CHOLMOD_A, m_cholmodFactor, &b, nullptr, &solved, nullptr, &y, &e, &common)) {
          failed[static_cast<size_t>(block)] = 1;
          break;
        }
        std::memcpy(x.data() + static_cast<size_t>(begin) * n, solved->x, n * b.ncol * sizeof(double));
      }
      cholmod_free_dense(&solved, &common);
      cholmod_free_dense(&y, &common);
      cholmod_free_dense(&e, &common);
      cholmod_finish(&common);
    };
    std::optional<SerialBlas> serial;
    if (blocks > 1) serial.emplace();
    std::vector<std::thread> helpers;
    for (int block = 1; block < blocks; ++block) helpers.emplace_back(solve_block, block);
    solve_block(0);
    for (auto& helper : helpers) helper.join();
    if (std::count(failed.begin(), failed.end(), 1) > 0 || !x.allFinite())
      throw DataError("shell deformer: the shell's system could not be solved");
    return x;
  }
};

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

    // The energy: L (cotangent Laplacian, positive semi-definite), M (lumped mass).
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
    const Eigen::SparseMatrix<double> energy = bending_energy(laplacian, mass, options.stretch / (h * h));

    // Constraints: one row per active marker, its barycentric weights on its triangle's vertices.
    const int constraints = static_cast<int>(active.size());
    Eigen::SparseMatrix<double> c(constraints, unknowns);
    {
      std::vector<Eigen::Triplet<double>> rows;
      for (int r = 0; r < constraints; ++r) {
        const SurfacePoint& p = markers[active[r]];
        const auto& t = triangles[region_triangle[p.triangle]];
        for (int k = 0; k < 3; ++k) rows.emplace_back(r, local[t[k]], p.barycentric[k]);
      }
      c.setFromTriplets(rows.begin(), rows.end());
    }
    const double rho = energy.diagonal().mean();
    Eigen::SparseMatrix<double> augmented = energy + rho * Eigen::SparseMatrix<double>(c.transpose() * c);
    SharedFactor cholesky;
    cholesky.cholmod().nmethods = 1;  // AMD only: METIS (alone or as well) costs more than it saves here
    cholesky.cholmod().method[0].ordering = CHOLMOD_AMD;
    {
      // The supernodes are small: BLAS threads gain nothing here and contend with the pieces' set-up.
      const SerialBlas serial;
      cholesky.compute(augmented);
    }
    if (cholesky.info() != Eigen::Success)
      throw DataError("shell deformer: the shell's system is singular (is every region piece reached by a marker?)");
    deformer.parallel_ = std::make_unique<ParallelFor>(options.threads);
    const Eigen::MatrixXd z = cholesky.solve_columns(c, deformer.parallel_->threads());
    Eigen::MatrixXd s = c * z;
    Eigen::LLT<Eigen::MatrixXd> schur(s);
    if (schur.info() != Eigen::Success || schur.rcond() < 1e-12)
      throw DataError(
          "shell deformer: the markers' constraints are dependent (several markers in one triangle, or on one "
          "vertex)");
    // Wᵀ: constraints × unknowns, a vertex's weights contiguous.
    const Eigen::MatrixXd s_inverse = schur.solve(Eigen::MatrixXd::Identity(constraints, constraints));
    Eigen::MatrixXd wt(constraints, unknowns);
    deformer.parallel_->run(unknowns, [&](size_t begin, size_t end) {
      const auto first = static_cast<Eigen::Index>(begin), count = static_cast<Eigen::Index>(end - begin);
      wt.middleCols(first, count).noalias() = s_inverse * z.middleRows(first, count).transpose();
    });

    // Per local vertex, its weights' gradient as a combination of the weights at its 1-ring (the
    // area-weighted average over its triangles of their linear interpolation), taken along the vertex's
    // rest tangent frame: slope_r(v) = Σ_u c_u wt(r, u).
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

    struct Row {
      std::vector<int> markers;
      std::vector<double> weights;
      std::vector<glm::vec2> slopes;
    };
    std::vector<Row> rows(unknowns);
    deformer.parallel_->run(unknowns, [&](size_t begin, size_t end) {
      std::vector<int> order;
      std::vector<glm::dvec2> slopes;
      for (size_t v = begin; v < end; ++v) {
        const double* weight_of = wt.col(static_cast<Eigen::Index>(v)).data();
        order.resize(constraints);
        std::iota(order.begin(), order.end(), 0);
        int keep = constraints;
        if (!keeps_all[v] && options.weights_per_vertex > 0 && options.weights_per_vertex < constraints) {
          keep = options.weights_per_vertex;
          std::partial_sort(order.begin(), order.begin() + keep, order.end(),
                            [&](int a, int b) { return std::abs(weight_of[a]) > std::abs(weight_of[b]); });
          order.resize(keep);
        }
        Row& row = rows[v];
        slopes.clear();
        double sum = 0.0;
        glm::dvec2 slope_sum(0.0);
        for (int r : order) {
          glm::dvec2 slope(0.0);
          for (const auto& [u, coefficient] : slope_of[v]) slope += coefficient * wt(r, u);
          row.markers.push_back(active[r]);
          row.weights.push_back(weight_of[r]);
          slopes.push_back(slope);
          sum += weight_of[r];
          slope_sum += slope;
        }
        // A truncated row renormalised, its slopes those of the renormalised weights
        // (∇(w/S) = (∇w − (w/S) ∇S) / S), so that a uniform displacement stays a translation. Full rows
        // (among them the markers' own triangles, which keep the markers exact) sum to one as solved.
        if (keep < constraints)
          for (size_t j = 0; j < row.weights.size(); ++j) {
            row.weights[j] /= sum;
            slopes[j] = (slopes[j] - row.weights[j] * slope_sum) / sum;
          }
        for (const glm::dvec2& slope : slopes) row.slopes.emplace_back(slope);
      }
    });

    // Per file vertex (seam copies share their welded vertex's row).
    ShellWeights& weights = deformer.weights_;
    weights.offsets.assign(n + 1, 0);
    for (size_t f = 0; f < n; ++f) {
      int l = local[weld.welded_of[f]];
      if (l >= 0 && !in_region(static_cast<int>(f))) l = -1;
      weights.offsets[f + 1] = weights.offsets[f] + (l >= 0 ? static_cast<int>(rows[l].markers.size()) : 0);
    }
    weights.markers.reserve(weights.offsets[n]);
    deformer.full_row_.assign(n, 0);
    for (size_t f = 0; f < n; ++f) {
      if (weights.offsets[f + 1] == weights.offsets[f]) {
        ++report.rigid_vertices;
        continue;
      }
      const Row& row = rows[local[weld.welded_of[f]]];
      deformer.full_row_[f] = static_cast<int>(row.markers.size()) == constraints;
      weights.markers.insert(weights.markers.end(), row.markers.begin(), row.markers.end());
      weights.weights.insert(weights.weights.end(), row.weights.begin(), row.weights.end());
      weights.slopes.insert(weights.slopes.end(), row.slopes.begin(), row.slopes.end());
      ++report.solved_vertices;
    }
    report.mean_weights_per_vertex =
        report.solved_vertices > 0 ? static_cast<double>(weights.offsets[n]) / report.solved_vertices : 0.0;

    deformer.packed_.reserve(weights.weights.size());
    for (size_t j = 0; j < weights.weights.size(); ++j)
      deformer.packed_.push_back(
          {static_cast<float>(weights.weights[j]), weights.slopes[j].x, weights.slopes[j].y, 0.0f});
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

void shell_frame(std::span<const glm::dvec3> rest_markers, std::span<const glm::dvec3> markers, ShellFrame& frame) {
  if (markers.size() != rest_markers.size())
    throw std::logic_error(
        fmt::format("shell deformer: {} markers given, {} expected", markers.size(), rest_markers.size()));
  frame.rigid = best_rigid_transform(rest_markers, markers);
  frame.displacements.resize(markers.size());
  const glm::dmat3 inverse_rotation = glm::transpose(frame.rigid.rotation);
  for (size_t m = 0; m < markers.size(); ++m)
    frame.displacements[m] = inverse_rotation * (markers[m] - frame.rigid.translation) - rest_markers[m];
}

void ShellDeformer::deform(std::span<const glm::dvec3> markers) {
  shell_frame(rest_markers_, markers, frame_);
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
      const Float8 displacements = __builtin_shufflevector(load_lanes(lane_displacements_[weights_.markers[j]]),
                                                           load_lanes(lane_displacements_[weights_.markers[j + 1]]),
                                                           0, 1, 2, 3, 4, 5, 6, 7);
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
