// A take whose markers have names and places of their own, paired with the scene's markers: its neutral
// layout in the scene's units and axes, the pairs that names give (the scene's name table, then equal
// names, case and subject prefix ignored) and those that places give (geometry/marker_matching.h), with
// each pair's distance, the take markers left unpaired, and the name table and stable markers they imply.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "app/scene.h"
#include "geometry/bvh.h"
#include "geometry/marker_matching.h"
#include "geometry/trc.h"

namespace facewarp {

struct TakeMatchRow {
  std::string take;   // the take marker
  std::string scene;  // the scene marker it drives; empty: unpaired
  // Paired: between the take marker's aligned place and its scene marker; unpaired: to the nearest scene
  // marker (scene units). NaN where the marker is not measured at the neutral frame.
  double distance = 0.0;
  bool by_name = false;  // by the name table or an equal name
  bool measured = true;  // at the neutral frame
};

struct TakeMatch {
  std::vector<TakeMatchRow> rows;   // one per take marker, in take order
  std::vector<glm::dvec3> aligned;  // per take marker: its neutral place aligned onto the scene (NaN: unmeasured)
  std::vector<glm::dvec3>
      neutral;                     // per take marker: its neutral place in the scene's units and axes (NaN: unmeasured)
  SimilarityTransform similarity;  // the alignment's similarity part (neutral → scene)
  int neutral_frame = 0;           // the take's frame (index) the layouts were compared at
  int paired = 0, by_name = 0;
  double layout_size = 0.0;  // the take's neutral layout's RMS radius about its centroid, scene units
  double mean_distance = 0.0, worst_distance = 0.0, max_distance = 0.0;
  // The name table that drives the pairs: (take marker, scene marker) where the names differ.
  std::vector<std::array<std::string, 2>> name_table() const;
  // Take markers to stabilise the head with: none when the take's own names give 3 or more (forehead,
  // temple, nose bridge), else those paired with scene markers whose names do.
  std::vector<std::string> stable_markers;
  // "38 of 41 take markers paired (1 by name, 37 by place; 3.1 mm mean, 7.9 mm at worst); unpaired: …".
  std::string summary(const std::string& units) const;
};

// scene_markers: the scene's markers on its mesh (scene order). The take as read (load_take): it is
// converted to the scene's units and the take's axis convention (animation_axes) here. The neutral frame
// is the scene's retargeting neutral frame when it falls in the take, else its first. Fails where the
// matching does (fewer than 4 measured markers, say) or the take's units are unknown.
Expected<TakeMatch> match_take(const Scene& scene, const MarkerTake& take, std::span<const glm::dvec3> scene_markers,
                               const MarkerMatchOptions& options = {});

// Where the take's markers are on the head `surface` holds (the scene's skin). First the neutral layout
// mapped by the matching's similarity, refined by rounds of similarity fits to its closest points on the
// surface (those farther than 3× the median left out of a round). Markers that then lie on the skin (RMS
// within `own_face_residual` of the pairing limit) are a capture of this very face: each is put where it
// is. Otherwise the performer is someone else, whose face a similarity does not fit, and each marker is
// put where the matching's non-rigid alignment to the scene's markers (placed on this face from its
// landmarks) carries it. NaN for markers not measured at the neutral frame.
constexpr double own_face_residual = 0.1;
struct TakePlacement {
  std::vector<glm::dvec3> places;
  double residual = 0.0;  // RMS distance of the rigidly fitted layout from the surface, scene units
  bool own_face = false;
};
TakePlacement place_take_on_surface(const TakeMatch& match, const TriangleBvh& surface);

}  // namespace facewarp
