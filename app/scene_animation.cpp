// The animation stage: the steps in the order docs/MOCAP.md gives them (units, name map, gap filling,
// head stabilisation, retargeting), each recorded in the SceneAnimation for reports and the studio.
#include "app/scene_animation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/markers.h"
#include "app/name_table.h"
#include "geometry/bvh.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/take_formats.h"
#include "geometry/template_fit.h"

namespace facewarp {
namespace {

// A take frame number as an index, or an error naming the key and the take's range.
Expected<int> frame_index(const std::optional<int>& number, const MarkerTake& take, const std::string& what,
                          const std::filesystem::path& path) {
  if (!number) return 0;
  long long index = static_cast<long long>(*number) - take.first_frame;
  if (index < 0 || index >= static_cast<long long>(take.frames.size()))
    return Error{fmt::format("{}: {} {} is outside the take's frames {}-{}", path.string(), what, *number,
                             take.first_frame, take.first_frame + static_cast<long long>(take.frames.size()) - 1)};
  return static_cast<int>(index);
}

Expected<std::vector<glm::dvec3>> placed_rest_markers(const Scene& scene) {
  auto mesh = load_mesh(scene.resolve(scene.mesh));
  if (!mesh) return mesh.error();
  TriangleBvh bvh(*mesh);
  auto markers = place_markers(scene, *mesh, bvh);
  if (!markers) return markers.error();
  return markers->positions;
}

}  // namespace

Expected<TakeSources> take_sources(const Scene& scene, const std::vector<std::string>& take_names,
                                   const std::filesystem::path& path) {
  // Which take marker drives which scene marker: the name map first, then equal names.
  auto take_index = [&](const std::string& name) {
    auto found = std::find(take_names.begin(), take_names.end(), name);
    return found == take_names.end() ? -1 : static_cast<int>(found - take_names.begin());
  };
  std::map<std::string, std::string> scene_name_of;
  for (const auto& [take_name, scene_name] : scene.animation_options.names) {
    if (take_index(take_name) < 0)
      return Error{
          fmt::format("{}: the scene's name map names take marker '{}', which the take does not have "
                      "(the take has: {})",
                      path.string(), take_name, fmt::join(take_names, ", "))};
    scene_name_of[take_name] = scene_name;
  }
  // Map entries claim their scene markers first; then a take marker outside the map drives the scene
  // marker of its own name, if no entry claimed it.
  TakeSources result;
  std::map<std::string, int> performer_of;
  for (size_t m = 0; m < take_names.size(); ++m)
    if (auto mapped = scene_name_of.find(take_names[m]); mapped != scene_name_of.end())
      performer_of[mapped->second] = static_cast<int>(m);
  for (size_t m = 0; m < take_names.size(); ++m) {
    const std::string& name = take_names[m];
    if (scene_name_of.count(name)) continue;
    if (scene.marker_index(name) >= 0 && !performer_of.count(name))
      performer_of[name] = static_cast<int>(m);
    else
      result.unused.push_back(name);
  }
  for (const auto& marker : scene.markers) {
    auto found = performer_of.find(marker.name);
    result.source.push_back(found == performer_of.end() ? -1 : found->second);
  }
  return result;
}

namespace {

// A take file's marker names, read once per file version: the deformer asks for them at every rebuild (a
// studio edit), and reading a whole take for them would cost as much as making the shell.
std::optional<std::vector<std::string>> take_marker_names(const std::filesystem::path& path,
                                                          const std::string& format) {
  struct Version {
    std::filesystem::path path;
    std::string format;
    std::filesystem::file_time_type written;
    std::uintmax_t size = 0;
    std::optional<std::vector<std::string>> names;
  };
  static std::mutex mutex;
  static std::optional<Version> cached;
  std::error_code error;
  const auto written = std::filesystem::last_write_time(path, error);
  const auto size = error ? 0 : std::filesystem::file_size(path, error);
  if (error) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex);
  if (cached && cached->path == path && cached->format == format && cached->written == written && cached->size == size)
    return cached->names;
  auto take = load_take(path, format);
  cached = Version{path, format, written, size, take ? std::optional(take->names) : std::nullopt};
  return cached->names;
}

}  // namespace

std::vector<bool> markers_the_take_completes(const Scene& scene) {
  if (scene.animation.empty() || !scene.animation_options.retarget) return {};
  const auto path = scene.resolve(scene.animation);
  const auto names = take_marker_names(path, scene.animation_format);
  if (!names) return {};
  auto sources = take_sources(scene, *names, path);
  if (!sources) return {};
  std::vector<bool> completed;
  for (int m : sources->source) completed.push_back(m < 0);
  if (std::count(completed.begin(), completed.end(), false) < 4) return {};
  return completed;
}

SimilarityTransform performer_to_model(const SceneAnimation& animation) {
  std::vector<glm::dvec3> from, to;
  const auto& frames = animation.performer.frames;
  for (size_t i = 0; i < animation.source.size() && !animation.take.frames.empty() && !frames.empty(); ++i) {
    int m = animation.source[i];
    if (m >= 0 && is_measured(frames[0][m])) {
      from.push_back(frames[0][m]);
      to.push_back(animation.take.frames[0][i]);
    }
  }
  auto similarity = best_similarity_transform(from, to);
  if (similarity) return *similarity;
  // Fewer than 3 pairs, or all on a line: the rigid part alone.
  const RigidTransform rigid = best_rigid_transform(from, to);
  SimilarityTransform fallback;
  fallback.rotation = rigid.rotation;
  fallback.translation = rigid.translation;
  return fallback;
}

Expected<MarkerTake> load_take(const std::filesystem::path& path, const std::string& format) {
  const TakeFormat* row = take_format_named(format);
  if (!row)
    return Error{fmt::format("{}: unknown take format '{}' (expected {})", path.string(), format, take_format_names())};
  return row->load(path);
}

std::string take_format(const std::filesystem::path& path) {
  const TakeFormat* row = take_format_of(path);
  return row ? row->name : "";
}

namespace {

std::string name_key(const std::string& name) {
  std::string key = name.substr(name.find_last_of(':') == std::string::npos ? 0 : name.find_last_of(':') + 1);
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
  return key;
}

double spread(std::span<const glm::dvec3> points) {
  glm::dvec3 centre(0.0);
  int count = 0;
  for (const auto& p : points)
    if (is_measured(p)) {
      centre += p;
      ++count;
    }
  if (count < 2) return 0.0;
  centre /= count;
  double sum = 0.0;
  for (const auto& p : points)
    if (is_measured(p)) sum += glm::dot(p - centre, p - centre);
  return std::sqrt(sum / count);
}

}  // namespace

std::vector<std::array<std::string, 2>> match_take_names(const std::vector<std::string>& take_names,
                                                         const std::vector<std::string>& scene_names) {
  std::map<std::string, std::string> scene_by_key;
  for (const auto& name : scene_names) scene_by_key.emplace(name_key(name), name);
  std::vector<std::array<std::string, 2>> pairs;
  std::set<std::string> used;
  for (const auto& take_name : take_names) {
    auto found = scene_by_key.find(name_key(take_name));
    if (found == scene_by_key.end() || !used.insert(found->second).second) continue;
    pairs.push_back({take_name, found->second});
  }
  return pairs;
}

std::string take_units_warning(const SceneAnimation& animation, std::span<const glm::dvec3> scene_markers,
                               const std::string& scene_units) {
  if (animation.performer.frames.empty()) return "";
  double take = spread(animation.performer.frames.front()), scene = spread(scene_markers);
  if (take <= 0.0 || scene <= 0.0) return "";
  double ratio = take / scene;
  if (ratio < 2.0 && ratio > 0.5) return "";
  return fmt::format(
      "the take's markers span {:.2g}x the scene's markers (both in {}): are the mesh's units right? (Setup: units)",
      ratio, scene_units);
}

std::string take_axes_warning(const SceneAnimation& animation, std::span<const glm::dvec3> scene_markers,
                              const Scene& scene) {
  if (animation.performer.frames.empty() || scene_markers.size() != animation.source.size()) return "";
  std::vector<glm::dvec3> from, to;
  const auto& first = animation.performer.frames.front();
  for (size_t s = 0; s < animation.source.size(); ++s)
    if (int m = animation.source[s]; m >= 0 && is_measured(first[static_cast<size_t>(m)])) {
      from.push_back(first[static_cast<size_t>(m)]);
      to.push_back(scene_markers[s]);
    }
  if (from.size() < 4) return "";
  const glm::dmat3 turn = best_rigid_transform(from, to).rotation;
  auto degrees = [](const glm::dmat3& r) { return rotation_degrees(RigidTransform{r, glm::dvec3(0.0)}); };
  const double angle = degrees(turn);
  if (angle < 45.0) return "";
  // The convention that explains the turn best, among the usual ones.
  const Axes current = animation_axes(scene);
  std::optional<Axes> best;
  double best_angle = angle;
  for (const char* up : {"y", "z", "-y", "-z", "x", "-x"})
    for (const char* forward : {"z", "-z", "y", "-y", "x", "-x"}) {
      Axes candidate{*parse_axis(up), *parse_axis(forward)};
      if (glm::abs(candidate.up) == glm::abs(candidate.forward)) continue;
      // A take in `candidate` would be rotated by this instead of by the current conversion.
      const glm::dmat3 change =
          axes_rotation(candidate, scene.axes) * glm::transpose(axes_rotation(current, scene.axes));
      const double residual = degrees(turn * glm::transpose(change));
      if (residual < best_angle - 1e-9) {
        best_angle = residual;
        best = candidate;
      }
    }
  std::string advice =
      best && best_angle < 30.0
          ? fmt::format(
                " It looks {}-up, {}-forward: set \"animation\": {{\"axes\": {{\"up\": \"{}\", \"forward\": "
                "\"{}\"}}}}.",
                to_string(best->up), to_string(best->forward), to_string(best->up), to_string(best->forward))
          : "";
  return fmt::format(
      "the take's markers are turned {:.0f}° from the scene's markers at the first frame: is the take in another "
      "axis convention than the mesh ({}-up)?{}",
      angle, to_string(scene.axes.up), advice);
}

Expected<bool> use_take(Scene& scene, const std::filesystem::path& take, const std::filesystem::path& names) {
  if (!take.empty()) {
    const TakeFormat* format = take_format_of(take);
    if (!format) return Error{fmt::format("{}: not a take ({})", take.string(), take_format_names(true))};
    scene.animation = std::filesystem::absolute(take).string();
    scene.animation_format = format->name;
  }
  if (!names.empty()) {
    auto table = load_name_table(names);
    if (!table) return table.error();
    scene.animation_options.names = std::move(*table);
    scene.animation_options.names_file = std::filesystem::absolute(names).string();
  }
  return true;
}

Expected<SceneAnimation> load_scene_animation(const Scene& scene) {
  if (scene.animation_options.retarget) {
    auto rest = placed_rest_markers(scene);
    if (!rest) return rest.error();
    return load_scene_animation(scene, *rest);
  }
  return load_scene_animation(scene, {});
}

Expected<SceneAnimation> load_scene_animation(const Scene& scene, std::span<const glm::dvec3> rest_markers) {
  if (scene.animation.empty()) return Error{scene.path.string() + ": the scene has no \"animation\""};
  auto path = scene.resolve(scene.animation);
  auto loaded = load_take(path, scene.animation_format);
  if (!loaded) return loaded.error();
  return prepare_animation(scene, std::move(*loaded), path, rest_markers);
}

Expected<SceneAnimation> prepare_animation(const Scene& scene, MarkerTake take, const std::filesystem::path& path,
                                           std::span<const glm::dvec3> rest_markers) {
  const AnimationSpec& spec = scene.animation_options;
  // A sample beyond ±1e9 (in any unit) is a broken value, not a position to bake.
  for (size_t f = 0; f < take.frames.size(); ++f)
    for (size_t m = 0; m < take.frames[f].size(); ++m)
      for (int k = 0; k < 3; ++k)
        if (std::isfinite(take.frames[f][m][k]) && std::abs(take.frames[f][m][k]) > 1e9)
          return Error{fmt::format("{}: frame {}, marker '{}': the value {:.6g} lies beyond \u00b11e9 {}",
                                   path.string(), take.first_frame + static_cast<long long>(f), take.names[m],
                                   take.frames[f][m][k], take.units)};
  SceneAnimation animation;
  animation.performer = std::move(take);
  MarkerTake& performer = animation.performer;
  auto scale = unit_scale(performer.units, scene.units);
  if (!scale) return Error{path.string() + ": " + scale.error().message};
  convert_units(performer, scene.units);
  if (spec.axes && *spec.axes != scene.axes) {
    const glm::dmat3 rotation = axes_rotation(*spec.axes, scene.axes);
    for (auto& frame : performer.frames)
      for (auto& p : frame)
        if (is_measured(p)) p = rotation * p;
  }

  auto sources = take_sources(scene, performer.names, path);
  if (!sources) return sources.error();
  animation.source = std::move(sources->source);
  animation.unused = std::move(sources->unused);
  std::vector<std::string> missing;
  for (size_t s = 0; s < scene.markers.size(); ++s)
    if (animation.source[s] < 0) missing.push_back(scene.markers[s].name);
  if (!missing.empty() && !spec.retarget)
    return Error{fmt::format("{}: {} scene marker(s) have no trajectory in the take: {} (the take has: {})",
                             path.string(), missing.size(), fmt::join(missing, ", "),
                             fmt::join(performer.names, ", "))};

  animation.filled =
      fill_gaps(performer, {.max_spline_gap = spec.max_spline_gap, .rigid_neighbours = spec.rigid_neighbours});
  for (const auto& gap : animation.filled)
    if (gap.method == GapFillMethod::unfillable &&
        std::find(animation.source.begin(), animation.source.end(), gap.gap.marker) != animation.source.end())
      return Error{fmt::format("{}: marker '{}' has no valid sample in the whole take", path.string(),
                               performer.names[static_cast<size_t>(gap.gap.marker)])};

  if (spec.stabilise) {
    std::vector<int> stable;
    for (const auto& name : spec.stabilise->markers) {
      int m = performer.marker_index(name);
      if (m < 0)
        return Error{fmt::format("{}: stable marker '{}' is not in the take (the take has: {})", path.string(), name,
                                 fmt::join(performer.names, ", "))};
      stable.push_back(m);
    }
    if (stable.empty()) {
      stable = default_stable_markers(performer.names);
      if (stable.size() < 3)
        return Error{
            fmt::format("{}: head stabilisation found {} stable marker(s) by name (forehead, temple, nose "
                        "bridge); list at least 3 in \"animation\": {{\"stabilise\": {{\"markers\": […]}}}}",
                        path.string(), stable.size())};
    }
    auto reference = frame_index(spec.stabilise->reference_frame, performer, "stabilise.reference_frame", path);
    if (!reference) return reference.error();
    auto motion = stabilise_head(performer, stable, *reference);
    if (!motion) return Error{path.string() + ": " + motion.error().message};
    animation.head_motion = std::move(*motion);
  }

  animation.take.rate = performer.rate;
  animation.take.units = scene.units;
  animation.take.first_frame = performer.first_frame;
  for (const auto& marker : scene.markers) animation.take.names.push_back(marker.name);
  if (spec.retarget) {
    if (rest_markers.size() != scene.markers.size())
      return Error{fmt::format("{}: retargeting needs the {} scene markers' rest positions, {} given",
                               scene.path.string(), scene.markers.size(), rest_markers.size())};
    std::vector<int> carried_markers, completed_markers;
    std::vector<glm::dvec3> model_rest, completed_rest;
    for (size_t s = 0; s < scene.markers.size(); ++s) {
      (animation.source[s] >= 0 ? carried_markers : completed_markers).push_back(static_cast<int>(s));
      (animation.source[s] >= 0 ? model_rest : completed_rest).push_back(rest_markers[s]);
    }
    std::vector<std::vector<glm::dvec3>> carried(performer.frames.size());
    for (size_t f = 0; f < performer.frames.size(); ++f)
      for (int s : carried_markers) carried[f].push_back(performer.frames[f][static_cast<size_t>(animation.source[s])]);
    auto neutral = frame_index(spec.retarget->neutral_frame, performer, "retarget.neutral_frame", path);
    if (!neutral) return neutral.error();
    auto result = retarget(carried, model_rest, completed_rest,
                           {.neutral_frame_index = *neutral,
                            .kernel = spec.retarget->kernel,
                            .regularization = spec.retarget->regularization});
    if (!result) return Error{path.string() + ": " + result.error().message};
    animation.take.frames.reserve(result->frames.size());
    for (const auto& frame : result->frames) {
      std::vector<glm::dvec3> positions(scene.markers.size());
      for (size_t i = 0; i < carried_markers.size(); ++i) positions[static_cast<size_t>(carried_markers[i])] = frame[i];
      for (size_t i = 0; i < completed_markers.size(); ++i)
        positions[static_cast<size_t>(completed_markers[i])] = frame[carried_markers.size() + i];
      animation.take.frames.push_back(std::move(positions));
    }
    result->frames.clear();
    animation.retarget = std::move(*result);
  } else {
    animation.take.frames.reserve(performer.frames.size());
    for (const auto& frame : performer.frames) {
      std::vector<glm::dvec3> positions;
      positions.reserve(animation.source.size());
      for (int m : animation.source) positions.push_back(frame[static_cast<size_t>(m)]);
      animation.take.frames.push_back(std::move(positions));
    }
  }
  if (rest_markers.size() == scene.markers.size()) {
    // Retargeting maps the performer's layout onto the scene's, scale included: a size difference is
    // the performer's, not the units'.
    if (std::string warning = spec.retarget ? std::string() : take_units_warning(animation, rest_markers, scene.units);
        !warning.empty())
      animation.warnings.push_back(warning);
    if (auto warning = take_axes_warning(animation, rest_markers, scene); !warning.empty())
      animation.warnings.push_back(warning);
  }
  return animation;
}

std::vector<std::string> describe_gaps(const SceneAnimation& animation, const Scene&) {
  std::vector<std::string> lines;
  for (const auto& gap : animation.filled)
    lines.push_back(describe(gap, animation.performer.names, animation.performer.first_frame));
  return lines;
}

std::vector<std::string> describe_clean_up(const SceneAnimation& animation) {
  std::vector<std::string> lines;
  for (const auto& warning : animation.performer.warnings) lines.push_back("warning: the take: " + warning);
  for (const auto& warning : animation.warnings) lines.push_back("warning: " + warning);
  const std::string& units = animation.take.units;
  if (const auto& motion = animation.head_motion) {
    std::vector<std::string> names;
    for (int m : motion->stable_markers) names.push_back(animation.performer.names[static_cast<size_t>(m)]);
    lines.push_back(fmt::format(
        "head motion removed (stable markers {}; reference frame {}): translation max {:.4g} {} mean {:.4g} {}, "
        "rotation max {:.3g}° mean {:.3g}°; stable markers within {:.3g} {} of rigid (worst at frame {})",
        fmt::join(names, ", "), animation.performer.first_frame + motion->reference_frame_index,
        motion->max_translation, units, motion->mean_translation, units, motion->max_rotation_degrees,
        motion->mean_rotation_degrees, motion->max_stable_residual, units,
        animation.performer.first_frame + motion->max_stable_residual_frame_index));
  }
  if (const auto& result = animation.retarget) {
    int carried =
        static_cast<int>(std::count_if(animation.source.begin(), animation.source.end(), [](int m) { return m >= 0; }));
    lines.push_back(fmt::format(
        "retargeted {} take markers onto the model ({} more scene markers follow them): the map leaves the neutral "
        "layout mean {:.3g} max {:.3g} {} off the model's, kept as offsets (best affine map alone: mean {:.3g} max "
        "{:.3g} {})",
        carried, animation.source.size() - static_cast<size_t>(carried), result->neutral_mean_distance,
        result->neutral_max_distance, units, result->affine_mean_distance, result->affine_max_distance, units));
  }
  return lines;
}

std::string animation_report_json(const SceneAnimation& animation, const Scene& scene) {
  using nlohmann::json;
  const MarkerTake& performer = animation.performer;
  json gaps = json::array();
  for (const auto& filled : animation.filled) {
    json neighbours = json::array();
    for (int n : filled.neighbours) neighbours.push_back(performer.names[static_cast<size_t>(n)]);
    gaps.push_back({{"marker", performer.names[static_cast<size_t>(filled.gap.marker)]},
                    {"first_frame", performer.first_frame + filled.gap.first_frame_index},
                    {"frames", filled.gap.frame_count},
                    {"method", to_string(filled.method)},
                    {"neighbours", neighbours}});
  }
  json sources = json::object();
  for (size_t s = 0; s < scene.markers.size() && s < animation.source.size(); ++s)
    sources[scene.markers[s].name] =
        animation.source[s] >= 0 ? json(performer.names[static_cast<size_t>(animation.source[s])]) : json(nullptr);
  json report = {{"take", scene.resolve(scene.animation).string()},
                 {"frames", animation.frame_count()},
                 {"first_frame", animation.take.first_frame},
                 {"rate", animation.take.rate},
                 {"units", animation.take.units},
                 {"scene_marker_sources", sources},
                 {"unused_take_markers", animation.unused},
                 {"gaps", gaps}};
  if (const auto& motion = animation.head_motion) {
    json stable = json::array();
    for (int m : motion->stable_markers) stable.push_back(performer.names[static_cast<size_t>(m)]);
    json frames = json::array();
    for (const auto& head : motion->head) {
      const glm::dmat3& r = head.rotation;
      frames.push_back(
          {{"rotation", {{r[0][0], r[1][0], r[2][0]}, {r[0][1], r[1][1], r[2][1]}, {r[0][2], r[1][2], r[2][2]}}},
           {"translation", {head.translation.x, head.translation.y, head.translation.z}}});
    }
    report["head_motion"] = {{"stable_markers", stable},
                             {"reference_frame", performer.first_frame + motion->reference_frame_index},
                             {"max_translation", motion->max_translation},
                             {"mean_translation", motion->mean_translation},
                             {"max_rotation_degrees", motion->max_rotation_degrees},
                             {"mean_rotation_degrees", motion->mean_rotation_degrees},
                             {"max_stable_residual", motion->max_stable_residual},
                             {"per_frame", frames}};
  }
  if (const auto& result = animation.retarget)
    report["retarget"] = {{"neutral_mean_distance", result->neutral_mean_distance},
                          {"neutral_max_distance", result->neutral_max_distance},
                          {"affine_mean_distance", result->affine_mean_distance},
                          {"affine_max_distance", result->affine_max_distance}};
  // "format" and "version" first, then the figures.
  nlohmann::ordered_json document = {{"format", "facewarp-take-report"}, {"version", 1}};
  for (const auto& [key, value] : report.items()) document[key] = value;
  return document.dump(1) + "\n";
}

}  // namespace facewarp
