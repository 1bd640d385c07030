#include "geometry/projection.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>

namespace facewarp {

const char* to_string(ProjectionType type) {
  switch (type) {
    case ProjectionType::cylindrical:
      return "cylindrical";
    case ProjectionType::ellipsoidal:
      return "ellipsoidal";
    case ProjectionType::planar:
      return "planar";
  }
  return "?";
}

glm::dvec2 Projection::project(const glm::dvec3& p) const {
  glm::dvec3 d = p - centre;
  double x = glm::dot(d, right), y = glm::dot(d, up), z = glm::dot(d, forward);
  switch (type) {
    case ProjectionType::planar:
      return {x, y};
    case ProjectionType::cylindrical:
      return {radii.x * std::atan2(x, z), y};
    case ProjectionType::ellipsoidal: {
      glm::dvec3 s(x / radii.x, y / radii.y, z / radii.z);
      double longitude = std::atan2(s.x, s.z);
      double latitude = std::atan2(s.y, std::hypot(s.x, s.z));
      return {0.5 * (radii.x + radii.z) * longitude, radii.y * latitude};
    }
  }
  return {};
}

std::string Projection::describe() const {
  auto v = [](const glm::dvec3& a) { return fmt::format("({:.4g}, {:.4g}, {:.4g})", a.x, a.y, a.z); };
  std::string text = fmt::format("{} projection: centre {}, right {}, up {}, forward {}", to_string(type), v(centre),
                                 v(right), v(up), v(forward));
  if (type == ProjectionType::cylindrical) text += fmt::format(", radius {:.4g}", radii.x);
  if (type == ProjectionType::ellipsoidal) text += fmt::format(", radii {}", v(radii));
  text += fmt::format(", fit RMS residual {:.3g}, distortion {:.4f}", rms_residual, distortion);
  return text;
}

namespace {

glm::dvec3 centroid(const std::vector<glm::dvec3>& points) {
  glm::dvec3 sum(0.0);
  for (const auto& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

// The frame: forward from the mean surface normal; right from the mirror pairs (left minus right
// partner) when there are any, otherwise the principal direction of the markers across forward that is
// closest to the world x axis; up completes a right-handed frame.
Projection fit_frame(const ProjectionFitInput& input) {
  Projection frame;
  glm::dvec3 forward(0.0);
  for (const auto& n : input.normals) forward += n;
  if (glm::length(forward) < 1e-9 * static_cast<double>(input.normals.size()))
    throw DataError("the marker surface normals cancel out: cannot tell which way the face looks");
  forward = glm::normalize(forward);
  glm::dvec3 right(0.0);
  for (auto [l, r] : input.mirror_pairs) right += input.positions[l] - input.positions[r];
  right -= glm::dot(right, forward) * forward;
  if (glm::length(right) < 1e-9) {
    glm::dvec3 c = centroid(input.positions);
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const auto& p : input.positions) {
      glm::dvec3 d = p - c;
      d -= glm::dot(d, forward) * forward;
      Eigen::Vector3d e(d.x, d.y, d.z);
      covariance += e * e.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    // The two in-plane principal axes; prefer the one closer to world x as "right".
    Eigen::Vector3d a = solver.eigenvectors().col(2), b = solver.eigenvectors().col(1);
    Eigen::Vector3d pick = std::abs(a.x()) >= std::abs(b.x()) ? a : b;
    right = {pick.x(), pick.y(), pick.z()};
    right -= glm::dot(right, forward) * forward;
    if (glm::length(right) < 1e-9) right = glm::cross(glm::dvec3(0, 1, 0), forward);
    if (right.x < 0.0) right = -right;
  }
  frame.right = glm::normalize(right);
  frame.forward = forward;
  frame.up = glm::cross(forward, frame.right);
  frame.centre = centroid(input.positions);
  return frame;
}

// Circle x² + z² + D x + E z + F = 0 fitted by least squares (Kåsa) in the plane across `up`.
bool fit_circle(const Projection& frame, const std::vector<glm::dvec3>& points, glm::dvec2& centre, double& radius,
                double& rms) {
  Eigen::MatrixXd a(points.size(), 3);
  Eigen::VectorXd b(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    glm::dvec3 d = points[i] - frame.centre;
    double x = glm::dot(d, frame.right), z = glm::dot(d, frame.forward);
    a.row(i) << x, z, 1.0;
    b(i) = -(x * x + z * z);
  }
  Eigen::Vector3d s = a.colPivHouseholderQr().solve(b);
  centre = {-s(0) / 2, -s(1) / 2};
  double squared = centre.x * centre.x + centre.y * centre.y - s(2);
  if (!(squared > 0.0) || !std::isfinite(squared)) return false;
  radius = std::sqrt(squared);
  double sum = 0.0;
  for (const auto& p : points) {
    glm::dvec3 d = p - frame.centre;
    double x = glm::dot(d, frame.right) - centre.x, z = glm::dot(d, frame.forward) - centre.y;
    double e = std::hypot(x, z) - radius;
    sum += e * e;
  }
  rms = std::sqrt(sum / static_cast<double>(points.size()));
  return true;
}

double extent(const std::vector<glm::dvec3>& points) {
  glm::dvec3 lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return glm::length(hi - lo);
}

Projection fit_cylinder(const ProjectionFitInput& input) {
  Projection base = fit_frame(input);
  double size = extent(input.positions);
  // The axis may lean forward or back (a tilted head); search its pitch about `right`.
  Projection best;
  double best_rms = std::numeric_limits<double>::infinity();
  for (int step = -30; step <= 30; ++step) {
    double pitch = step * (M_PI / 180.0);
    Projection frame = base;
    frame.up = std::cos(pitch) * base.up + std::sin(pitch) * base.forward;
    frame.forward = glm::cross(frame.right, frame.up);
    glm::dvec2 c;
    double radius, rms;
    if (!fit_circle(frame, input.positions, c, radius, rms)) continue;
    if (radius > 100.0 * size || c.y > 0.0) continue;  // flat, or curved the wrong way
    if (rms < best_rms) {
      best_rms = rms;
      best = frame;
      best.centre = frame.centre + c.x * frame.right + c.y * frame.forward;
      best.radii = {radius, radius, radius};
    }
  }
  if (!std::isfinite(best_rms))
    throw DataError("cannot fit a cylinder to the markers (they are flat or curve inwards); use a planar projection");
  // A cylinder must explain the markers' curvature: on a flat layout it would only add distortion.
  double plane_sum = 0.0;
  for (const auto& p : input.positions) plane_sum += std::pow(glm::dot(p - base.centre, base.forward), 2);
  double plane_rms = std::sqrt(plane_sum / static_cast<double>(input.positions.size()));
  if (best_rms > 0.5 * plane_rms)
    throw DataError(
        "the markers are too flat for a cylinder (it fits no better than their plane); use a planar projection");
  best.type = ProjectionType::cylindrical;
  best.rms_residual = best_rms;
  // Re-centre the axis point at the markers' mean height so v = 0 is mid-face.
  glm::dvec3 mean = centroid(input.positions);
  best.centre += glm::dot(mean - best.centre, best.up) * best.up;
  return best;
}

// Axis-aligned ellipsoid A x² + B y² + C z² + D x + E y + F z = 1 in the frame, by least squares with a
// light pull towards a sphere so that a face that covers little of the ellipsoid stays well posed.
Projection fit_ellipsoid(const ProjectionFitInput& input) {
  Projection frame = fit_frame(input);
  size_t n = input.positions.size();
  if (n < 6) throw DataError("an ellipsoidal projection needs at least 6 markers");
  double size = extent(input.positions);
  Eigen::MatrixXd a(n + 3, 6);
  Eigen::VectorXd b(n + 3);
  for (size_t i = 0; i < n; ++i) {
    glm::dvec3 d = (input.positions[i] - frame.centre) / size;
    double x = glm::dot(d, frame.right), y = glm::dot(d, frame.up), z = glm::dot(d, frame.forward);
    a.row(i) << x * x, y * y, z * z, x, y, z;
    b(i) = 1.0;
  }
  const double pull = 1e-4 * std::sqrt(static_cast<double>(n));
  a.row(n) << pull, -pull, 0, 0, 0, 0;
  a.row(n + 1) << 0, pull, -pull, 0, 0, 0;
  a.row(n + 2) << pull, 0, -pull, 0, 0, 0;
  b.tail(3).setZero();
  Eigen::VectorXd s = a.colPivHouseholderQr().solve(b);
  if (!(s(0) > 0 && s(1) > 0 && s(2) > 0))
    throw DataError("cannot fit an ellipsoid to the markers (saddle-shaped layout); use another projection");
  glm::dvec3 c(-s(3) / (2 * s(0)), -s(4) / (2 * s(1)), -s(5) / (2 * s(2)));
  double g = 1.0 + s(3) * s(3) / (4 * s(0)) + s(4) * s(4) / (4 * s(1)) + s(5) * s(5) / (4 * s(2));
  if (!(g > 0)) throw DataError("cannot fit an ellipsoid to the markers");
  Projection result = frame;
  result.type = ProjectionType::ellipsoidal;
  result.radii = glm::dvec3(std::sqrt(g / s(0)), std::sqrt(g / s(1)), std::sqrt(g / s(2))) * size;
  result.centre = frame.centre + size * (c.x * frame.right + c.y * frame.up + c.z * frame.forward);
  if (glm::dot(frame.centre - result.centre, frame.forward) <= 0.0)
    throw DataError("the fitted ellipsoid's centre is in front of the face; use another projection");
  const double largest = std::max({result.radii.x, result.radii.y, result.radii.z});
  if (!(largest <= 100.0 * size))
    throw DataError(fmt::format(
        "the fitted ellipsoid is {:.3g} times the markers' extent: they curve too little for an ellipsoid; use a "
        "planar or cylindrical projection",
        largest / size));
  double sum = 0.0;
  for (const auto& p : input.positions) {
    glm::dvec3 d = p - result.centre;
    glm::dvec3 scaled(glm::dot(d, result.right) / result.radii.x, glm::dot(d, result.up) / result.radii.y,
                      glm::dot(d, result.forward) / result.radii.z);
    double r = glm::length(scaled);
    double e = (r - 1.0) * glm::length(d) / r;  // radial distance to the surface
    sum += e * e;
  }
  result.rms_residual = std::sqrt(sum / static_cast<double>(n));
  return result;
}

Projection fit_plane(const ProjectionFitInput& input) {
  Projection result = fit_frame(input);
  result.type = ProjectionType::planar;
  double sum = 0.0;
  for (const auto& p : input.positions) {
    double e = glm::dot(p - result.centre, result.forward);
    sum += e * e;
  }
  result.rms_residual = std::sqrt(sum / static_cast<double>(input.positions.size()));
  return result;
}

// The markers must spread over the face in both directions, seen along their mean normal: laid along one
// line (all on the midline, say) every projection squashes them or turns on a guessed axis, and the
// triangulation is slivers.
void check_spread(const ProjectionFitInput& input) {
  glm::dvec3 normal(0.0);
  for (const auto& n : input.normals) normal += n;
  if (glm::length(normal) == 0.0) return;  // fit_frame names this case
  normal = glm::normalize(normal);
  const glm::dvec3 mean = centroid(input.positions);
  glm::dvec3 a = glm::cross(normal, std::abs(normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
  a = glm::normalize(a);
  const glm::dvec3 b = glm::cross(normal, a);
  double xx = 0.0, xy = 0.0, yy = 0.0;
  for (const auto& p : input.positions) {
    const double x = glm::dot(p - mean, a), y = glm::dot(p - mean, b);
    xx += x * x;
    xy += x * y;
    yy += y * y;
  }
  const double half_trace = 0.5 * (xx + yy), root = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  const double along = std::sqrt(std::max(half_trace + root, 0.0)),
               across = std::sqrt(std::max(half_trace - root, 0.0));
  if (!(across >= 0.05 * along))
    throw DataError(fmt::format(
        "the markers lie along one line across the face (seen from the front, their spread across it is {:.2g} of "
        "their spread along it): a projection needs markers over the face's width and height, not only on the "
        "midline",
        along > 0.0 ? across / along : 0.0));
}

void check_input(const ProjectionFitInput& input) {
  if (input.positions.size() < 3) throw DataError("a projection needs at least 3 markers");
  if (input.normals.size() != input.positions.size()) throw std::logic_error("one normal per marker expected");
  if (extent(input.positions) <= 0.0) throw DataError("all markers are at the same position");
  check_spread(input);
}

}  // namespace

double projection_distortion(const Projection& projection, const std::vector<glm::dvec3>& positions) {
  const size_t neighbours = std::min<size_t>(6, positions.size() - 1);
  std::vector<double> logs;
  for (size_t i = 0; i < positions.size(); ++i) {
    std::vector<std::pair<double, size_t>> by_distance;
    for (size_t j = 0; j < positions.size(); ++j)
      if (j != i) by_distance.push_back({glm::length(positions[j] - positions[i]), j});
    std::partial_sort(by_distance.begin(), by_distance.begin() + neighbours, by_distance.end());
    glm::dvec2 ui = projection.project(positions[i]);
    for (size_t k = 0; k < neighbours; ++k) {
      auto [length, j] = by_distance[k];
      double domain = glm::length(projection.project(positions[j]) - ui);
      if (length > 0.0 && domain > 0.0) logs.push_back(std::log(domain / length));
    }
  }
  if (logs.empty()) return 0.0;
  double mean = std::accumulate(logs.begin(), logs.end(), 0.0) / static_cast<double>(logs.size());
  double sum = 0.0;
  for (double l : logs) sum += (l - mean) * (l - mean);
  return std::sqrt(sum / static_cast<double>(logs.size()));
}

Expected<Projection> fit_projection(ProjectionType type, const ProjectionFitInput& input) {
  return catch_data_errors([&] {
    check_input(input);
    Projection result = type == ProjectionType::cylindrical   ? fit_cylinder(input)
                        : type == ProjectionType::ellipsoidal ? fit_ellipsoid(input)
                                                              : fit_plane(input);
    result.distortion = projection_distortion(result, input.positions);
    return result;
  });
}

Expected<AutoProjection> fit_auto_projection(const ProjectionFitInput& input) {
  AutoProjection result;
  const Projection* best = nullptr;
  for (auto type : {ProjectionType::cylindrical, ProjectionType::ellipsoidal, ProjectionType::planar})
    result.candidates.push_back({type, fit_projection(type, input)});
  for (const auto& [type, fit] : result.candidates)
    if (fit && (!best || fit->distortion < best->distortion)) best = &fit.value();
  if (!best) return result.candidates.back().second.error();
  result.chosen = *best;
  return result;
}

}  // namespace facewarp
