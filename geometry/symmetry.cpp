// Reflective ICP. Samples are drawn by area with a fixed-seed generator whose output is specified by the
// standard (std::mt19937_64, converted to doubles by hand), so that the result does not depend on the
// standard library. All candidates are refined on a subset of the samples first: the wrong candidates
// stay far from any symmetry, and only the best one is worth the full refinement. Point-to-plane steps
// converge in a few iterations (quadratically at a zero-residual symmetry) where point-to-point ones creep
// or drift.
#include "geometry/symmetry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <glm/geometric.hpp>

#include "geometry/bvh.h"

namespace facewarp {
namespace {

constexpr std::uint64_t sampling_seed = 0x5eed'f00d'cafe'0001ull;
constexpr int coarse_samples = 600;
constexpr int coarse_iterations = 8;
constexpr int fine_iterations = 30;

double uniform(std::mt19937_64& random) {
  return static_cast<double>(random() >> 11) * 0x1.0p-53;
}

std::vector<glm::dvec3> area_samples(const Mesh& mesh, int count) {
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const auto &a = mesh.positions[static_cast<size_t>(tri[0])], &b = mesh.positions[static_cast<size_t>(tri[1])],
               &c = mesh.positions[static_cast<size_t>(tri[2])];
    total += 0.5 * glm::length(glm::cross(b - a, c - a));
    cumulative[t] = total;
  }
  std::vector<glm::dvec3> samples;
  if (!(total > 0.0)) return samples;
  std::mt19937_64 random(sampling_seed);
  samples.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double pick = uniform(random) * total;
    auto t = static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    t = std::min(t, cumulative.size() - 1);
    const double s = std::sqrt(uniform(random)), r = uniform(random);
    const auto& tri = mesh.triangles[t];
    samples.push_back((1.0 - s) * mesh.positions[static_cast<size_t>(tri[0])] +
                      s * (1.0 - r) * mesh.positions[static_cast<size_t>(tri[1])] +
                      s * r * mesh.positions[static_cast<size_t>(tri[2])]);
  }
  return samples;
}

glm::dvec3 to_glm(const Eigen::Vector3d& v) {
  return {v(0), v(1), v(2)};
}

void add_outer(Eigen::Matrix3d& scatter, const glm::dvec3& v) {
  const Eigen::Vector3d e(v.x, v.y, v.z);
  scatter += e * e.transpose();
}

struct Refinement {
  SymmetryPlane plane;
  double rms = 0.0;
};

// Two unit vectors completing n to an orthonormal frame.
std::pair<glm::dvec3, glm::dvec3> tangents(const glm::dvec3& n) {
  const glm::dvec3 helper = std::abs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(n, helper));
  return {u, glm::cross(n, u)};
}

// Reflective ICP from `start` on `samples`; returns the plane of lowest RMS seen. Each step pairs every
// reflected sample with its closest point on the mesh and takes the Gauss–Newton step of the plane
// (normal turned by a, b about two tangents, moved by c along itself) that minimises the point-to-plane
// residuals Σ ((reflect(s) − q)·m)², m the mesh normal at q, with the step capped at 10° and 5% of the
// size. Stops when a step turns the normal by less than 1e-10 rad and moves the plane by less than
// 1e-10 × size.
Refinement refine(const Mesh& mesh, const TriangleBvh& bvh, const std::vector<glm::dvec3>& samples, SymmetryPlane start,
                  int max_iterations, double size) {
  Refinement best{start, std::numeric_limits<double>::infinity()};
  SymmetryPlane plane = start;
  for (int iteration = 0;; ++iteration) {
    const auto [u, v] = tangents(plane.normal);
    Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    double sum_squares = 0.0;
    for (const auto& s : samples) {
      const glm::dvec3 reflected = plane.reflect(s);
      const ClosestPoint cp = bvh.closest_point(reflected);
      sum_squares += cp.distance * cp.distance;
      const glm::dvec3 m = mesh.triangle_normal(cp.point.triangle);
      const glm::dvec3 r = s - plane.point;
      const double height = glm::dot(r, plane.normal);
      // Derivatives of reflect(s) = s − 2 ((s − p)·n) n along the three plane parameters, projected on m.
      const Eigen::Vector3d jacobian(-2.0 * (glm::dot(r, u) * glm::dot(plane.normal, m) + height * glm::dot(u, m)),
                                     -2.0 * (glm::dot(r, v) * glm::dot(plane.normal, m) + height * glm::dot(v, m)),
                                     2.0 * glm::dot(plane.normal, m));
      const double residual = glm::dot(reflected - cp.position, m);
      normal_matrix += jacobian * jacobian.transpose();
      gradient += jacobian * residual;
    }
    const double rms = std::sqrt(sum_squares / static_cast<double>(samples.size()));
    if (rms < best.rms) best = {plane, rms};
    if (iteration == max_iterations) break;

    // Gauss–Newton step; a small ridge keeps it defined where the samples leave a direction free.
    normal_matrix.diagonal().array() += 1e-12 * std::max(normal_matrix.trace(), 1e-300);
    Eigen::Vector3d step = -normal_matrix.ldlt().solve(gradient);
    if (!step.allFinite()) break;
    const double max_turn = 10.0 * std::numbers::pi / 180.0, max_shift = 0.05 * size;
    const double turn = std::hypot(step(0), step(1));
    if (turn > max_turn) step.head<2>() *= max_turn / turn;
    step(2) = std::clamp(step(2), -max_shift, max_shift);
    const glm::dvec3 normal = glm::normalize(plane.normal + step(0) * u + step(1) * v);
    plane.point += step(2) * plane.normal;
    plane.normal = normal;
    if (std::hypot(step(0), step(1)) < 1e-10 && std::abs(step(2)) < 1e-10 * size)
      max_iterations = iteration + 1;  // evaluate it once more
  }
  return best;
}

}  // namespace

glm::dvec3 SymmetryPlane::reflect(const glm::dvec3& p) const {
  return p - 2.0 * glm::dot(p - point, normal) * normal;
}

SymmetryPlane fit_symmetry_plane(const Mesh& mesh, int samples) {
  const std::vector<glm::dvec3> points = area_samples(mesh, std::max(samples, 16));
  if (points.empty()) return {};
  const TriangleBvh bvh(mesh);

  glm::dvec3 centroid(0.0);
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) add_outer(covariance, p - centroid);
  const double size = std::sqrt(covariance.trace() / static_cast<double>(points.size()));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(covariance);

  // Candidate normals: the principal axes, then the coordinate axes unless one is within 5° of a normal
  // already taken.
  std::vector<glm::dvec3> normals;
  auto add_candidate = [&](const glm::dvec3& n) {
    for (const auto& taken : normals)
      if (std::abs(glm::dot(taken, n)) > std::cos(5.0 * std::numbers::pi / 180.0)) return;
    normals.push_back(n);
  };
  for (int k = 0; k < 3; ++k) add_candidate(glm::normalize(to_glm(axes.eigenvectors().col(k))));
  for (int k = 0; k < 3; ++k) {
    glm::dvec3 axis(0.0);
    axis[k] = 1.0;
    add_candidate(axis);
  }

  // Coarse: every candidate on an evenly spread subset of the samples.
  std::vector<glm::dvec3> subset;
  const size_t stride = std::max<size_t>(1, points.size() / coarse_samples);
  for (size_t i = 0; i < points.size(); i += stride) subset.push_back(points[i]);
  Refinement best{{}, std::numeric_limits<double>::infinity()};
  for (const auto& n : normals) {
    Refinement candidate = refine(mesh, bvh, subset, {.point = centroid, .normal = n}, coarse_iterations, size);
    if (candidate.rms < best.rms) best = candidate;
  }
  // Fine: the best on all samples.
  best = refine(mesh, bvh, points, best.plane, fine_iterations, size);

  SymmetryPlane result = best.plane;
  result.point = centroid - glm::dot(centroid - result.point, result.normal) * result.normal;
  result.rms_distance = best.rms;
  int largest = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(result.normal[k]) > std::abs(result.normal[largest])) largest = k;
  if (result.normal[largest] < 0.0) result.normal = -result.normal;
  return result;
}

}  // namespace facewarp
