// Head stabilisation: the rigid motion of the head, measured per frame on markers that the face's
// expressions barely move (forehead, nose bridge, temples), removed from every marker, and kept as data
// (to put the motion back on a rendered head) with figures of how much was removed.
#pragma once

#include <string>
#include <vector>

#include "geometry/expected.h"
#include "geometry/rigid_transform.h"
#include "geometry/trc.h"

namespace facewarp {

struct HeadMotion {
  int reference_frame_index = 0;  // the frame whose head pose the stabilised take keeps
  std::vector<int> stable_markers;
  // head[f] maps the stable markers at the reference frame onto frame f (least squares, Kabsch); the
  // stabilised take holds head[f]⁻¹ applied to frame f.
  std::vector<RigidTransform> head;
  // How much motion was removed: the stable markers' centroid's displacement from the reference (take
  // units) and the rotation angle of head[f] (degrees), over all frames.
  double max_translation = 0.0, mean_translation = 0.0;
  double max_rotation_degrees = 0.0, mean_rotation_degrees = 0.0;
  // How rigidly the stable markers moved: the largest distance, over frames and stable markers, between
  // a stabilised stable marker and its reference position (take units).
  double max_stable_residual = 0.0;
  int max_stable_residual_frame_index = 0;
};

// Markers whose names (ignoring case, '_', '-', '.' and spaces) contain forehead, temple, nosebridge,
// nosetop or noseroot, in take order.
std::vector<int> default_stable_markers(const std::vector<std::string>& names);

// The rotation angle of a rigid transform, in degrees (0 to 180).
double rotation_degrees(const RigidTransform& transform);

// Removes the head motion from `take` in place. Each frame uses the stable markers measured (finite)
// both there and at the reference frame. Fails, naming the frame or marker: fewer than 3 stable markers,
// a stable marker index out of range, a reference frame outside the take, a frame with fewer than 3
// usable stable markers, or stable markers that are collinear at the reference frame.
Expected<HeadMotion> stabilise_head(MarkerTake& take, const std::vector<int>& stable_markers,
                                    int reference_frame_index = 0);

}  // namespace facewarp
