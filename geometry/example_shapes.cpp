#include "geometry/example_shapes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <immintrin.h>
#include <limits>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "geometry/parallel.h"

namespace facewarp {
namespace {

constexpr size_t kBlock = 8;  // vertices side by side in the stored residuals and the affine pieces' rest

// Where a block's value for example j, row r (0–5) and lane sits: per block and example three 32-byte
// words, rows 0|1, 2|3 and 4|5, each lane's two 16-bit values side by side.
size_t quantised_index(size_t block, size_t j, size_t r, size_t lane, size_t n) {
  return ((block * n + j) * 3 + r / 2) * 16 + 2 * lane + r % 2;
}

// An affine piece's map, its 21 numbers (A row-major, t, B row-major), at a vertex's rest x − c and n
// (`rest`, six numbers): A (x − c) + t and B n.
void affine_at(const double* m, const double* rest, glm::dvec3& position, glm::dvec3& normal) {
  for (int r = 0; r < 3; ++r) {
    position[r] = m[3 * r] * rest[0] + m[3 * r + 1] * rest[1] + m[3 * r + 2] * rest[2] + m[9 + r];
    normal[r] = m[12 + 3 * r] * rest[3] + m[13 + 3 * r] * rest[4] + m[14 + 3 * r] * rest[5];
  }
}

bool finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

double gate_of(double explained, const std::array<double, 2>& gate) {
  if (gate[1] <= gate[0]) return explained >= gate[1] ? 1.0 : 0.0;
  return glm::smoothstep(gate[0], gate[1], explained);
}

// Leave-one-example-out for one λ: per example, the others' coefficients for its markers, how much they
// explain, and the mean error of the correction g Σ c_k r_k against its own residual, in positions and in
// normals, tabulated for g = 0, 0.1, …, 1 (at g = 0: the deformer alone) over a sample of the vertices,
// apart for the two groups (outside, inside).
struct LeftOut {
  static constexpr int steps = 10;
  using Table = std::array<double, steps + 1>;
  double explained = 0.0;
  std::array<Table, 2> position{}, normal{};  // per group
  std::array<double, 2> samples{};            // per group
  static double at(const Table& table, double g) {
    const double x = std::clamp(g, 0.0, 1.0) * steps;
    const int i = std::min(static_cast<int>(x), steps - 1);
    return table[i] + (x - i) * (table[i + 1] - table[i]);
  }
  // Relative to the deformer alone, positions and normals alike: 1 is no change.
  double position_ratio(int group, double g) const {
    return position[group][0] > 0.0 ? at(position[group], g) / position[group][0] : 1.0;
  }
  double normal_ratio(int group, double g) const {
    return normal[group][0] > 0.0 ? at(normal[group], g) / normal[group][0] : 1.0;
  }
  // Over both groups, each with its gate.
  double position_at(double g, double inside) const { return both(position, g, inside); }
  double normal_at(double g, double inside) const { return both(normal, g, inside); }

 private:
  double both(const std::array<Table, 2>& table, double g, double inside) const {
    const double all = samples[0] + samples[1];
    return all > 0.0 ? (samples[0] * at(table[0], g) + samples[1] * at(table[1], inside)) / all : 0.0;
  }
};

// `residuals`: per sampled vertex six rows (position xyz, normal xyz), one column per example;
// `inside`: per sampled vertex, its group.
std::vector<LeftOut> leave_one_out(const Eigen::MatrixXd& ata, const Eigen::MatrixXd& residuals,
                                   const std::vector<char>& inside, double lambda) {
  const int n = static_cast<int>(ata.rows());
  const Eigen::Index samples = residuals.rows() / 6;
  std::vector<LeftOut> out(n);
  for (int j = 0; j < n; ++j) {
    std::vector<int> others;
    for (int k = 0; k < n; ++k)
      if (k != j) others.push_back(k);
    const int m = static_cast<int>(others.size());
    Eigen::MatrixXd system(m, m);
    Eigen::VectorXd rhs(m);
    for (int a = 0; a < m; ++a) {
      rhs(a) = ata(others[a], j);
      for (int b = 0; b < m; ++b) system(a, b) = ata(others[a], others[b]);
      system(a, a) += lambda;
    }
    const Eigen::VectorXd c = system.ldlt().solve(rhs);
    const double dd = ata(j, j);
    const double unexplained = dd - 2.0 * c.dot(rhs) + c.dot((system - lambda * Eigen::MatrixXd::Identity(m, m)) * c);
    out[j].explained = dd > 0.0 ? 1.0 - std::max(0.0, unexplained) / dd : 0.0;
    Eigen::VectorXd full = Eigen::VectorXd::Zero(n);
    for (int a = 0; a < m; ++a) full(others[a]) = c(a);
    const Eigen::VectorXd correction = residuals * full;
    for (Eigen::Index i = 0; i < samples; ++i) out[j].samples[inside[i]] += 1.0;
    for (int step = 0; step <= LeftOut::steps; ++step) {
      const double g = static_cast<double>(step) / LeftOut::steps;
      std::array<double, 2> position{}, normal{};
      for (Eigen::Index i = 0; i < samples; ++i) {
        const auto own = residuals.col(j).segment(6 * i, 6);
        const auto made = correction.segment(6 * i, 6);
        position[inside[i]] += (own.head(3) - g * made.head(3)).norm();
        normal[inside[i]] += (own.tail(3) - g * made.tail(3)).norm();
      }
      for (int group = 0; group < 2; ++group) {
        const double count = std::max(out[j].samples[group], 1.0);
        out[j].position[group][step] = position[group] / count;
        out[j].normal[group][step] = normal[group] / count;
      }
    }
  }
  return out;
}

// Fits, per example, residual = A (x − c) + t and normal residual = B n over the piece (x, n its rest
// positions and normals, c their centroid, residuals turned into the example's head frame); appends the
// 21 numbers per example and the piece's rest x − c, n per vertex if every vertex is within `tolerance`
// in positions and 1e-3 in normals, in every example.
bool fit_affine_piece(const std::vector<int>& piece, std::span<const glm::dvec3> positions,
                      std::span<const glm::dvec3> normals, const std::vector<ExampleShape>& examples,
                      const std::vector<glm::dmat3>& turn, double tolerance, std::vector<double>& maps,
                      std::vector<double>& rest) {
  const Eigen::Index count = static_cast<Eigen::Index>(piece.size());
  glm::dvec3 centre(0.0);
  for (int v : piece) centre += positions[v];
  centre /= static_cast<double>(count);
  Eigen::MatrixXd x(count, 4), m(count, 3);
  for (Eigen::Index i = 0; i < count; ++i) {
    const glm::dvec3 p = positions[piece[i]] - centre, q = normals[piece[i]];
    x.row(i) << p.x, p.y, p.z, 1.0;
    m.row(i) << q.x, q.y, q.z;
  }
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> fit_x(x), fit_m(m);
  const size_t first = maps.size();
  Eigen::MatrixXd p(count, 3), q(count, 3);
  for (size_t j = 0; j < examples.size(); ++j) {
    for (Eigen::Index i = 0; i < count; ++i) {
      const glm::dvec3 a = turn[j] * examples[j].position_residual[piece[i]];
      const glm::dvec3 b = turn[j] * examples[j].normal_residual[piece[i]];
      p.row(i) << a.x, a.y, a.z;
      q.row(i) << b.x, b.y, b.z;
    }
    const Eigen::MatrixXd at = fit_x.solve(p), b = fit_m.solve(q);  // 4 × 3, 3 × 3
    if ((x * at - p).rowwise().norm().maxCoeff() > tolerance || (m * b - q).rowwise().norm().maxCoeff() > 1e-3) {
      maps.resize(first);
      return false;
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) maps.push_back(at(c, r));
    for (int r = 0; r < 3; ++r) maps.push_back(at(3, r));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) maps.push_back(b(c, r));
  }
  for (int v : piece) {
    const glm::dvec3 a = positions[v] - centre, n = normals[v];
    rest.insert(rest.end(), {a.x, a.y, a.z, n.x, n.y, n.z});
  }
  return true;
}

}  // namespace

Expected<ExampleShapes> make_example_shapes(std::span<const glm::dvec3> rest_markers, std::vector<int> head_markers,
                                            std::vector<ExampleShape> examples, const ExampleShapeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (examples.empty()) return Error{"no example shapes"};
  const size_t marker_count = rest_markers.size();
  for (int m : head_markers)
    if (m < 0 || m >= static_cast<int>(marker_count)) return Error{fmt::format("head marker {} out of range", m)};
  const size_t vertex_count = examples[0].position_residual.size();
  for (size_t j = 0; j < examples.size(); ++j) {
    const ExampleShape& e = examples[j];
    for (size_t k = 0; k < j; ++k)
      if (examples[k].name == e.name) return Error{fmt::format("two example shapes are named '{}'", e.name)};
    if (e.markers.size() != marker_count)
      return Error{fmt::format("example '{}': {} markers, the scene has {}", e.name, e.markers.size(), marker_count)};
    if (e.position_residual.size() != vertex_count || e.normal_residual.size() != vertex_count)
      return Error{fmt::format("example '{}': {} vertices, the first example has {}", e.name,
                               e.position_residual.size(), vertex_count)};
    if (!std::all_of(e.markers.begin(), e.markers.end(), finite) ||
        !std::all_of(e.position_residual.begin(), e.position_residual.end(), finite) ||
        !std::all_of(e.normal_residual.begin(), e.normal_residual.end(), finite))
      return Error{fmt::format("example '{}' has a value that is not finite", e.name)};
  }

  ExampleShapes shapes;
  shapes.head_markers_ = std::move(head_markers);
  shapes.rest_markers_.assign(rest_markers.begin(), rest_markers.end());

  // Each example's marker displacement in its head frame; examples whose markers do not move tell
  // nothing and are left out (named in the report).
  glm::dvec3 low(std::numeric_limits<double>::max()), high(-std::numeric_limits<double>::max());
  for (const auto& p : rest_markers) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  const double size = std::max(glm::length(high - low), 1e-12);
  const size_t rows = 3 * marker_count;
  std::vector<std::vector<double>> columns;
  std::vector<glm::dmat3> turn;
  std::vector<ExampleShape> kept;
  for (ExampleShape& example : examples) {
    const RigidTransform h =
        best_rigid_transform(rest_markers, example.markers, shapes.head_markers_, shapes.rest_set_, shapes.moved_set_);
    const glm::dmat3 back = glm::transpose(h.rotation);
    std::vector<double> column(rows);
    double norm = 0.0;
    for (size_t m = 0; m < marker_count; ++m) {
      const glm::dvec3 d = back * (example.markers[m] - h.translation) - rest_markers[m];
      for (int c = 0; c < 3; ++c) column[3 * m + c] = d[c];
      norm += glm::dot(d, d);
    }
    if (std::sqrt(norm / static_cast<double>(marker_count)) < 1e-6 * size) {
      shapes.report_.still.push_back(example.name);
      continue;
    }
    columns.push_back(std::move(column));
    turn.push_back(back);
    kept.push_back(std::move(example));
  }
  examples = std::move(kept);
  if (examples.empty())
    return Error{fmt::format("no example's markers move from the neutral's ({}), so they tell nothing",
                             fmt::join(shapes.report_.still, ", "))};
  const int n = static_cast<int>(examples.size());
  Eigen::MatrixXd a(rows, n);
  for (int j = 0; j < n; ++j)
    for (size_t r = 0; r < rows; ++r) a(r, j) = columns[j][r];

  // The vertices with a residual somewhere: those of the affine pieces, and the others, corrected per vertex.
  const double tolerance = 1e-7 * size;
  if (!options.inside.empty() && options.inside.size() != vertex_count)
    return Error{fmt::format("{} inside flags for {} vertices", options.inside.size(), vertex_count)};
  auto inside_of = [&](int v) -> char { return options.inside.empty() ? 0 : (options.inside[v] ? 1 : 0); };
  std::vector<char> affine(vertex_count, 0);
  std::vector<double> affine_rest;  // per affine vertex: rest x − c, n
  if (options.rest_positions.size() == vertex_count && options.rest_normals.size() == vertex_count) {
    for (const std::vector<int>& candidate : options.pieces)
      for (const char group : {char{0}, char{1}}) {
        std::vector<int> piece;  // the candidate's vertices of the group not yet in an affine piece
        for (int v : candidate) {
          if (v < 0 || static_cast<size_t>(v) >= vertex_count)
            return Error{fmt::format("piece vertex {} out of range", v)};
          if (!affine[v] && inside_of(v) == group) piece.push_back(v);
        }
        if (piece.size() < 8) continue;  // not worth a map
        const size_t index = shapes.affine_maps_.size() / (21 * static_cast<size_t>(n));
        if (!fit_affine_piece(piece, options.rest_positions, options.rest_normals, examples, turn, 1e-5 * size,
                              shapes.affine_maps_, affine_rest))
          continue;
        shapes.affine_piece_inside_.push_back(group);
        for (int v : piece) {
          affine[v] = 1;
          shapes.affine_vertices_.push_back(v);
          shapes.affine_piece_.push_back(static_cast<int>(index));
        }
      }
  }
  // The affine pieces' vertices in blocks, each piece's padded to whole blocks.
  for (size_t k = 0; k < shapes.affine_vertices_.size(); ++k) {
    if (k > 0 && shapes.affine_piece_[k] != shapes.affine_piece_[k - 1])
      shapes.affine_block_vertices_.resize((shapes.affine_block_vertices_.size() + kBlock - 1) / kBlock * kBlock, -1);
    const size_t slot = shapes.affine_block_vertices_.size(), block = slot / kBlock;
    shapes.affine_block_vertices_.push_back(shapes.affine_vertices_[k]);
    shapes.affine_block_piece_.resize(block + 1, shapes.affine_piece_[k]);
    shapes.affine_block_rest_.resize((block + 1) * 6 * kBlock, 0.0f);
    for (size_t r = 0; r < 6; ++r)
      shapes.affine_block_rest_[(block * 6 + r) * kBlock + slot % kBlock] = static_cast<float>(affine_rest[6 * k + r]);
  }
  shapes.affine_block_vertices_.resize(shapes.affine_block_piece_.size() * kBlock, -1);
  // Corrected per vertex: those outside, then those inside, each group in whole blocks.
  for (const char group : {char{0}, char{1}}) {
    if (group == 1) shapes.first_inside_block_ = shapes.block_vertices_.size() / kBlock;
    for (size_t v = 0; v < vertex_count; ++v) {
      if (affine[v] || inside_of(static_cast<int>(v)) != group) continue;
      bool any = false;
      for (const auto& e : examples)
        any = any || glm::length(e.position_residual[v]) > tolerance || glm::length(e.normal_residual[v]) > 1e-7;
      if (!any) continue;
      shapes.vertices_.push_back(static_cast<int>(v));
      shapes.inside_.push_back(group);
      shapes.block_vertices_.push_back(static_cast<int>(v));
    }
    shapes.block_vertices_.resize((shapes.block_vertices_.size() + kBlock - 1) / kBlock * kBlock, -1);
  }
  const size_t own = shapes.vertices_.size();
  shapes.vertices_.insert(shapes.vertices_.end(), shapes.affine_vertices_.begin(), shapes.affine_vertices_.end());
  for (int piece : shapes.affine_piece_) shapes.inside_.push_back(shapes.affine_piece_inside_[piece]);
  shapes.combined_.assign(shapes.affine_maps_.size() / std::max<size_t>(n, 1), 0.0);

  // The per-vertex residuals, and a sample of all for the cross-validation.
  const size_t stride = std::max<size_t>(1, shapes.vertices_.size() / 4000);
  Eigen::MatrixXd residuals(6 * ((shapes.vertices_.size() + stride - 1) / stride), n);
  std::vector<char> sample_inside;
  const size_t blocks = shapes.block_vertices_.size() / kBlock;
  shapes.quantised_.assign(blocks * n * 6 * kBlock, 0);
  shapes.scales_.assign(blocks * 6 * kBlock, 0.0f);
  std::vector<double> values(6 * static_cast<size_t>(n));
  size_t slot = 0;  // in block_vertices_
  for (size_t i = 0; i < shapes.vertices_.size(); ++i) {
    const int v = shapes.vertices_[i];
    if (i % stride == 0) sample_inside.push_back(shapes.inside_[i]);
    for (int j = 0; j < n; ++j) {
      const glm::dvec3 p = turn[j] * examples[j].position_residual[v];
      const glm::dvec3 q = turn[j] * examples[j].normal_residual[v];
      for (int c = 0; c < 3; ++c) {
        values[6 * j + c] = p[c];
        values[6 * j + 3 + c] = q[c];
        if (i % stride == 0) {
          residuals(6 * (i / stride) + c, j) = p[c];
          residuals(6 * (i / stride) + 3 + c, j) = q[c];
        }
      }
    }
    if (i >= own) continue;  // in an affine piece
    while (shapes.block_vertices_[slot] != v) ++slot;
    const size_t block = slot / kBlock, lane = slot % kBlock;
    // Rows in pairs: the first row's value is read from its word as (value << 16), the second's as the
    // whole word, so the second is rounded with the first's bits below it taken into account.
    for (int r = 0; r < 6; ++r) {
      double largest = 0.0;
      for (int j = 0; j < n; ++j) largest = std::max(largest, std::abs(values[6 * j + r]));
      const float scale = static_cast<float>(largest / 32766.0 / 65536.0);
      shapes.scales_[(block * 6 + r) * kBlock + lane] = scale;
      if (scale == 0.0f) continue;
      const double step = static_cast<double>(scale) * 65536.0;
      for (int j = 0; j < n; ++j) {
        const double below =
            r % 2 == 0 ? 0.0
                       : static_cast<uint16_t>(shapes.quantised_[quantised_index(block, j, r - 1, lane, n)]) / 65536.0;
        // (Clamped: a scale below single precision's normal range rounds coarsely.)
        shapes.quantised_[quantised_index(block, j, r, lane, n)] =
            static_cast<int16_t>(std::clamp(std::lround(values[6 * j + r] / step - below), -32767L, 32767L));
      }
    }
  }
  const Eigen::MatrixXd ata = a.transpose() * a;
  const double scale = std::max(ata.trace() / n, 1e-300);

  // λ and the gates: given, or the best under leave-one-example-out with no example's loss above the bound
  // in either group.
  ExampleShapeReport& report = shapes.report_;
  std::vector<double> ridges = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0};
  if (options.ridge) ridges = {*options.ridge};
  std::vector<std::array<double, 2>> candidates;
  for (double high_end : {0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995})
    for (double width : {0.05, 0.1, 0.2, 0.3, 0.5}) candidates.push_back({high_end - width, high_end});
  candidates.push_back({2.0, 2.0});  // closed: the deformer alone
  const std::vector<std::array<double, 2>> gates = options.gate ? std::vector{*options.gate} : candidates,
                                           inside_gates =
                                               options.inside_gate ? std::vector{*options.inside_gate} : candidates;
  const double bound = 1.0 + options.max_loss;
  // The best gate of a group for one λ's leave-one-out, and its total (max() where none is within the bound).
  auto best_gate = [&](const std::vector<LeftOut>& left_out, int group,
                       const std::vector<std::array<double, 2>>& tried) -> std::pair<std::array<double, 2>, double> {
    std::pair<std::array<double, 2>, double> best{tried.front(), std::numeric_limits<double>::max()};
    for (const auto& gate : tried) {
      double total = 0.0;
      bool within = true;
      for (const LeftOut& l : left_out) {
        const double g = gate_of(l.explained, gate), p = l.position_ratio(group, g), q = l.normal_ratio(group, g);
        total += p + q;
        within = within && p <= bound && q <= bound;
      }
      if ((within || tried.size() == 1) && total < best.second) best = {gate, total};
    }
    return best;
  };
  double best = std::numeric_limits<double>::max();
  report.ridge = ridges.front();
  report.gate = gates.front();
  report.inside_gate = inside_gates.front();
  std::vector<LeftOut> best_left_out;
  if (n >= 2) {
    for (double ridge : ridges) {
      const std::vector<LeftOut> left_out = leave_one_out(ata, residuals, sample_inside, std::max(ridge, 1e-9) * scale);
      const auto outside = best_gate(left_out, 0, gates), inside = best_gate(left_out, 1, inside_gates);
      if (outside.second + inside.second < best) {
        best = outside.second + inside.second;
        report.ridge = ridge;
        report.gate = outside.first;
        report.inside_gate = inside.first;
        best_left_out = left_out;
      }
    }
  } else {
    // One example: nothing to cross-validate with.
    if (!options.gate) report.gate = {0.9, 0.99};
    if (!options.inside_gate) report.inside_gate = {0.9, 0.99};
  }
  // No vertex gated as inside: its gate is the skin's (nothing chose it).
  report.inside_vertices = static_cast<int>(std::count(shapes.inside_.begin(), shapes.inside_.end(), 1));
  if (report.inside_vertices == 0) report.inside_gate = report.gate;
  report.ridge_chosen = !options.ridge && n >= 2;
  report.gate_chosen = !options.gate && n >= 2;
  shapes.gate_ = report.gate;
  shapes.inside_gate_ = report.inside_gate;

  // (AᵀA + λI)⁻¹Aᵀ, row-major.
  Eigen::MatrixXd system = ata;
  system.diagonal().array() += std::max(report.ridge, 1e-9) * scale;
  const Eigen::MatrixXd solve = system.ldlt().solve(a.transpose());
  shapes.solve_.resize(static_cast<size_t>(n) * rows);
  for (int j = 0; j < n; ++j)
    for (size_t r = 0; r < rows; ++r) shapes.solve_[j * rows + r] = solve(j, r);
  shapes.gram_.assign(ata.data(), ata.data() + ata.size());
  shapes.lambda_ = std::max(report.ridge, 1e-9) * scale;
  shapes.local_.resize(rows);
  shapes.scaled_.assign(2 * static_cast<size_t>(n), 0.0f);
  shapes.at_rest_ = 1e-12 * scale;

  for (int j = 0; j < n; ++j) {
    ExampleShapeReport::Example e;
    e.name = examples[j].name;
    e.displacement = a.col(j).norm() / std::sqrt(static_cast<double>(marker_count));
    if (!best_left_out.empty()) {
      const LeftOut& l = best_left_out[j];
      e.explained = l.explained;
      e.gate = gate_of(l.explained, report.gate);
      e.inside_gate = gate_of(l.explained, report.inside_gate);
      e.alone = l.position_at(0.0, 0.0);
      e.left_out = l.position_at(e.gate, e.inside_gate);
      e.normal_alone = l.normal_at(0.0, 0.0);
      e.normal_left_out = l.normal_at(e.gate, e.inside_gate);
    }
    report.examples.push_back(e);
    shapes.names_.push_back(examples[j].name);
  }
  report.vertices = static_cast<int>(shapes.vertices_.size());
  report.affine_vertices = static_cast<int>(shapes.affine_vertices_.size());
  report.affine_pieces = static_cast<int>(shapes.combined_.size() / 21);
  report.setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return shapes;
}

void ExampleShapes::coefficients(std::span<const glm::dvec3> markers, ExampleFrame& frame) const {
  const size_t n = names_.size(), rows = local_.size();
  frame.weights.assign(n, 0.0);
  frame.explained = frame.gate = frame.inside_gate = 0.0;
  frame.head = best_rigid_transform(rest_markers_, markers, head_markers_, rest_set_, moved_set_);
  if (n == 0 || markers.size() * 3 != rows) return;
  const glm::dmat3 turn = glm::transpose(frame.head.rotation);
  double dd = 0.0;
  for (size_t m = 0; m < markers.size(); ++m) {
    const glm::dvec3 d = turn * (markers[m] - frame.head.translation) - rest_markers_[m];
    for (int c = 0; c < 3; ++c) local_[3 * m + c] = d[c];
    dd += glm::dot(d, d);
  }
  if (dd <= at_rest_) return;
  for (size_t j = 0; j < n; ++j) {
    const double* row = &solve_[j * rows];
    double c = 0.0;
    for (size_t r = 0; r < rows; ++r) c += row[r] * local_[r];
    frame.weights[j] = c;
  }
  // |D − A c|² = DᵀD − 2 cᵀAᵀD + cᵀAᵀA c, with AᵀD = (AᵀA + λI) c.
  double fitted = 0.0, lambda_part = 0.0;
  for (size_t j = 0; j < n; ++j) {
    double row = 0.0;
    for (size_t k = 0; k < n; ++k) row += gram_[j * n + k] * frame.weights[k];
    fitted += frame.weights[j] * row;
    lambda_part += frame.weights[j] * frame.weights[j];
  }
  const double unexplained = std::max(0.0, dd - 2.0 * (fitted + lambda_ * lambda_part) + fitted);
  frame.explained = 1.0 - unexplained / dd;
  frame.gate = gate_of(frame.explained, gate_);
  frame.inside_gate = gate_of(frame.explained, inside_gate_);
}

std::vector<float> ExampleShapes::basis() const {
  const size_t n = names_.size(), rows = stride(), own = vertices_.size() - affine_vertices_.size();
  std::vector<float> out(vertices_.size() * 6 * rows, 0.0f);
  size_t slot = 0;  // in block_vertices_
  for (size_t i = 0; i < own; ++i, ++slot) {
    while (block_vertices_[slot] != vertices_[i]) ++slot;
    const size_t block = slot / kBlock, lane = slot % kBlock;
    for (size_t r = 0; r < 6; ++r) {
      const float step = scales_[(block * 6 + r) * kBlock + lane];
      for (size_t j = 0; j < n; ++j) {
        const size_t low = quantised_index(block, j, r - r % 2, lane, n);
        const int32_t word =
            r % 2 == 0 ? quantised_[low] * 65536 : quantised_[low + 1] * 65536 + static_cast<uint16_t>(quantised_[low]);
        out[(i * 6 + r) * rows + j] = static_cast<float>(word) * step;
      }
    }
  }
  slot = 0;  // in affine_block_vertices_
  for (size_t k = 0; k < affine_vertices_.size(); ++k, ++slot) {
    while (affine_block_vertices_[slot] != affine_vertices_[k]) ++slot;
    double x[6];
    for (size_t r = 0; r < 6; ++r) x[r] = affine_block_rest_[((slot / kBlock) * 6 + r) * kBlock + slot % kBlock];
    float* rows_of = &out[(own + k) * 6 * rows];
    for (size_t j = 0; j < n; ++j) {
      glm::dvec3 position, normal;
      affine_at(&affine_maps_[(static_cast<size_t>(affine_piece_[k]) * n + j) * 21], x, position, normal);
      for (int r = 0; r < 3; ++r) {
        rows_of[r * rows + j] = static_cast<float>(position[r]);
        rows_of[(3 + r) * rows + j] = static_cast<float>(normal[r]);
      }
    }
  }
  return out;
}

namespace {

typedef float Float8 __attribute__((vector_size(32)));
typedef int32_t Int8 __attribute__((vector_size(32)));

// Two rows' values, eight lanes each, from one 32-byte word whose lanes hold the first row's value in their
// low 16 bits and the second's in their high 16 bits: the first is the lane shifted up, the second the
// lane itself (its low bits were accounted for when it was rounded); both come out 65536 times too large
// (the scales make up for it).
[[gnu::always_inline]] inline void add_rows(Float8& first, Float8& second, const int16_t* values, const Float8& c) {
  Int8 word;
  std::memcpy(&word, values, sizeof word);
  first += __builtin_convertvector(word << 16, Float8) * c;
  second += __builtin_convertvector(word, Float8) * c;
}

[[gnu::always_inline]] inline void scale_row(Float8& row, const float* scales) {
  Float8 step;
  std::memcpy(&step, scales, sizeof step);
  row *= step;
}

// 1/√s in eight lanes for positive normal floats, to single precision: the exponent-halving first guess
// and three Newton steps (the relative error falls from 3.4e-3 to below 1e-7).
[[gnu::always_inline]] inline void inverse_square_root(const Float8& s, Float8& y) {
  Int8 bits;
  std::memcpy(&bits, &s, sizeof bits);
  bits = 0x5f3759df - (bits >> 1);
  std::memcpy(&y, &bits, sizeof y);
  const Float8 half = 0.5f * s;
  y = y * (1.5f - half * y * y);
  y = y * (1.5f - half * y * y);
  y = y * (1.5f - half * y * y);
}

// The per-frame loops, built for plain x86-64 and for AVX2 with FMA; the latter is used where the CPU has them.
namespace plain {
#include "geometry/example_shapes_kernels.inc"
}  // namespace plain

#pragma GCC push_options
#pragma GCC target("avx2,fma")
namespace avx2 {
#define FACEWARP_AVX2
#include "geometry/example_shapes_kernels.inc"
#undef FACEWARP_AVX2
}  // namespace avx2
#pragma GCC pop_options

struct Kernels {
  decltype(&plain::correct_blocks) blocks;
  decltype(&plain::correct_affine_blocks) affine_blocks;
};

const Kernels& kernels(bool plain_only) {
  static const Kernels plain_kernels{plain::correct_blocks, plain::correct_affine_blocks},
      avx2_kernels{avx2::correct_blocks, avx2::correct_affine_blocks};
  static const bool has_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has_avx2 && !plain_only ? avx2_kernels : plain_kernels;
}

}  // namespace

void ExampleShapes::apply(const ExampleFrame& frame, std::vector<glm::dvec3>& positions,
                          std::vector<glm::dvec3>& normals, ParallelFor* pool, bool plain) const {
  const std::array<double, 2> gates = {frame.gate, frame.inside_gate};
  if ((gates[0] <= 0.0 && gates[1] <= 0.0) || vertices_.empty()) return;
  const size_t n = names_.size();
  for (size_t j = 0; j < n; ++j) {
    scaled_[j] = static_cast<float>(gates[0] * frame.weights[j]);
    scaled_[n + j] = static_cast<float>(gates[1] * frame.weights[j]);
  }
  const glm::dmat3 turn = frame.head.rotation;
  // The affine pieces' maps combined, and turned: R A, R t, R B (row-major).
  for (size_t piece = 0; piece < combined_.size() / 21; ++piece) {
    const double gate = gates[affine_piece_inside_[piece]];
    if (gate <= 0.0) continue;  // not applied
    double sum[21] = {};
    for (size_t j = 0; j < n; ++j) {
      const double* m = &affine_maps_[(piece * n + j) * 21];
      const double c = gate * frame.weights[j];
      for (int k = 0; k < 21; ++k) sum[k] += c * m[k];
    }
    double* out = &combined_[piece * 21];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        out[3 * r + c] = turn[0][r] * sum[c] + turn[1][r] * sum[3 + c] + turn[2][r] * sum[6 + c];
        out[12 + 3 * r + c] = turn[0][r] * sum[12 + c] + turn[1][r] * sum[15 + c] + turn[2][r] * sum[18 + c];
      }
      out[9 + r] = turn[0][r] * sum[9] + turn[1][r] * sum[10] + turn[2][r] * sum[11];
    }
  }
  // One loop over the blocks of per-vertex residuals, then the affine pieces' blocks.
  const size_t blocks = block_vertices_.size() / kBlock, affine_blocks = affine_block_piece_.size();
  const Kernels& loops = kernels(plain);
  auto body = [&](size_t begin, size_t end) {
    // The blocks outside, then those inside, each group's with its own gate (none where it is shut).
    for (int group = 0; group < 2; ++group) {
      const size_t first = std::max(begin, group == 0 ? size_t{0} : first_inside_block_),
                   last = std::min(end, group == 0 ? first_inside_block_ : blocks);
      if (first < last && gates[group] > 0.0)
        loops.blocks(quantised_.data(), scales_.data(), scaled_.data() + group * n, n, block_vertices_.data(), first,
                       last, turn, positions.data(), normals.data());
    }
    if (end > blocks)
      loops.affine_blocks(affine_block_rest_.data(), affine_block_piece_.data(), combined_.data(),
                            affine_piece_inside_.data(), gates, affine_block_vertices_.data(),
                            std::max(begin, blocks) - blocks, end - blocks, positions.data(), normals.data());
  };
  if (pool)
    pool->run(blocks + affine_blocks, body);
  else
    body(0, blocks + affine_blocks);
}

}  // namespace facewarp
