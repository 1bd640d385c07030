// The animation stage of a scene: its take read (TRC, C3D or CSV), converted to the scene's units, gaps
// filled, head motion removed and the performer's markers retargeted onto the model when the scene asks
// for it, and matched to the scene's markers (by name, through the scene's name map): marker positions
// ready to drive a deformer frame by frame, with a record of every step for reports and the studio.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/scene.h"
#include "geometry/gap_fill.h"
#include "geometry/head_stabilisation.h"
#include "geometry/retarget.h"
#include "geometry/rigid_transform.h"
#include "geometry/template_fit.h"
#include "geometry/trc.h"

namespace facewarp {

struct SceneAnimation {
  MarkerTake take;                  // what drives the deformer: scene units, one column per scene marker in scene order
  MarkerTake performer;             // every take marker, in scene units, gaps filled and (if asked) stabilised
  std::vector<int> source;          // per scene marker: its performer marker, or -1 (completed by retargeting)
  std::vector<FilledGap> filled;    // what gap filling did, by performer marker
  std::vector<std::string> unused;  // take markers that drive no scene marker
  std::optional<HeadMotion> head_motion;   // with "stabilise": per-frame head transforms, in scene units
  std::optional<RetargetResult> retarget;  // with "retarget": the map and its figures (frames moved into take)
  // Given the scene's rest markers: the take's size or orientation looks wrong for the mesh (units, axes).
  std::vector<std::string> warnings;
  int frame_count() const { return static_cast<int>(take.frames.size()); }
};

// The scene played with another take of its marker set (`take`, by its extension) and another name table
// (`names`, a file: app/name_table.h); an empty path keeps the scene's. Fails naming a file that is not a
// take or a name table that cannot be read.
Expected<bool> use_take(Scene& scene, const std::filesystem::path& take, const std::filesystem::path& names = {});

// Fails when the scene has no animation, the file cannot be read, a name map entry names no take marker,
// a scene marker has no trajectory in the take and is not completed by retargeting (all missing names
// listed), a used marker is never measured, or stabilisation or retargeting fails (naming frame or
// marker). Retargeting needs the model's rest markers: this overload loads the mesh and places them.
Expected<SceneAnimation> load_scene_animation(const Scene& scene);
// The similarity (rotation, translation and scale) that best maps the performer's markers at the take's
// first frame onto the scene markers they drive there: for showing the performer's markers on the model,
// at its scale.
SimilarityTransform performer_to_model(const SceneAnimation& animation);
// A take file as it is (format "trc", "c3d" or "csv").
Expected<MarkerTake> load_take(const std::filesystem::path& path, const std::string& format);
// Which take marker drives each scene marker (the scene's name map first, then equal names): per scene
// marker its take marker or -1, and the take markers that drive none. Fails when the name map names a
// take marker the take does not have (`path` names the take in the message).
struct TakeSources {
  std::vector<int> source;
  std::vector<std::string> unused;
};
Expected<TakeSources> take_sources(const Scene& scene, const std::vector<std::string>& take_names,
                                   const std::filesystem::path& path);
// Per scene marker, whether retargeting completes it (the scene's take does not carry it); empty when the
// scene has no take, does not retarget, or its take cannot be read or carries fewer than 4 markers.
std::vector<bool> markers_the_take_completes(const Scene& scene);
// The take format of a file, by its extension ("trc", "c3d", "csv"); empty when unknown.
std::string take_format(const std::filesystem::path& path);
// Take markers matched to scene markers by name, ignoring case and a subject prefix ("Subject:LBRO"
// matches "lbro"): (take marker, scene marker) pairs, in take order; each scene marker at most once.
std::vector<std::array<std::string, 2>> match_take_names(const std::vector<std::string>& take_names,
                                                         const std::vector<std::string>& scene_names);
// A warning when the take's markers (converted to the scene's units) and the scene's markers differ in
// size by more than 2× (the mesh's units are probably wrong); empty otherwise.
std::string take_units_warning(const SceneAnimation& animation, std::span<const glm::dvec3> scene_markers,
                               const std::string& scene_units);
// A warning when the take's markers at its first frame are turned by more than 45° from the scene's (the
// take is probably in another axis convention: it names the one that would fit); empty otherwise.
std::string take_axes_warning(const SceneAnimation& animation, std::span<const glm::dvec3> scene_markers,
                              const Scene& scene);
// The take's axis convention: the scene's "animation" "axes", else the mesh's.
inline Axes animation_axes(const Scene& scene) {
  return scene.animation_options.axes.value_or(scene.axes);
}
// The same with the scene's markers as placed on the mesh (MarkerSet::positions, scene order).
Expected<SceneAnimation> load_scene_animation(const Scene& scene, std::span<const glm::dvec3> rest_markers);
// The same for a take already read (from `path`, which messages name; a live stream's frames too): units,
// axes, the name table, gap filling, stabilisation and retargeting as the scene says.
Expected<SceneAnimation> prepare_animation(const Scene& scene, MarkerTake take, const std::filesystem::path& path,
                                           std::span<const glm::dvec3> rest_markers);

// One line per filled gap: "marker 'x': frames 10-14 (5) spline" (see describe(FilledGap)).
std::vector<std::string> describe_gaps(const SceneAnimation& animation, const Scene& scene);
// Lines for the head motion removed and the retargeting figures (none when neither was asked for).
std::vector<std::string> describe_clean_up(const SceneAnimation& animation);
// Everything above as JSON: the take, the gaps (marker, frames, method, neighbours), the head motion
// (figures and one rotation and translation per frame) and the retargeting figures.
std::string animation_report_json(const SceneAnimation& animation, const Scene& scene);

}  // namespace facewarp
