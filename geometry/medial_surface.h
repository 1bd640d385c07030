// An approximation of the medial surface of the control surface S (Sect. 2.1): S densely sampled,
// and at each sample its two Voronoi poles (the farthest vertices of its Voronoi cell on either side
// of S, from CGAL's 3-D Delaunay triangulation). The distance to the pole on a side bounds how far
// above or below S normal projection stays unique; mesh vertices bound further out lie beyond the
// medial surface, where their foot may jump.
#pragma once

#include <vector>

#include "geometry/binding.h"
#include "geometry/control_surface.h"

namespace facewarp {

struct MedialSurface {
  int subdivisions = 0;  // samples per micro-patch edge
  std::vector<glm::dvec3> samples, normals;
  // Per sample, the pole on the side of +normal ("above") and of -normal ("below") and its distance;
  // a side without a pole (S is open there) has an infinite radius.
  std::vector<glm::dvec3> pole_above, pole_below;
  std::vector<double> radius_above, radius_below;

  // The medial radius on the given side at the sample nearest to (patch, u, v).
  double radius(int patch, double u, double v, bool above) const;
};

MedialSurface approximate_medial_surface(const ControlSurface& surface, int subdivisions = 6);

// Bound vertices whose |h| exceeds the medial radius at their foot, on their side of S.
std::vector<int> vertices_beyond_medial_surface(const Binding& binding, const MedialSurface& medial);

}  // namespace facewarp
