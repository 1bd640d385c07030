// Pairing a take's markers with a scene's by where they are, for marker sets whose names and places are
// not the scene's own (every capture studio's are). The take's neutral layout is aligned to the scene's
// markers, a similarity and then the smooth non-rigid correction of the template fit, alternated with a
// one-to-one assignment of take markers to scene markers (Hungarian, on the aligned distances); pairs
// given by name are kept throughout, and pairs left farther apart than a limit stay unpaired.
#pragma once

#include <array>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/template_fit.h"

namespace facewarp {

struct MarkerMatchOptions {
  // A take marker whose aligned place lies farther than this from every free scene marker stays unpaired
  // (scene units); 0: 0.6 × the median distance from a scene marker to its nearest neighbour, so that a
  // take marker is paired only with a scene marker that is nearer to it than to the scene marker's
  // neighbours.
  double max_distance = 0.0;
  // Rounds of assignment and fit; the non-rigid correction's smoothness (TemplateFitOptions) falls from
  // a near-affine map to `smoothness` over them.
  int rounds = 8;
  double smoothness = 1.0;
};

struct MarkerPair {
  int take = -1, scene = -1;
  double distance = 0.0;  // between the take marker's aligned place and the scene marker, scene units
  bool by_name = false;   // given (equal names), not found by place
  bool operator==(const MarkerPair&) const = default;
};

struct MarkerMatch {
  std::vector<MarkerPair> pairs;    // in take order
  std::vector<int> unpaired_take;   // take markers with no pair, ascending
  std::vector<double> nearest;      // per take marker: distance from its aligned place to the nearest scene marker
  std::vector<glm::dvec3> aligned;  // per take marker: its neutral place aligned onto the scene's markers
  SimilarityTransform similarity;   // the alignment's similarity part
  double max_distance = 0.0;        // the limit used
  double mean_distance = 0.0, worst_distance = 0.0;  // over the pairs
};

// take_neutral: the take's markers at its neutral frame, in the scene's units and axes (finite);
// scene_markers: the scene's markers on its mesh; named_pairs: (take, scene) index pairs fixed by name.
// The first alignment is the similarity of the named pairs when there are at least 3 (not collinear),
// otherwise the one that matches the two layouts' centroids and sizes (their axes are taken to agree:
// the scene's axis convention has been applied); several starting scales are tried and the alignment
// whose assignment is cheapest kept. Fails, naming the problem, for fewer than 4 markers on either
// side, a take marker out of range or not finite, or an index given twice in named_pairs.
Expected<MarkerMatch> match_markers_by_place(std::span<const glm::dvec3> take_neutral,
                                             std::span<const glm::dvec3> scene_markers,
                                             std::span<const std::array<int, 2>> named_pairs,
                                             const MarkerMatchOptions& options = {});

// The minimum-cost one-to-one assignment of rows to columns (Hungarian method, O(n² m)): cost is
// row-major, rows × columns; the result gives each row its column, or -1 where there are more rows than
// columns and the row is left out.
std::vector<int> minimum_cost_assignment(std::span<const double> cost, int rows, int columns);

}  // namespace facewarp
