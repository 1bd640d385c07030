// A head's own mirror plane: the plane whose reflection maps the mesh best onto itself, found by
// reflective ICP from a few candidate planes. Used to set up mirror pairs and to check that a scan is
// symmetric enough for mirrored editing.
#pragma once

#include <glm/vec3.hpp>

#include "geometry/mesh.h"

namespace facewarp {

struct SymmetryPlane {
  // A point of the plane (the surface samples' centroid projected onto it) and its unit normal. The
  // normal's sign is a convention: its component of largest magnitude is positive (for a head facing ±z
  // with its left at +x, normal.x ≥ 0).
  glm::dvec3 point{0.0}, normal{1.0, 0.0, 0.0};
  double rms_distance = 0.0;  // RMS distance of the reflected surface samples to the mesh, scene units

  glm::dvec3 reflect(const glm::dvec3& p) const;
};

// The plane that maps the mesh best onto itself by reflection. `samples` points are drawn uniformly by
// area (fixed seed: the same mesh gives the same plane on every run); candidate planes through their
// centroid, normal to each principal axis of the samples and to each coordinate axis, are refined by
// reflective ICP (reflect the samples, take their closest points on the mesh, re-fit the plane to the
// pairs), first all candidates on a subset of the samples, then the best on all of them; the plane with
// the lowest RMS distance is returned. The re-fit is a point-to-plane Gauss–Newton step: the point-to-point
// re-fit (mean of the midpoints, principal direction of the differences) lets the samples slide along the
// surface and, on an open face shell, turns the plane further away at each step. For an exactly symmetric
// mesh the true plane is a fixed point and is reached to rounding. An empty mesh, or one of zero area,
// gives the default plane with rms_distance 0.
SymmetryPlane fit_symmetry_plane(const Mesh& mesh, int samples = 4000);

}  // namespace facewarp
