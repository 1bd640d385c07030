// Take matching: the names are tried first (they are what a rigger typed or the capture software kept),
// then the take's layout is aligned to the scene's and the rest paired by place.
#include "app/take_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "app/scene_animation.h"
#include "geometry/axes.h"
#include "geometry/head_stabilisation.h"

namespace facewarp {

std::vector<std::array<std::string, 2>> TakeMatch::name_table() const {
  std::vector<std::array<std::string, 2>> table;
  for (const auto& row : rows)
    if (!row.scene.empty() && row.scene != row.take) table.push_back({row.take, row.scene});
  return table;
}

std::string TakeMatch::summary(const std::string& units) const {
  std::string text = fmt::format("{} of {} take markers paired ({} by name, {} by place", paired, rows.size(), by_name,
                                 paired - by_name);
  if (paired > by_name)
    text += fmt::format("; {} apart on average, {} at worst", length_text(mean_distance, units),
                        length_text(worst_distance, units));
  text += ")";
  std::vector<std::string> unpaired;
  for (const auto& row : rows)
    if (row.scene.empty())
      unpaired.push_back(row.measured ? fmt::format("{} ({} from the nearest scene marker)", row.take,
                                                    length_text(row.distance, units))
                                      : fmt::format("{} (not measured at the neutral frame)", row.take));
  if (!unpaired.empty())
    text += fmt::format("; unpaired (farther than {} from a free scene marker): {}", length_text(max_distance, units),
                        fmt::join(unpaired, ", "));
  return text;
}

Expected<TakeMatch> match_take(const Scene& scene, const MarkerTake& take, std::span<const glm::dvec3> scene_markers,
                               const MarkerMatchOptions& options) {
  if (take.frames.empty()) return Error{"the take has no frames"};
  if (scene_markers.size() != scene.markers.size())
    return Error{fmt::format("take matching: {} scene marker positions for {} markers", scene_markers.size(),
                             scene.markers.size())};
  auto scale = unit_scale(take.units, scene.units);
  if (!scale) return scale.error();
  const glm::dmat3 rotation = axes_rotation(animation_axes(scene), scene.axes);

  TakeMatch match;
  const auto& retarget = scene.animation_options.retarget;
  if (retarget && retarget->neutral_frame) {
    const long long index = static_cast<long long>(*retarget->neutral_frame) - take.first_frame;
    if (index >= 0 && index < static_cast<long long>(take.frames.size())) match.neutral_frame = static_cast<int>(index);
  }
  const auto& neutral = take.frames[static_cast<size_t>(match.neutral_frame)];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<int> measured;  // take marker of each matched point
  std::vector<glm::dvec3> layout;
  for (size_t m = 0; m < take.names.size(); ++m) {
    match.rows.push_back({take.names[m], "", nan, false, is_measured(neutral[m])});
    if (!is_measured(neutral[m])) continue;
    measured.push_back(static_cast<int>(m));
    layout.push_back(rotation * (*scale * neutral[m]));
  }

  // Pairs by name: the scene's table first, then equal names, each scene marker once.
  std::vector<int> scene_of(take.names.size(), -1);
  std::set<int> claimed;
  for (const auto& [take_name, scene_name] : scene.animation_options.names) {
    const int t = take.marker_index(take_name), s = scene.marker_index(scene_name);
    if (t >= 0 && s >= 0 && scene_of[t] < 0 && claimed.insert(s).second) scene_of[t] = s;
  }
  std::vector<std::string> free_take_names, scene_names;
  for (size_t m = 0; m < take.names.size(); ++m)
    if (scene_of[m] < 0) free_take_names.push_back(take.names[m]);
  for (size_t s = 0; s < scene.markers.size(); ++s)
    if (!claimed.count(static_cast<int>(s))) scene_names.push_back(scene.markers[s].name);
  for (const auto& [take_name, scene_name] : match_take_names(free_take_names, scene_names))
    scene_of[take.marker_index(take_name)] = scene.marker_index(scene_name);
  std::vector<std::array<int, 2>> named;
  for (size_t i = 0; i < measured.size(); ++i)
    if (scene_of[measured[i]] >= 0) named.push_back({static_cast<int>(i), scene_of[measured[i]]});

  if (!layout.empty()) {
    glm::dvec3 centre(0.0);
    for (const auto& p : layout) centre += p / static_cast<double>(layout.size());
    for (const auto& p : layout)
      match.layout_size += glm::dot(p - centre, p - centre) / static_cast<double>(layout.size());
    match.layout_size = std::sqrt(match.layout_size);
  }
  auto found = match_markers_by_place(layout, scene_markers, named, options);
  if (!found) return Error{"take matching: " + found.error().message};
  match.aligned.assign(take.names.size(), glm::dvec3(nan));
  match.neutral.assign(take.names.size(), glm::dvec3(nan));
  match.similarity = found->similarity;
  for (size_t i = 0; i < measured.size(); ++i) {
    match.aligned[measured[i]] = found->aligned[i];
    match.neutral[measured[i]] = layout[i];
    match.rows[measured[i]].distance = found->nearest[i];
  }
  for (const MarkerPair& pair : found->pairs) {
    TakeMatchRow& row = match.rows[measured[pair.take]];
    row.scene = scene.markers[pair.scene].name;
    row.distance = pair.distance;
    row.by_name = pair.by_name;
    ++match.paired;
    if (pair.by_name) ++match.by_name;
  }
  double sum = 0.0;
  for (const auto& row : match.rows)
    if (!row.scene.empty() && !row.by_name) {
      sum += row.distance;
      match.worst_distance = std::max(match.worst_distance, row.distance);
    }
  if (match.paired > match.by_name) match.mean_distance = sum / (match.paired - match.by_name);
  match.max_distance = found->max_distance;

  if (default_stable_markers(take.names).size() < 3) {
    std::vector<std::string> paired_scene_names;
    for (const auto& row : match.rows) paired_scene_names.push_back(row.scene);
    for (int k : default_stable_markers(paired_scene_names)) match.stable_markers.push_back(match.rows[k].take);
  }
  return match;
}

TakePlacement place_take_on_surface(const TakeMatch& match, const TriangleBvh& surface) {
  std::vector<int> measured;
  std::vector<glm::dvec3> from;
  for (size_t m = 0; m < match.neutral.size(); ++m)
    if (is_measured(match.neutral[m])) {
      measured.push_back(static_cast<int>(m));
      from.push_back(match.neutral[m]);
    }
  SimilarityTransform fit = match.similarity;
  for (int round = 0; round < 12 && from.size() >= 3; ++round) {
    std::vector<glm::dvec3> mapped, closest;
    std::vector<double> distances;
    for (const auto& p : from) {
      mapped.push_back(fit.apply(p));
      closest.push_back(surface.closest_point(mapped.back()).position);
      distances.push_back(glm::distance(mapped.back(), closest.back()));
    }
    std::vector<double> sorted = distances;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = 3.0 * sorted[sorted.size() / 2];
    std::vector<glm::dvec3> kept_from, kept_to;
    for (size_t i = 0; i < from.size(); ++i)
      if (distances[i] <= limit) {
        kept_from.push_back(from[i]);
        kept_to.push_back(closest[i]);
      }
    auto refined = best_similarity_transform(kept_from, kept_to);
    if (!refined) break;
    fit = *refined;
  }
  TakePlacement placement;
  placement.places.assign(match.neutral.size(), glm::dvec3(std::numeric_limits<double>::quiet_NaN()));
  std::vector<glm::dvec3> fitted(match.neutral.size(), placement.places.front());
  double sum = 0.0;
  for (size_t i = 0; i < measured.size(); ++i) {
    const ClosestPoint closest = surface.closest_point(fit.apply(from[i]));
    fitted[measured[i]] = closest.position;
    sum += closest.distance * closest.distance;
  }
  placement.residual = measured.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(measured.size()));
  placement.own_face = placement.residual <= own_face_residual * match.max_distance;
  if (placement.own_face) {
    placement.places = std::move(fitted);
  } else {
    for (int m : measured) placement.places[m] = surface.closest_point(match.aligned[m]).position;
  }
  return placement;
}

}  // namespace facewarp
