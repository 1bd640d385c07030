#include "app/scene_animation.h"

#include <cmath>

#include <fmt/format.h>

#include "geometry/c3d.h"

namespace facewarp {

Expected<SceneAnimation> load_scene_animation(const Scene& scene) {
  if (scene.animation.empty()) return Error{scene.path.string() + ": the scene has no \"animation\""};
  auto path = scene.resolve(scene.animation);
  auto loaded = scene.animation_format == "c3d" ? load_c3d(path) : load_trc(path);
  if (!loaded) return loaded.error();
  MarkerTake& source = *loaded;
  auto scale = unit_scale(source.units, scene.units);
  if (!scale) return Error{path.string() + ": " + scale.error().message};

  std::vector<int> column;
  std::vector<std::string> missing;
  for (const auto& marker : scene.markers) {
    column.push_back(source.marker_index(marker.name));
    if (column.back() < 0) missing.push_back(marker.name);
  }
  if (!missing.empty())
    return Error{fmt::format("{}: {} scene marker(s) have no trajectory in the take: {} (the take has: {})",
                             path.string(), missing.size(), fmt::join(missing, ", "), fmt::join(source.names, ", "))};
  SceneAnimation animation;
  for (const auto& name : source.names)
    if (scene.marker_index(name) < 0) animation.unused.push_back(name);
  animation.take.rate = source.rate;
  animation.take.units = scene.units;
  animation.take.first_frame = source.first_frame;
  for (const auto& marker : scene.markers) animation.take.names.push_back(marker.name);
  animation.take.frames.reserve(source.frames.size());
  for (const auto& frame : source.frames) {
    std::vector<glm::dvec3> positions;
    positions.reserve(column.size());
    for (int c : column) positions.push_back(frame[c] * *scale);
    animation.take.frames.push_back(std::move(positions));
  }
  animation.filled = fill_gaps(animation.take);
  for (const auto& gap : animation.filled)
    if (gap.unfillable)
      return Error{fmt::format("{}: marker '{}' has no valid sample in the whole take", path.string(),
                               scene.markers[gap.marker].name)};
  return animation;
}

std::vector<std::string> describe_gaps(const SceneAnimation& animation, const Scene& scene) {
  std::vector<std::string> lines;
  for (const auto& gap : animation.filled) {
    int first = animation.take.first_frame + gap.first_frame_index;
    lines.push_back(fmt::format("marker '{}': frame{} {}{} {}", scene.markers[gap.marker].name,
                                gap.frame_count > 1 ? "s" : "", first,
                                gap.frame_count > 1 ? fmt::format("-{}", first + gap.frame_count - 1) : "",
                                gap.held ? "held from the nearest sample" : "interpolated"));
  }
  return lines;
}

}  // namespace facewarp
