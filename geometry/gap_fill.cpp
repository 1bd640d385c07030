// Gap filling. Rigid fill: for a gap frame f and a reference frame r where the marker is measured, the
// k markers nearest to it at r that are measured at both r and f give the rigid motion r → f (Kabsch),
// which carries the marker's position at r to f. An interior gap has a reference on each side and blends
// the two estimates linearly across the gap, so the fill meets the measured samples at both ends; on a
// rigidly moving cluster both estimates are exact and so is the fill.
#include "geometry/gap_fill.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "geometry/rigid_transform.h"

namespace facewarp {
namespace {

void check_frames(const MarkerTake& take, const char* caller) {
  for (size_t f = 0; f < take.frames.size(); ++f)
    if (take.frames[f].size() != take.names.size())
      throw std::invalid_argument(fmt::format("{}: frame index {} has {} samples for {} markers", caller, f,
                                              take.frames[f].size(), take.names.size()));
}

// The polynomial through (nodes[i], values[i]), evaluated at t.
glm::dvec3 lagrange(const std::vector<int>& nodes, const std::vector<glm::dvec3>& values, double t) {
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < nodes.size(); ++i) {
    double weight = 1.0;
    for (size_t j = 0; j < nodes.size(); ++j)
      if (j != i) weight *= (t - nodes[j]) / static_cast<double>(nodes[i] - nodes[j]);
    sum += weight * values[i];
  }
  return sum;
}

// True when the points span at least a plane: the second singular value of the centred points is
// not negligible against the first.
bool spans_a_plane(const std::vector<glm::dvec3>& points) {
  glm::dvec3 centre(0.0);
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    Eigen::Vector3d d(p.x - centre.x, p.y - centre.y, p.z - centre.z);
    scatter += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter, Eigen::EigenvaluesOnly);
  auto values = solver.eigenvalues();  // ascending
  return values(2) > 0.0 && values(1) > 1e-12 * values(2);
}

class RigidFiller {
 public:
  RigidFiller(const MarkerTake& take, const std::vector<std::vector<char>>& measured, int neighbours)
      : take_(take), measured_(measured), neighbours_(neighbours) {}

  // The marker's position at frame f carried from reference frame r, or nothing when fewer than three
  // non-collinear markers are measured at both.
  std::optional<glm::dvec3> estimate(int marker, int f, int r, std::set<int>& used) const {
    const auto& at_r = take_.frames[r];
    std::vector<std::pair<double, int>> candidates;
    for (int n = 0; n < static_cast<int>(at_r.size()); ++n)
      if (n != marker && measured_[f][n] && measured_[r][n])
        candidates.push_back({glm::length(at_r[n] - at_r[marker]), n});
    std::sort(candidates.begin(), candidates.end());
    std::vector<glm::dvec3> from, to;
    std::vector<int> chosen;
    for (const auto& [distance, n] : candidates) {
      from.push_back(at_r[n]);
      to.push_back(take_.frames[f][n]);
      chosen.push_back(n);
      if (static_cast<int>(chosen.size()) >= neighbours_ && spans_a_plane(from)) break;
    }
    if (chosen.size() < 3 || !spans_a_plane(from)) return std::nullopt;
    used.insert(chosen.begin(), chosen.end());
    return best_rigid_transform(from, to).apply(at_r[marker]);
  }

 private:
  const MarkerTake& take_;
  const std::vector<std::vector<char>>& measured_;
  int neighbours_;
};

}  // namespace

const char* to_string(GapFillMethod method) {
  switch (method) {
    case GapFillMethod::spline:
      return "spline";
    case GapFillMethod::rigid:
      return "rigid";
    case GapFillMethod::linear:
      return "linear";
    case GapFillMethod::held:
      return "held";
    case GapFillMethod::unfillable:
      return "unfillable";
  }
  return "?";
}

std::vector<Gap> find_gaps(const MarkerTake& take) {
  check_frames(take, "find_gaps");
  std::vector<Gap> gaps;
  const int frame_count = static_cast<int>(take.frames.size());
  for (size_t m = 0; m < take.names.size(); ++m) {
    for (int start = 0; start < frame_count;) {
      if (is_measured(take.frames[start][m])) {
        ++start;
        continue;
      }
      int end = start;
      while (end < frame_count && !is_measured(take.frames[end][m])) ++end;
      gaps.push_back({static_cast<int>(m), start, end - start});
      start = end;
    }
  }
  return gaps;
}

std::vector<FilledGap> fill_gaps(MarkerTake& take, const GapFillOptions& options) {
  if (options.max_spline_gap < 0 || options.rigid_neighbours < 3)
    throw std::invalid_argument(fmt::format("fill_gaps: max_spline_gap {} must be ≥ 0 and rigid_neighbours {} ≥ 3",
                                            options.max_spline_gap, options.rigid_neighbours));
  std::vector<Gap> gaps = find_gaps(take);
  const int frame_count = static_cast<int>(take.frames.size());
  std::vector<std::vector<char>> measured(take.frames.size());
  for (int f = 0; f < frame_count; ++f)
    for (const auto& p : take.frames[f]) measured[f].push_back(is_measured(p));
  // Estimates are computed from the measured samples only and written after every gap is done.
  const MarkerTake original = take;
  RigidFiller rigid(original, measured, options.rigid_neighbours);

  std::vector<FilledGap> filled;
  for (const Gap& gap : gaps) {
    const int m = gap.marker, start = gap.first_frame_index, end = start + gap.frame_count;
    auto at = [&](int f) -> glm::dvec3& { return take.frames[f][m]; };
    if (gap.frame_count == frame_count) {
      filled.push_back({gap, GapFillMethod::unfillable, {}});
      continue;
    }
    const bool interior = start > 0 && end < frame_count;
    if (interior && gap.frame_count <= options.max_spline_gap) {
      std::vector<int> nodes;
      if (start >= 2 && measured[start - 2][m]) nodes.push_back(start - 2);
      nodes.push_back(start - 1);
      nodes.push_back(end);
      if (end + 1 < frame_count && measured[end + 1][m]) nodes.push_back(end + 1);
      std::vector<glm::dvec3> values;
      for (int node : nodes) values.push_back(original.frames[node][m]);
      for (int f = start; f < end; ++f) at(f) = lagrange(nodes, values, f);
      filled.push_back({gap, GapFillMethod::spline, {}});
      continue;
    }
    // Rigid: every frame needs an estimate from at least one side.
    std::set<int> used;
    std::vector<glm::dvec3> estimates;
    for (int f = start; f < end; ++f) {
      std::optional<glm::dvec3> before, after;
      if (start > 0) before = rigid.estimate(m, f, start - 1, used);
      if (end < frame_count) after = rigid.estimate(m, f, end, used);
      if (before && after) {
        double w = static_cast<double>(f - (start - 1)) / static_cast<double>(end - (start - 1));
        estimates.push_back((1.0 - w) * *before + w * *after);
      } else if (before || after) {
        estimates.push_back(before ? *before : *after);
      } else {
        break;
      }
    }
    if (static_cast<int>(estimates.size()) == gap.frame_count) {
      for (int f = start; f < end; ++f) at(f) = estimates[static_cast<size_t>(f - start)];
      filled.push_back({gap, GapFillMethod::rigid, std::vector<int>(used.begin(), used.end())});
    } else if (interior) {
      const glm::dvec3 a = original.frames[start - 1][m], b = original.frames[end][m];
      for (int f = start; f < end; ++f) {
        double w = static_cast<double>(f - (start - 1)) / static_cast<double>(end - (start - 1));
        at(f) = (1.0 - w) * a + w * b;
      }
      filled.push_back({gap, GapFillMethod::linear, {}});
    } else {
      const glm::dvec3 hold = original.frames[start == 0 ? end : start - 1][m];
      for (int f = start; f < end; ++f) at(f) = hold;
      filled.push_back({gap, GapFillMethod::held, {}});
    }
  }
  return filled;
}

std::string describe(const FilledGap& filled, const std::vector<std::string>& names, int first_frame) {
  const Gap& gap = filled.gap;
  int first = first_frame + gap.first_frame_index;
  std::string frames = gap.frame_count == 1
                           ? fmt::format("frame {}", first)
                           : fmt::format("frames {}-{} ({})", first, first + gap.frame_count - 1, gap.frame_count);
  std::string text = fmt::format(
      "marker '{}': {} {}", names[static_cast<size_t>(gap.marker)], frames,
      filled.method == GapFillMethod::unfillable ? "never measured, left missing" : to_string(filled.method));
  if (!filled.neighbours.empty()) {
    std::vector<std::string> quoted;
    for (int n : filled.neighbours) quoted.push_back("'" + names[static_cast<size_t>(n)] + "'");
    text += fmt::format(" from {}", fmt::join(quoted, ", "));
  }
  return text;
}

}  // namespace facewarp
