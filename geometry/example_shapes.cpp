#include "geometry/example_shapes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "geometry/parallel.h"

namespace facewarp {
namespace {

bool finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

double gate_of(double explained, const std::array<double, 2>& gate) {
  if (gate[1] <= gate[0]) return explained >= gate[1] ? 1.0 : 0.0;
  return glm::smoothstep(gate[0], gate[1], explained);
}

// Leave-one-example-out for one λ: per example, the others' coefficients for its markers, how much they
// explain, and the mean error of the correction g Σ c_k r_k against its own residual, in positions and in
// normals, tabulated for g = 0, 0.1, …, 1 (at g = 0: the deformer alone) over a sample of the vertices.
struct LeftOut {
  static constexpr int steps = 10;
  double explained = 0.0;
  std::array<double, steps + 1> position{}, normal{};
  static double at(const std::array<double, steps + 1>& table, double g) {
    const double x = std::clamp(g, 0.0, 1.0) * steps;
    const int i = std::min(static_cast<int>(x), steps - 1);
    return table[i] + (x - i) * (table[i + 1] - table[i]);
  }
  // Relative to the deformer alone, positions and normals alike: 1 is no change.
  double position_ratio(double g) const { return position[0] > 0.0 ? at(position, g) / position[0] : 1.0; }
  double normal_ratio(double g) const { return normal[0] > 0.0 ? at(normal, g) / normal[0] : 1.0; }
};

// `residuals`: per sampled vertex six rows (position xyz, normal xyz), one column per example.
std::vector<LeftOut> leave_one_out(const Eigen::MatrixXd& ata, const Eigen::MatrixXd& residuals, double lambda) {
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
    for (int step = 0; step <= LeftOut::steps; ++step) {
      const double g = static_cast<double>(step) / LeftOut::steps;
      double position = 0.0, normal = 0.0;
      for (Eigen::Index i = 0; i < samples; ++i) {
        const auto own = residuals.col(j).segment(6 * i, 6);
        const auto made = correction.segment(6 * i, 6);
        position += (own.head(3) - g * made.head(3)).norm();
        normal += (own.tail(3) - g * made.tail(3)).norm();
      }
      out[j].position[step] = position / static_cast<double>(std::max<Eigen::Index>(samples, 1));
      out[j].normal[step] = normal / static_cast<double>(std::max<Eigen::Index>(samples, 1));
    }
  }
  return out;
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

  // The vertices with a residual somewhere, and a sample of them for the cross-validation.
  const double tolerance = 1e-7 * size;
  for (size_t v = 0; v < vertex_count; ++v) {
    bool any = false;
    for (const auto& e : examples)
      any = any || glm::length(e.position_residual[v]) > tolerance || glm::length(e.normal_residual[v]) > 1e-7;
    if (any) shapes.vertices_.push_back(static_cast<int>(v));
  }
  const size_t stride = std::max<size_t>(1, shapes.vertices_.size() / 4000);
  Eigen::MatrixXd residuals(6 * ((shapes.vertices_.size() + stride - 1) / stride), n);
  shapes.stride_ = (n + 7) / 8 * 8;
  const size_t stride_floats = shapes.stride_;
  shapes.basis_.assign(shapes.vertices_.size() * 6 * stride_floats, 0.0f);
  for (size_t i = 0; i < shapes.vertices_.size(); ++i) {
    const int v = shapes.vertices_[i];
    for (int j = 0; j < n; ++j) {
      const glm::dvec3 p = turn[j] * examples[j].position_residual[v];
      const glm::dvec3 q = turn[j] * examples[j].normal_residual[v];
      float* b = &shapes.basis_[i * 6 * stride_floats + j];
      for (int c = 0; c < 3; ++c) {
        b[c * stride_floats] = static_cast<float>(p[c]);
        b[(3 + c) * stride_floats] = static_cast<float>(q[c]);
        if (i % stride == 0) {
          residuals(6 * (i / stride) + c, j) = p[c];
          residuals(6 * (i / stride) + 3 + c, j) = q[c];
        }
      }
    }
  }
  const Eigen::MatrixXd ata = a.transpose() * a;
  const double scale = std::max(ata.trace() / n, 1e-300);

  // λ and the gate: given, or the best under leave-one-example-out with no example's loss above the bound.
  ExampleShapeReport& report = shapes.report_;
  std::vector<double> ridges = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0};
  if (options.ridge) ridges = {*options.ridge};
  std::vector<std::array<double, 2>> gates;
  if (options.gate) {
    gates = {*options.gate};
  } else {
    for (double high_end : {0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995})
      for (double width : {0.05, 0.1, 0.2, 0.3, 0.5}) gates.push_back({high_end - width, high_end});
    gates.push_back({2.0, 2.0});  // closed: the deformer alone
  }
  const double bound = 1.0 + options.max_loss;
  double best = std::numeric_limits<double>::max();
  report.ridge = ridges.front();
  report.gate = gates.front();
  std::vector<LeftOut> best_left_out;
  if (n >= 2) {
    for (double ridge : ridges) {
      const std::vector<LeftOut> left_out = leave_one_out(ata, residuals, std::max(ridge, 1e-9) * scale);
      for (const auto& gate : gates) {
        double total = 0.0;
        bool within = true;
        for (const LeftOut& l : left_out) {
          const double g = gate_of(l.explained, gate), p = l.position_ratio(g), q = l.normal_ratio(g);
          total += p + q;
          within = within && p <= bound && q <= bound;
        }
        if (!within && gates.size() > 1) continue;
        if (total < best) {
          best = total;
          report.ridge = ridge;
          report.gate = gate;
          best_left_out = left_out;
        }
      }
    }
  } else if (!options.gate) {
    report.gate = {0.9, 0.99};  // one example: nothing to cross-validate with
  }
  report.ridge_chosen = !options.ridge && n >= 2;
  report.gate_chosen = !options.gate && n >= 2;
  shapes.gate_ = report.gate;

  // (AᵀA + λI)⁻¹Aᵀ, row-major.
  Eigen::MatrixXd system = ata;
  system.diagonal().array() += std::max(report.ridge, 1e-9) * scale;
  const Eigen::MatrixXd solve = system.ldlt().solve(a.transpose());
  shapes.solve_.resize(static_cast<size_t>(n) * rows);
  for (int j = 0; j < n; ++j)
    for (size_t r = 0; r < rows; ++r) shapes.solve_[j * rows + r] = solve(j, r);
  shapes.displacements_.assign(a.data(), a.data() + a.size());
  shapes.local_.resize(rows);
  shapes.scaled_.assign(shapes.stride_, 0.0f);
  shapes.at_rest_ = 1e-12 * scale;

  for (int j = 0; j < n; ++j) {
    ExampleShapeReport::Example e;
    e.name = examples[j].name;
    e.displacement = a.col(j).norm() / std::sqrt(static_cast<double>(marker_count));
    if (!best_left_out.empty()) {
      const LeftOut& l = best_left_out[j];
      e.explained = l.explained;
      e.gate = gate_of(l.explained, report.gate);
      e.alone = l.position[0];
      e.left_out = LeftOut::at(l.position, e.gate);
      e.normal_alone = l.normal[0];
      e.normal_left_out = LeftOut::at(l.normal, e.gate);
    }
    report.examples.push_back(e);
    shapes.names_.push_back(examples[j].name);
  }
  report.vertices = static_cast<int>(shapes.vertices_.size());
  report.setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return shapes;
}

void ExampleShapes::coefficients(std::span<const glm::dvec3> markers, ExampleFrame& frame) const {
  const size_t n = names_.size(), rows = local_.size();
  frame.weights.assign(n, 0.0);
  frame.explained = frame.gate = 0.0;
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
  double unexplained = 0.0;
  for (size_t r = 0; r < rows; ++r) {
    double fit = 0.0;
    for (size_t j = 0; j < n; ++j) fit += displacements_[j * rows + r] * frame.weights[j];
    unexplained += (local_[r] - fit) * (local_[r] - fit);
  }
  frame.explained = 1.0 - unexplained / dd;
  frame.gate = gate_of(frame.explained, gate_);
}

namespace {

typedef float Float8 __attribute__((vector_size(32)));

// Per corrected vertex: its six rows (position, normal) dotted with the gated coefficients, turned by the
// head's rotation and added. Built for the instruction sets with fused multiply-add as well, chosen when
// the program starts.
__attribute__((target_clones("arch=x86-64-v3", "default"))) void correct_range(
    const float* basis, const float* scaled, size_t stride, const int* vertices, size_t begin, size_t end,
    const glm::dmat3& turn, glm::dvec3* positions, glm::dvec3* normals) {
  const size_t chunks = stride / 8;
  for (size_t i = begin; i < end; ++i) {
    const float* rows = basis + i * 6 * stride;
    double sums[6];
    for (int c = 0; c < 6; ++c) {
      Float8 acc = {};
      for (size_t q = 0; q < chunks; ++q) {
        Float8 b, y;
        std::memcpy(&b, rows + c * stride + 8 * q, sizeof b);
        std::memcpy(&y, scaled + 8 * q, sizeof y);
        acc += b * y;
      }
      sums[c] = static_cast<double>(acc[0] + acc[1] + acc[2] + acc[3] + acc[4] + acc[5] + acc[6] + acc[7]);
    }
    const int v = vertices[i];
    positions[v] += turn * glm::dvec3(sums[0], sums[1], sums[2]);
    const glm::dvec3 normal = normals[v] + turn * glm::dvec3(sums[3], sums[4], sums[5]);
    const double length = glm::length(normal);
    if (length > 1e-12) normals[v] = normal / length;
  }
}

}  // namespace

void ExampleShapes::apply(const ExampleFrame& frame, std::vector<glm::dvec3>& positions,
                          std::vector<glm::dvec3>& normals, ParallelFor* pool) const {
  if (frame.gate <= 0.0 || vertices_.empty()) return;
  for (size_t j = 0; j < names_.size(); ++j) scaled_[j] = static_cast<float>(frame.gate * frame.weights[j]);
  const glm::dmat3 turn = frame.head.rotation;
  auto body = [&](size_t begin, size_t end) {
    correct_range(basis_.data(), scaled_.data(), stride_, vertices_.data(), begin, end, turn, positions.data(),
                  normals.data());
  };
  if (pool)
    pool->run(vertices_.size(), body);
  else
    body(0, vertices_.size());
}

}  // namespace facewarp
