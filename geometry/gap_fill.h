// Occlusion gaps in marker takes: finding them per marker, and filling them — short gaps by a cubic
// through the measured frames either side, long ones (and those at the ends of the take) by the rigid
// motion of the nearest markers measured in both the gap frame and a reference frame. What was filled,
// how and from which markers is returned as data, for reports and the studio's timeline.
#pragma once

#include <string>
#include <vector>

#include "geometry/trc.h"

namespace facewarp {

// One run of missing samples (any non-finite component) of one marker: frames[first_frame_index ...
// first_frame_index + frame_count - 1].
struct Gap {
  int marker;
  int first_frame_index;
  int frame_count;
  bool operator==(const Gap&) const = default;
};

// Every gap, by marker and then by frame. Throws std::invalid_argument when a frame does not hold one
// sample per marker.
std::vector<Gap> find_gaps(const MarkerTake& take);

struct GapFillOptions {
  // Interior gaps of up to this many frames are filled by the cubic through the two measured frames on
  // either side (exact for cubic motion; where the second frame on a side is missing too, that side
  // gives one and the degree drops). Longer gaps, and gaps at either end of the take, are filled rigidly.
  int max_spline_gap = 10;
  // How many of the nearest markers (by distance at the reference frame, at least 3; more are added
  // while those are collinear) carry the rigid fill.
  int rigid_neighbours = 4;
};

enum class GapFillMethod {
  spline,      // cubic interpolation in time
  rigid,       // rigid motion of neighbouring markers, blended between the references on either side
  linear,      // an interior gap too long for the spline and with too few neighbours for a rigid fill
  held,        // a gap at an end of the take, too few neighbours: the nearest measured sample is held
  unfillable,  // the marker is never measured; left missing
};
const char* to_string(GapFillMethod method);

struct FilledGap {
  Gap gap;
  GapFillMethod method;
  std::vector<int> neighbours;  // rigid: every marker that carried some frame of the fill, ascending
  bool operator==(const FilledGap&) const = default;
};

// Fills every gap in place and returns what it did, by marker and then by frame. Only measured samples
// support a fill (never samples filled earlier). Throws std::invalid_argument for frames of the wrong
// size or options out of range (max_spline_gap < 0, rigid_neighbours < 3).
std::vector<FilledGap> fill_gaps(MarkerTake& take, const GapFillOptions& options = {});

// "frames 10-14 (5) spline", "frame 3 held", "frames 100-160 (61) rigid from 'a', 'b', 'c'", naming
// markers by `names` (the take's, or the scene's).
std::string describe(const FilledGap& filled, const std::vector<std::string>& names, int first_frame);

}  // namespace facewarp
