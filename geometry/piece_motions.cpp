#include "geometry/piece_motions.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/Sparse>
#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "geometry/bvh.h"
#include "geometry/cotangent_laplacian.h"
#include "geometry/mesh_setup.h"
#include "geometry/parallel.h"
#include "geometry/sparse_cholesky.h"

namespace facewarp {
namespace {

constexpr int max_anchors = 16;  // border weights kept per vertex (the largest, renormalised)

// Distance from a point to the nearest of a set: the surface of some pieces, or a few points.
class NearestSet {
 public:
  NearestSet(const Mesh& rest, const std::vector<char>& vertices, std::vector<glm::dvec3> points) : points_(points) {
    surface_.positions = rest.positions;
    for (const auto& t : rest.triangles)
      if (vertices[t[0]] && vertices[t[1]] && vertices[t[2]]) surface_.triangles.push_back(t);
    if (!surface_.triangles.empty()) bvh_ = std::make_unique<TriangleBvh>(surface_);
  }
  bool empty() const { return !bvh_ && points_.empty(); }
  double distance(const glm::dvec3& p) const {
    if (bvh_) return bvh_->closest_point(p).distance;
    double best = INFINITY;
    for (const auto& q : points_) best = std::min(best, glm::distance(p, q));
    return best;
  }

 private:
  Mesh surface_;
  std::unique_ptr<TriangleBvh> bvh_;
  std::vector<glm::dvec3> points_;
};

}  // namespace

Expected<PieceMotions> make_piece_motions(const Mesh& rest, std::span<const glm::dvec3> rest_markers,
                                          std::vector<MarkerSetMotion> motions, std::span<const MeshPieceMotion> pieces,
                                          const std::vector<bool>& follows_deformer) {
  return catch_data_errors([&] {
    const auto start = std::chrono::steady_clock::now();
    const int n = static_cast<int>(rest.positions.size());
    const int marker_count = static_cast<int>(rest_markers.size());
    if (motions.empty()) motions.push_back({"head", {}});
    if (motions[0].markers.empty()) {
      motions[0].markers.resize(marker_count);
      std::iota(motions[0].markers.begin(), motions[0].markers.end(), 0);
    }
    for (const auto& motion : motions) {
      if (motion.markers.size() < 3)
        throw DataError(fmt::format("motion '{}': {} markers given, a rigid motion needs at least 3", motion.name,
                                    motion.markers.size()));
      for (int m : motion.markers)
        if (m < 0 || m >= marker_count)
          throw DataError(
              fmt::format("motion '{}': marker {} is not one of the {} markers", motion.name, m, marker_count));
    }
    if (!follows_deformer.empty() && static_cast<int>(follows_deformer.size()) != n)
      throw DataError(fmt::format("pieces: {} region entries for {} vertices", follows_deformer.size(), n));
    const int motion_count = static_cast<int>(motions.size());

    std::vector<int> owner(n, -1);
    for (size_t p = 0; p < pieces.size(); ++p) {
      const auto& piece = pieces[p];
      const PieceMotion& m = piece.motion;
      if (m.motion < 0 || m.motion >= motion_count || m.other < 0 || m.other >= motion_count)
        throw DataError(fmt::format("piece '{}': its motion is not one of the {} motions", piece.name, motion_count));
      if (m.kind == PieceMotion::Kind::blend && m.motion == m.other)
        throw DataError(fmt::format("piece '{}': a blend needs two different motions", piece.name));
      if (!(m.transition > 0.0 && m.transition <= 1.0))
        throw DataError(fmt::format("piece '{}': transition must be in (0, 1], not {}", piece.name, m.transition));
      if (!(m.falloff > 0.0 && std::isfinite(m.falloff)))
        throw DataError(fmt::format("piece '{}': falloff must be positive, not {}", piece.name, m.falloff));
      if (piece.vertices.empty()) throw DataError(fmt::format("piece '{}' has no vertices", piece.name));
      for (int v : piece.vertices) {
        if (v < 0 || v >= n)
          throw DataError(fmt::format("piece '{}': vertex {} is not one of the mesh's {} vertices", piece.name, v, n));
        owner[v] = static_cast<int>(p);
      }
    }
    auto deformer_places = [&](int v) { return owner[v] < 0 && (follows_deformer.empty() || follows_deformer[v]); };

    PieceMotions result;
    result.motions_ = motions;
    result.rest_markers_.assign(rest_markers.begin(), rest_markers.end());
    result.rest_positions_ = rest.positions;
    result.rest_normals_ = vertex_normals(rest);
    result.row_of_.assign(n, -1);

    // What moves rigidly with each motion, for the blends' distances: the pieces rigid with it (and, for the
    // head, whatever is neither a piece nor the deformer's), or, where nothing is, its markers.
    std::vector<std::unique_ptr<NearestSet>> near(motion_count);
    auto nearest = [&](int m) -> const NearestSet& {
      if (!near[m]) {
        std::vector<char> with(n, 0);
        for (int v = 0; v < n; ++v) {
          if (owner[v] >= 0) {
            const PieceMotion& pm = pieces[owner[v]].motion;
            with[v] = pm.kind == PieceMotion::Kind::rigid && pm.motion == m;
          } else {
            with[v] = m == 0 && !follows_deformer.empty() && !follows_deformer[v];
          }
        }
        std::vector<glm::dvec3> points;
        for (int k : motions[m].markers) points.push_back(rest_markers[k]);
        near[m] = std::make_unique<NearestSet>(rest, with, points);
      }
      return *near[m];
    };
    // The share of `a` at a rest point, blending towards `b`.
    auto blend_share = [&](const PieceMotion& pm, const glm::dvec3& x) {
      if (pm.motion == pm.other) return 1.0;
      double da = nearest(pm.motion).distance(x), db = nearest(pm.other).distance(x);
      double sum = da + db;
      if (!(sum > 0.0)) return 0.5;
      return glm::smoothstep(-pm.transition, pm.transition, (db - da) / sum);
    };
    auto far_row = [&](int v, const PieceMotion& pm) {
      double w = blend_share(pm, rest.positions[v]);
      PieceVertex row;
      row.vertex = v;
      row.motion[0] = pm.motion;
      row.motion[1] = pm.other;
      row.y[0] = w * rest.positions[v];
      row.s[0] = w;
      row.y[1] = (1.0 - w) * rest.positions[v];
      row.s[1] = 1.0 - w;
      return row;
    };

    const WeldMap weld = weld_coincident_vertices(rest);
    std::vector<int> slot_of(n, -1);
    auto add_anchor = [&](int vertex, double weight) {
      if (slot_of[vertex] < 0) {
        slot_of[vertex] = static_cast<int>(result.slots_.size());
        result.slots_.push_back(vertex);
      }
      result.anchor_slots_.push_back(slot_of[vertex]);
      result.anchor_weights_.push_back(weight);
    };
    std::vector<std::vector<PieceVertex>> piece_rows(pieces.size());
    for (size_t p = 0; p < pieces.size(); ++p) {
      const MeshPieceMotion& piece = pieces[p];
      const PieceMotion& pm = piece.motion;
      std::vector<PieceVertex>& rows = piece_rows[p];
      std::string motion_name = pm.motion == pm.other ? motions[pm.motion].name
                                                      : fmt::format("a blend of {} and {} by distance",
                                                                    motions[pm.motion].name, motions[pm.other].name);
      if (pm.kind != PieceMotion::Kind::deformer) {
        PieceMotion as_blend = pm;
        if (pm.kind == PieceMotion::Kind::rigid) as_blend.other = pm.motion;
        if (as_blend.motion != as_blend.other && (nearest(pm.motion).empty() || nearest(pm.other).empty()))
          throw DataError(fmt::format("piece '{}': nothing moves with {} or {} to blend by", piece.name,
                                      motions[pm.motion].name, motions[pm.other].name));
        for (int v : piece.vertices)
          if (owner[v] == static_cast<int>(p)) rows.push_back(far_row(v, as_blend));
        result.report_.pieces.push_back(
            {piece.name, static_cast<int>(piece.vertices.size()),
             pm.kind == PieceMotion::Kind::rigid ? "rigid with " + motions[pm.motion].name : motion_name});
        continue;
      }

      // Follows the deformer: welded vertices of the piece are unknowns, those the deformer places next to
      // them (or at the same place) are the border.
      const int welded = weld.welded_count();
      std::vector<int> anchor_of(welded, -1);  // a file vertex the deformer places, per welded vertex
      std::vector<char> in_piece(welded, 0);
      for (int v = 0; v < n; ++v) {
        int w = weld.welded_of[v];
        if (deformer_places(v) && anchor_of[w] < 0) anchor_of[w] = v;
        if (owner[v] == static_cast<int>(p)) in_piece[w] = 1;
      }
      std::vector<int> local(welded, -1), unknown_welded, border_welded;
      std::vector<std::array<int, 3>> triangles;
      const double diagonal = rest.bounding_diagonal();
      for (const auto& t : rest.triangles) {
        std::array<int, 3> w = {weld.welded_of[t[0]], weld.welded_of[t[1]], weld.welded_of[t[2]]};
        bool touches = false, inside = true;
        for (int k = 0; k < 3; ++k) {
          bool unknown = in_piece[w[k]] && anchor_of[w[k]] < 0;
          touches |= unknown;
          inside &= unknown || anchor_of[w[k]] >= 0;
        }
        if (!touches || !inside || w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
        const glm::dvec3 &a = rest.positions[t[0]], &b = rest.positions[t[1]], &c = rest.positions[t[2]];
        if (glm::length(glm::cross(b - a, c - a)) <= 1e-14 * diagonal * diagonal) continue;
        triangles.push_back(t);
      }
      // Local numbering: unknowns first, then the border.
      for (const auto& t : triangles)
        for (int v : t) {
          int w = weld.welded_of[v];
          if (local[w] >= 0) continue;
          if (anchor_of[w] < 0) {
            local[w] = -2;  // numbered below
          } else {
            local[w] = -3;
          }
        }
      for (int w = 0; w < welded; ++w)
        if (local[w] == -2) {
          local[w] = static_cast<int>(unknown_welded.size());
          unknown_welded.push_back(w);
        }
      const int unknowns = static_cast<int>(unknown_welded.size());
      for (int w = 0; w < welded; ++w)
        if (local[w] == -3) {
          local[w] = unknowns + static_cast<int>(border_welded.size());
          border_welded.push_back(w);
        }
      const int border = static_cast<int>(border_welded.size());
      int coincident = 0;
      for (int v : piece.vertices)
        if (owner[v] == static_cast<int>(p) && anchor_of[weld.welded_of[v]] >= 0) ++coincident;
      if (border == 0 && coincident == 0)
        throw DataError(fmt::format(
            "piece '{}' follows the deformer but touches nothing the deformer moves; give it a rigid motion or "
            "join it to the region",
            piece.name));

      Eigen::MatrixXd solution;  // per unknown: border weights, then per far motion (y.xyz, s)
      if (unknowns > 0) {
        const int size = unknowns + border;
        std::vector<Eigen::Triplet<double>> entries;
        Eigen::VectorXd mass = Eigen::VectorXd::Zero(size);
        glm::dvec3 lo(INFINITY), hi(-INFINITY);
        for (int v : piece.vertices) {
          lo = glm::min(lo, rest.positions[v]);
          hi = glm::max(hi, rest.positions[v]);
        }
        for (const auto& t : triangles)
          add_cotangent_triangle(
              {rest.positions[t[0]], rest.positions[t[1]], rest.positions[t[2]]},
              {local[weld.welded_of[t[0]]], local[weld.welded_of[t[1]]], local[weld.welded_of[t[2]]]}, entries, mass);
        Eigen::SparseMatrix<double> laplacian(size, size);
        laplacian.setFromTriplets(entries.begin(), entries.end());
        const Eigen::SparseMatrix<double> bending = bending_energy(laplacian, mass);
        const double reach = pm.falloff * glm::distance(lo, hi);
        const double pull = 1.0 / (reach * reach * reach * reach);
        Eigen::SparseMatrix<double> system = bending.topLeftCorner(unknowns, unknowns);
        Eigen::VectorXd pulled = pull * mass.head(unknowns);
        system += Eigen::SparseMatrix<double>(pulled.asDiagonal());
        Eigen::MatrixXd rhs(unknowns, border + 8);
        rhs.leftCols(border) = -Eigen::MatrixXd(bending.topRightCorner(unknowns, border));
        for (int i = 0; i < unknowns; ++i) {
          const glm::dvec3& x = rest.positions[weld.first_of[unknown_welded[i]]];
          double w = blend_share(pm, x);
          for (int m = 0; m < 2; ++m) {
            double share = m == 0 ? w : 1.0 - w;
            for (int k = 0; k < 3; ++k) rhs(i, border + 4 * m + k) = pulled[i] * share * x[k];
            rhs(i, border + 4 * m + 3) = pulled[i] * share;
          }
        }
        SparseCholesky solver;
        solver.compute(system);
        if (solver.info() != Eigen::Success || !solver.solve_in_place(rhs))
          throw DataError(fmt::format("piece '{}': its interpolation could not be solved", piece.name));
        solution = std::move(rhs);
      }
      for (int v : piece.vertices) {
        if (owner[v] != static_cast<int>(p)) continue;
        const int w = weld.welded_of[v];
        PieceVertex row;
        row.vertex = v;
        row.motion[0] = pm.motion;
        row.motion[1] = pm.other;
        if (anchor_of[w] >= 0) {  // at the same place as a vertex the deformer moves: moves with it
          row.first_anchor = static_cast<int>(result.anchor_slots_.size());
          row.anchor_count = 1;
          add_anchor(anchor_of[w], 1.0);
          rows.push_back(row);
          continue;
        }
        if (local[w] < 0) {  // on no triangle of the system: the far side's motion
          rows.push_back(far_row(v, pm));
          continue;
        }
        const int i = local[w];
        for (int m = 0; m < 2; ++m) {
          row.y[m] = {solution(i, border + 4 * m), solution(i, border + 4 * m + 1), solution(i, border + 4 * m + 2)};
          row.s[m] = solution(i, border + 4 * m + 3);
        }
        std::vector<int> order(border);
        std::iota(order.begin(), order.end(), 0);
        const int keep = std::min(border, max_anchors);
        std::partial_sort(order.begin(), order.begin() + keep, order.end(),
                          [&](int a, int b) { return std::abs(solution(i, a)) > std::abs(solution(i, b)); });
        // The kept weights must sum to what the dropped ones made up with them (a constant displacement moves
        // the vertex by as much); the difference is spread in proportion to their size, which stays bounded
        // where the weights change sign.
        double kept = 0.0, size = 0.0;
        for (int k = 0; k < keep; ++k) {
          kept += solution(i, order[k]);
          size += std::abs(solution(i, order[k]));
        }
        const double target = 1.0 - row.s[0] - row.s[1];
        auto renormalised = [&](int k) {
          double h = solution(i, order[k]);
          return size > 0.0 ? h + (target - kept) * std::abs(h) / size : 0.0;
        };
        row.first_anchor = static_cast<int>(result.anchor_slots_.size());
        for (int k = 0; k < keep; ++k) {
          double weight = renormalised(k);
          if (weight == 0.0) continue;
          add_anchor(anchor_of[border_welded[order[k]]], weight);
          ++row.anchor_count;
        }
        rows.push_back(row);
      }
      std::vector<int> touched;  // the border vertices this piece's rows read
      for (const PieceVertex& row : rows)
        for (int k = 0; k < row.anchor_count; ++k) touched.push_back(result.anchor_slots_[row.first_anchor + k]);
      std::sort(touched.begin(), touched.end());
      touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
      result.report_.pieces.push_back(
          {piece.name, static_cast<int>(piece.vertices.size()),
           fmt::format("follows the deformer from {} border vertices, its far side {}{}", touched.size(),
                       pm.motion == pm.other ? "rigid with " : "", motion_name)});
    }
    for (size_t p = 0; p < pieces.size(); ++p)
      for (PieceVertex row : piece_rows[p]) {
        row.rigid = row.anchor_count == 0 && row.s[0] == 1.0 && row.s[1] == 0.0 &&
                    row.y[0] == rest.positions[row.vertex];
        result.row_of_[row.vertex] = static_cast<int>(result.rows_.size());
        result.rows_.push_back(row);
      }
    result.lane_weights_.assign(result.anchor_weights_.begin(), result.anchor_weights_.end());
    result.rest_set_.resize(marker_count);
    result.moved_set_.resize(marker_count);
    result.report_.setup_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return result;
  });
}

void PieceMotions::motion_frame(std::span<const glm::dvec3> markers, PieceFrame& frame) const {
  frame.motions.resize(motions_.size());
  auto fit = [&](const MarkerSetMotion& motion) {
    return best_rigid_transform(rest_markers_, markers, motion.markers, rest_set_, moved_set_);
  };
  frame.head = fit(motions_[0]);
  const glm::dmat3 back = glm::transpose(frame.head.rotation);
  frame.motions[0] = RigidTransform{};
  frame.turns.resize(motions_.size());
  frame.world.resize(motions_.size());
  frame.turns[0] = frame.head.rotation;
  frame.world[0] = frame.head;
  for (size_t m = 1; m < motions_.size(); ++m) {
    const RigidTransform world = fit(motions_[m]);
    frame.motions[m].rotation = back * world.rotation;
    frame.motions[m].translation = back * (world.translation - frame.head.translation);
    frame.turns[m] = world.rotation;
    frame.world[m] = world;
  }
}

glm::dmat3 PieceMotions::vertex_rotation(const PieceFrame& frame, const PieceVertex& row) const {
  glm::dmat3 map = (1.0 - row.s[0] - row.s[1]) * frame.head.rotation;
  for (int m = 0; m < 2; ++m) map += row.s[m] * frame.turns[row.motion[m]];
  return map;
}

void PieceMotions::apply(PieceFrame& frame, std::vector<glm::dvec3>& positions, std::vector<glm::dvec3>& normals,
                         ParallelFor* pool) const {
  const glm::dmat3 back = glm::transpose(frame.head.rotation);
  frame.displacements.resize(slots_.size());
  frame.lane_displacements.resize(slots_.size());
  for (size_t k = 0; k < slots_.size(); ++k) {
    const int a = slots_[k];
    frame.displacements[k] = back * (positions[a] - frame.head.translation) - rest_positions_[a];
    frame.lane_displacements[k] = to_lanes(frame.displacements[k]);
  }
  // The anchors are the deformer's vertices, never rows: the rows are independent.
  auto body = [&](size_t begin, size_t end) { place_rows(frame, begin, end, positions, normals); };
  if (pool)
    pool->run(rows_.size(), body);
  else
    body(0, rows_.size());
}

// Built for the instruction sets with fused multiply-add as well, chosen when the program starts.
__attribute__((target_clones("arch=x86-64-v3", "default"))) void PieceMotions::place_rows(
    const PieceFrame& frame, size_t begin, size_t end, std::vector<glm::dvec3>& positions,
    std::vector<glm::dvec3>& normals) const {
  for (size_t r = begin; r < end; ++r) {
    const PieceVertex& row = rows_[r];
    const glm::dvec3& rest_normal = rest_normals_[row.vertex];
    if (row.rigid) {  // the same as below, with one motion and no anchors: its world motion, a unit normal
      positions[row.vertex] = frame.world[row.motion[0]].apply(rest_positions_[row.vertex]);
      normals[row.vertex] = frame.turns[row.motion[0]] * rest_normal;
      continue;
    }
    // A vertex on the border (one anchor: where the piece meets the region) follows it in double precision,
    // so that the seam stays closed; inside, the anchors' sum is in single precision.
    glm::dvec3 q = rest_positions_[row.vertex];
    if (row.anchor_count == 1) {
      q += anchor_weights_[row.first_anchor] * frame.displacements[anchor_slots_[row.first_anchor]];
    } else {
      Float4 anchored = {};
      for (int k = row.first_anchor; k < row.first_anchor + row.anchor_count; ++k)
        anchored += lane_weights_[k] * load_lanes(frame.lane_displacements[anchor_slots_[k]]);
      q += first_three(anchored);
    }
    for (int m = 0; m < 2; ++m) {
      if (row.s[m] == 0.0 && row.y[m] == glm::dvec3(0.0)) continue;
      const RigidTransform& motion = frame.motions[row.motion[m]];
      q += (motion.rotation - glm::dmat3(1.0)) * row.y[m] + row.s[m] * motion.translation;
    }
    positions[row.vertex] = frame.head.apply(q);
    // The rest normal turned by the rows' shares of the motions' rotations (vertex_rotation, one product each).
    const double rest_share = 1.0 - row.s[0] - row.s[1];
    glm::dvec3 n = rest_share == 0.0 ? glm::dvec3(0.0) : rest_share * (frame.head.rotation * rest_normal);
    for (int m = 0; m < 2; ++m)
      if (row.s[m] != 0.0) n += row.s[m] * (frame.turns[row.motion[m]] * rest_normal);
    const double length = glm::length(n);
    normals[row.vertex] = length > 0.0 ? n * (1.0 / length) : frame.head.rotation * rest_normal;
  }
}

}  // namespace facewarp
