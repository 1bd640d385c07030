// Marker matching: each start is refined by rounds of a clamped one-to-one assignment and a fit of the
// take's layout to the assigned scene markers (the template fit: similarity, then its RBF correction),
// whose smoothness anneals from near-affine to the chosen one while the clamp tightens to the pairing
// limit, so that early rounds pull the layouts together and late ones settle each pair.
#include "geometry/marker_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include <fmt/format.h>
#include <glm/geometric.hpp>

namespace facewarp {
namespace {

bool is_finite(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

glm::dvec3 centroid(std::span<const glm::dvec3> points) {
  glm::dvec3 sum(0.0);
  for (const auto& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

double rms_radius(std::span<const glm::dvec3> points, const glm::dvec3& centre) {
  double sum = 0.0;
  for (const auto& p : points) sum += glm::dot(p - centre, p - centre);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

double median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

// One alignment followed to its end: per take marker its scene marker (or -1), its aligned place, and
// the assignment's cost (clamped distances).
struct Alignment {
  std::vector<int> scene_of;
  std::vector<glm::dvec3> aligned;
  SimilarityTransform similarity;
  double cost = std::numeric_limits<double>::infinity();
};

}  // namespace

std::vector<int> minimum_cost_assignment(std::span<const double> cost, int rows, int columns) {
  if (rows == 0 || columns == 0) return std::vector<int>(static_cast<size_t>(rows), -1);
  if (rows > columns) {  // Assign the columns to the rows instead.
    std::vector<double> transposed(cost.size());
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c)
        transposed[static_cast<size_t>(c) * rows + r] = cost[static_cast<size_t>(r) * columns + c];
    std::vector<int> row_of = minimum_cost_assignment(transposed, columns, rows);
    std::vector<int> column_of(static_cast<size_t>(rows), -1);
    for (int c = 0; c < columns; ++c) column_of[static_cast<size_t>(row_of[c])] = c;
    return column_of;
  }
  // Potentials u (rows), v (columns); p[j]: the row assigned to column j (1-based, 0 = none).
  const double infinity = std::numeric_limits<double>::infinity();
  const auto n = static_cast<size_t>(rows), m = static_cast<size_t>(columns);
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), least(m + 1);
  std::vector<size_t> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (size_t i = 1; i <= n; ++i) {
    p[0] = i;
    size_t j0 = 0;
    std::fill(least.begin(), least.end(), infinity);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const size_t i0 = p[j0];
      double delta = infinity;
      size_t j1 = 0;
      for (size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
        if (reduced < least[j]) {
          least[j] = reduced;
          way[j] = j0;
        }
        if (least[j] < delta) {
          delta = least[j];
          j1 = j;
        }
      }
      for (size_t j = 0; j <= m; ++j)
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          least[j] -= delta;
        }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> column_of(n, -1);
  for (size_t j = 1; j <= m; ++j)
    if (p[j] != 0) column_of[p[j] - 1] = static_cast<int>(j - 1);
  return column_of;
}

Expected<MarkerMatch> match_markers_by_place(std::span<const glm::dvec3> take_neutral,
                                             std::span<const glm::dvec3> scene_markers,
                                             std::span<const std::array<int, 2>> named_pairs,
                                             const MarkerMatchOptions& options) {
  return catch_data_errors([&] {
    const int take_count = static_cast<int>(take_neutral.size()), scene_count = static_cast<int>(scene_markers.size());
    if (take_count < 4 || scene_count < 4)
      throw DataError(fmt::format("marker matching: {} take and {} scene markers given, at least 4 of each are needed",
                                  take_count, scene_count));
    for (int t = 0; t < take_count; ++t)
      if (!is_finite(take_neutral[t]))
        throw DataError(fmt::format("marker matching: take marker {} is not finite at the neutral frame", t));
    for (int s = 0; s < scene_count; ++s)
      if (!is_finite(scene_markers[s]))
        throw DataError(fmt::format("marker matching: scene marker {} is not finite", s));
    if (!(options.smoothness > 0.0) || !std::isfinite(options.smoothness) || options.rounds < 1 ||
        !(options.max_distance >= 0.0))
      throw DataError("marker matching: the smoothness must be positive, the rounds at least 1 and the limit >= 0");
    std::vector<int> named_scene_of(static_cast<size_t>(take_count), -1);
    std::vector<char> scene_named(static_cast<size_t>(scene_count), 0);
    for (const auto& [t, s] : named_pairs) {
      if (t < 0 || t >= take_count || s < 0 || s >= scene_count)
        throw DataError(fmt::format("marker matching: the named pair ({}, {}) is out of range", t, s));
      if (named_scene_of[t] >= 0 || scene_named[s])
        throw DataError(fmt::format("marker matching: take marker {} or scene marker {} is named twice", t, s));
      named_scene_of[t] = s;
      scene_named[s] = 1;
    }

    MarkerMatch match;
    {
      std::vector<double> spacing;
      for (int a = 0; a < scene_count; ++a) {
        double nearest = std::numeric_limits<double>::infinity();
        for (int b = 0; b < scene_count; ++b)
          if (a != b) nearest = std::min(nearest, glm::distance(scene_markers[a], scene_markers[b]));
        spacing.push_back(nearest);
      }
      match.max_distance = options.max_distance > 0.0 ? options.max_distance : 0.6 * median(spacing);
    }
    if (!(match.max_distance > 0.0)) throw DataError("marker matching: the scene's markers coincide");
    std::vector<int> free_take, free_scene;
    for (int t = 0; t < take_count; ++t)
      if (named_scene_of[t] < 0) free_take.push_back(t);
    for (int s = 0; s < scene_count; ++s)
      if (!scene_named[s]) free_scene.push_back(s);

    // The free take markers assigned one to one, distances clamped at `clamp` (beyond it, a pair costs
    // what leaving the marker unpaired does, and is dropped).
    auto assign = [&](const std::vector<glm::dvec3>& aligned, double clamp, std::vector<int>& scene_of) {
      scene_of = named_scene_of;
      const int rows = static_cast<int>(free_take.size()), columns = static_cast<int>(free_scene.size());
      std::vector<double> cost(static_cast<size_t>(rows) * columns);
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < columns; ++c)
          cost[static_cast<size_t>(r) * columns + c] =
              std::min(clamp, glm::distance(aligned[free_take[r]], scene_markers[free_scene[c]]));
      const std::vector<int> column_of = minimum_cost_assignment(cost, rows, columns);
      double total = 0.0;
      for (int r = 0; r < rows; ++r) {
        const int c = column_of[r];
        const double d = c < 0 ? clamp : cost[static_cast<size_t>(r) * columns + c];
        total += d;
        if (c >= 0 && d < clamp) scene_of[free_take[r]] = free_scene[c];
      }
      return total;
    };
    // The map of the take's layout onto the scene markers it is paired with, within `clamp` of them (a
    // named pair farther off is kept, but does not bend the map).
    auto fit = [&](const std::vector<int>& scene_of, double smoothness, double clamp, Alignment& alignment) {
      std::vector<glm::dvec3> from, to;
      for (int t = 0; t < take_count; ++t)
        if (scene_of[t] >= 0 && glm::distance(alignment.aligned[t], scene_markers[scene_of[t]]) < clamp) {
          from.push_back(take_neutral[t]);
          to.push_back(scene_markers[scene_of[t]]);
        }
      if (from.size() < 3) return;
      auto fitted = fit_template(from, to, take_neutral, {.smoothness = smoothness, .non_rigid = from.size() >= 6});
      if (!fitted) fitted = fit_template(from, to, take_neutral, {.non_rigid = false});
      if (!fitted) return;  // collinear pairs: keep the alignment as it is
      alignment.aligned = fitted->markers;
      alignment.similarity = fitted->similarity;
    };
    auto refine = [&](const SimilarityTransform& start) {
      Alignment alignment;
      alignment.similarity = start;
      for (const auto& p : take_neutral) alignment.aligned.push_back(start.apply(p));
      for (int round = 0; round < options.rounds; ++round) {
        const double progress = options.rounds > 1 ? static_cast<double>(round) / (options.rounds - 1) : 1.0;
        const double clamp = match.max_distance * (1.0 + 3.0 * (1.0 - progress));
        const double smoothness = options.smoothness * std::pow(30.0, 1.0 - progress);
        assign(alignment.aligned, clamp, alignment.scene_of);
        fit(alignment.scene_of, smoothness, clamp, alignment);
      }
      alignment.cost = assign(alignment.aligned, match.max_distance, alignment.scene_of);
      return alignment;
    };

    std::vector<SimilarityTransform> starts;
    if (named_pairs.size() >= 3) {
      std::vector<glm::dvec3> from, to;
      for (const auto& [t, s] : named_pairs) {
        from.push_back(take_neutral[t]);
        to.push_back(scene_markers[s]);
      }
      if (auto named = best_similarity_transform(from, to)) starts.push_back(*named);
    }
    {
      const glm::dvec3 take_centre = centroid(take_neutral), scene_centre = centroid(scene_markers);
      const double take_size = rms_radius(take_neutral, take_centre);
      const double scene_size = rms_radius(scene_markers, scene_centre);
      if (!(take_size > 0.0)) throw DataError("marker matching: the take's markers coincide at the neutral frame");
      for (double factor : {0.7, 0.85, 1.0, 1.2}) {
        SimilarityTransform start;
        start.scale = factor * scene_size / take_size;
        start.translation = scene_centre - start.scale * take_centre;
        starts.push_back(start);
      }
    }
    Alignment best;
    for (const auto& start : starts) {
      Alignment alignment = refine(start);
      if (alignment.cost < best.cost) best = std::move(alignment);
    }

    match.aligned = best.aligned;
    match.similarity = best.similarity;
    double sum = 0.0;
    for (int t = 0; t < take_count; ++t) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& s : scene_markers) nearest = std::min(nearest, glm::distance(match.aligned[t], s));
      match.nearest.push_back(nearest);
      const int s = best.scene_of[t];
      if (s < 0) {
        match.unpaired_take.push_back(t);
        continue;
      }
      MarkerPair pair{t, s, glm::distance(match.aligned[t], scene_markers[s]), named_scene_of[t] >= 0};
      sum += pair.distance;
      match.worst_distance = std::max(match.worst_distance, pair.distance);
      match.pairs.push_back(pair);
    }
    if (!match.pairs.empty()) match.mean_distance = sum / static_cast<double>(match.pairs.size());
    return match;
  });
}

}  // namespace facewarp
