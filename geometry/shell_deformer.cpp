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
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"

namespace facewarp {
namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

Expected<ShellDeformer> make_shell_deformer(const Mesh& rest, std::span<const SurfacePoint> markers,
                                            std::span<const std::string> names, const std::vector<bool>& region,
                                            bool region_named, const ShellOptions& options) {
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
          if (++uses[(static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b)] == 3)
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
    std::vector<int> local(welded, -1);
    std::vector<int> piece_size(welded, 0);
    for (int v = 0; v < welded; ++v)
      if (used[v]) ++piece_size[find_root(parent, v)];
    int unknowns = 0;
    for (int v = 0; v < welded; ++v) {
      if (!used[v]) continue;
      int root = find_root(parent, v);
      if (piece_has_marker[root]) {
        local[v] = unknowns++;
      } else if (root == v) {
        if (region_named)
          throw DataError(fmt::format(
              "shell deformer: a piece of the region ({} vertices, around vertex {}) has no marker; add one or "
              "leave the piece out of the region",
              piece_size[root], weld.first_of[v]));
        report.markerless_pieces.push_back(piece_size[root]);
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
      glm::dvec3 p[3] = {rest.positions[weld.first_of[t[0]]], rest.positions[weld.first_of[t[1]]],
                         rest.positions[weld.first_of[t[2]]]};
      double twice_area = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
      for (int k = 0; k < 3; ++k) {
        int i = local[t[(k + 1) % 3]], j = local[t[(k + 2) % 3]];
        glm::dvec3 a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
        double w = 0.5 * glm::dot(a, b) / twice_area;  // ½ cot of the angle at corner k
        entries.emplace_back(i, j, -w);
        entries.emplace_back(j, i, -w);
        entries.emplace_back(i, i, w);
        entries.emplace_back(j, j, w);
        mass[local[t[k]]] += twice_area / 6.0;
      }
    }
    Eigen::SparseMatrix<double> laplacian(unknowns, unknowns);
    laplacian.setFromTriplets(entries.begin(), entries.end());
    Eigen::VectorXd inverse_mass = mass.cwiseInverse();
    Eigen::SparseMatrix<double> energy = laplacian * inverse_mass.asDiagonal() * laplacian;
    energy += (options.stretch / (h * h)) * laplacian;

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
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> cholesky(augmented);
    if (cholesky.info() != Eigen::Success)
      throw DataError("shell deformer: the shell's system is singular (is every region piece reached by a marker?)");
    Eigen::MatrixXd z = cholesky.solve(Eigen::MatrixXd(c.transpose()));
    Eigen::MatrixXd s = c * z;
    Eigen::LLT<Eigen::MatrixXd> schur(s);
    if (schur.info() != Eigen::Success || schur.rcond() < 1e-12)
      throw DataError(
          "shell deformer: the markers' constraints are dependent (several markers in one triangle, or on one "
          "vertex)");
    // W: unknowns × constraints.
    const Eigen::MatrixXd w = schur.solve(z.transpose()).transpose();

    // Per local vertex: area-weighted average of the weights' gradients over its triangles.
    std::vector<std::vector<std::pair<int, double>>> incident(unknowns);  // (triangle, area)
    std::vector<std::array<glm::dvec3, 3>> basis(triangles.size());       // ∇ of each corner's hat function
    for (size_t ti = 0; ti < triangles.size(); ++ti) {
      const auto& t = triangles[ti];
      if (local[t[0]] < 0) continue;
      glm::dvec3 p[3] = {rest.positions[weld.first_of[t[0]]], rest.positions[weld.first_of[t[1]]],
                         rest.positions[weld.first_of[t[2]]]};
      glm::dvec3 normal = glm::cross(p[1] - p[0], p[2] - p[0]);
      double twice_area = glm::length(normal);
      normal /= twice_area;
      for (int k = 0; k < 3; ++k) {
        basis[ti][k] = glm::cross(normal, p[(k + 2) % 3] - p[(k + 1) % 3]) / twice_area;
        incident[local[t[k]]].emplace_back(static_cast<int>(ti), 0.5 * twice_area);
      }
    }
    std::vector<char> keeps_all(unknowns, 0);
    for (int r = 0; r < constraints; ++r)
      for (int v : triangles[region_triangle[markers[active[r]].triangle]]) keeps_all[local[v]] = 1;

    struct Row {
      std::vector<int> markers;
      std::vector<double> weights;
      std::vector<glm::dvec3> gradients;
    };
    std::vector<Row> rows(unknowns);
    deformer.parallel_ = std::make_unique<ParallelFor>(options.threads);
    deformer.parallel_->run(unknowns, [&](size_t begin, size_t end) {
      std::vector<int> order;
      for (size_t v = begin; v < end; ++v) {
        order.resize(constraints);
        std::iota(order.begin(), order.end(), 0);
        int keep = constraints;
        if (!keeps_all[v] && options.weights_per_vertex > 0 && options.weights_per_vertex < constraints) {
          keep = options.weights_per_vertex;
          std::partial_sort(order.begin(), order.begin() + keep, order.end(), [&](int a, int b) {
            return std::abs(w(static_cast<Eigen::Index>(v), a)) > std::abs(w(static_cast<Eigen::Index>(v), b));
          });
          order.resize(keep);
        }
        Row& row = rows[v];
        double sum = 0.0;
        glm::dvec3 gradient_sum(0.0);
        double area = 0.0;
        for (auto [ti, a] : incident[v]) area += a;
        for (int r : order) {
          double weight = w(static_cast<Eigen::Index>(v), r);
          glm::dvec3 gradient(0.0);
          for (auto [ti, a] : incident[v])
            for (int k = 0; k < 3; ++k) gradient += (a / area) * w(local[triangles[ti][k]], r) * basis[ti][k];
          row.markers.push_back(active[r]);
          row.weights.push_back(weight);
          row.gradients.push_back(gradient);
          sum += weight;
          gradient_sum += gradient;
        }
        // A truncated row renormalised, its gradients those of the renormalised weights
        // (∇(w/S) = (∇w − (w/S) ∇S) / S), so that a uniform displacement stays a translation. Full rows
        // (among them the markers' own triangles, which keep the markers exact) sum to one as solved.
        if (keep < constraints)
          for (size_t j = 0; j < row.weights.size(); ++j) {
            row.weights[j] /= sum;
            row.gradients[j] = (row.gradients[j] - row.weights[j] * gradient_sum) / sum;
          }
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
    for (size_t f = 0; f < n; ++f) {
      if (weights.offsets[f + 1] == weights.offsets[f]) {
        ++report.rigid_vertices;
        continue;
      }
      const Row& row = rows[local[weld.welded_of[f]]];
      weights.markers.insert(weights.markers.end(), row.markers.begin(), row.markers.end());
      weights.weights.insert(weights.weights.end(), row.weights.begin(), row.weights.end());
      weights.gradients.insert(weights.gradients.end(), row.gradients.begin(), row.gradients.end());
      ++report.solved_vertices;
    }
    report.mean_weights_per_vertex =
        report.solved_vertices > 0 ? static_cast<double>(weights.offsets[n]) / report.solved_vertices : 0.0;

    deformer.rest_positions_ = rest.positions;
    deformer.rest_normals_ = vertex_normals(rest);
    deformer.positions_ = rest.positions;
    deformer.normals_ = deformer.rest_normals_;
    deformer.gradients_.assign(n, glm::dmat3(1.0));
    deformer.displacements_.assign(marker_count, glm::dvec3(0.0));
    report.precompute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return deformer;
  });
}

void ShellDeformer::deform(std::span<const glm::dvec3> markers) {
  if (markers.size() != rest_markers_.size())
    throw std::logic_error(
        fmt::format("ShellDeformer::deform: {} markers given, {} expected", markers.size(), rest_markers_.size()));
  rigid_ = best_rigid_transform(rest_markers_, markers);
  const glm::dmat3 inverse_rotation = glm::transpose(rigid_.rotation);
  for (size_t m = 0; m < markers.size(); ++m)
    displacements_[m] = inverse_rotation * (markers[m] - rigid_.translation) - rest_markers_[m];
  // The loop body captures only `this`, so that std::function keeps it without allocating.
  parallel_->run(positions_.size(), [this](size_t begin, size_t end) {
    const glm::dmat3& rotation = rigid_.rotation;
    for (size_t i = begin; i < end; ++i) {
      const int first = weights_.offsets[i], last = weights_.offsets[i + 1];
      if (first == last) {
        positions_[i] = rigid_.apply(rest_positions_[i]);
        normals_[i] = rotation * rest_normals_[i];
        gradients_[i] = rotation;
        continue;
      }
      glm::dvec3 d(0.0);
      glm::dmat3 f(1.0);
      for (int j = first; j < last; ++j) {
        const glm::dvec3& displacement = displacements_[weights_.markers[j]];
        const glm::dvec3& g = weights_.gradients[j];
        d += weights_.weights[j] * displacement;
        f[0] += g.x * displacement;  // F = I + Σ D gᵀ, column-major
        f[1] += g.y * displacement;
        f[2] += g.z * displacement;
      }
      positions_[i] = rigid_.apply(rest_positions_[i] + d);
      normals_[i] = rotation * deformed_normal(f, rest_normals_[i]);
      gradients_[i] = rotation * f;
    }
  });
}

void ShellDeformer::texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                                   std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) {
  strains.resize(derivatives.size());
  axes.resize(derivatives.size());
  for (size_t i = 0; i < derivatives.size() && i < gradients_.size(); ++i)
    gradient_texture_frame(gradients_[i], rigid_.rotation, rest_normals_[i], derivatives[i], options, strains[i],
                           axes[i]);
}

}  // namespace facewarp
