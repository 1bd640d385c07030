// Projection of the markers to the 2-D domain where the control topology is triangulated
// (Sect. 2.3). Cylindrical, ellipsoidal and planar projections are fitted to the markers: the frame
// from the surface normals and the mirror pairs, the primitive by linear least squares in that frame.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"

namespace facewarp {

enum class ProjectionType { cylindrical, ellipsoidal, planar };
const char* to_string(ProjectionType type);

// The 2-D domain is right-handed seen from outside: u grows to the viewer's right (the performer's
// left, +right), v grows up, so counter-clockwise domain triangles have outward normals.
struct Projection {
  ProjectionType type = ProjectionType::planar;
  glm::dvec3 centre{0.0};  // cylinder axis point, ellipsoid centre, or plane origin (marker centroid)
  glm::dvec3 right{1, 0, 0};
  glm::dvec3 up{0, 1, 0};       // cylinder axis, ellipsoid polar axis, or plane's v direction
  glm::dvec3 forward{0, 0, 1};  // the direction the face looks; right × up = forward
  glm::dvec3 radii{0.0};        // ellipsoid radii along (right, up, forward); cylinder radius in .x
  double rms_residual = 0.0;    // RMS distance of the markers from the fitted primitive, scene units
  double distortion = 0.0;      // RMS log length ratio of neighbouring marker pairs (0 = isometric)

  glm::dvec2 project(const glm::dvec3& p) const;
  std::string describe() const;
};

struct ProjectionFitInput {
  std::vector<glm::dvec3> positions;              // one per marker, scene units
  std::vector<glm::dvec3> normals;                // unit surface normal of the mesh at each marker
  std::vector<std::pair<int, int>> mirror_pairs;  // (left, right) marker indices
};

Expected<Projection> fit_projection(ProjectionType type, const ProjectionFitInput& input);

// Fits all three and keeps the one with the least distortion; `candidates` lists each fit (or why
// it failed) for the report.
struct AutoProjection {
  Projection chosen;
  std::vector<std::pair<ProjectionType, Expected<Projection>>> candidates;
};
Expected<AutoProjection> fit_auto_projection(const ProjectionFitInput& input);

// RMS over neighbouring marker pairs (k nearest in 3-D) of log(domain length / 3-D length), after
// removing the mean: 0 for a similarity, 0.1 ≈ 10 % stretch variation.
double projection_distortion(const Projection& projection, const std::vector<glm::dvec3>& positions);

}  // namespace facewarp
