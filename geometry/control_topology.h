// The control topology of Sect. 2.3: a Delaunay triangulation of the projected markers that keeps every
// boundary segment, with the triangles inside openings and outside the mask removed. Conforming mode
// keeps segments by Lawson-style midpoint insertion, so the result stays Delaunay and each inserted
// (Steiner) point has a parent segment and t = 1/2; constrained mode is CGAL's constrained Delaunay
// triangulation without inserted points. Mirroring triangulates one half and copies its connectivity
// onto the partner markers.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "geometry/expected.h"

namespace facewarp {

enum class BoundaryKind { mask, mouth, eye, midline };
inline const char* to_string(BoundaryKind kind) {
  switch (kind) {
    case BoundaryKind::mask:
      return "mask";
    case BoundaryKind::mouth:
      return "mouth";
    case BoundaryKind::eye:
      return "eye";
    case BoundaryKind::midline:
      return "midline";
  }
  return "?";
}
inline bool is_opening(BoundaryKind kind) { return kind == BoundaryKind::mouth || kind == BoundaryKind::eye; }

enum class TopologyMode { conforming, constrained };
inline const char* to_string(TopologyMode mode) {
  return mode == TopologyMode::conforming ? "conforming" : "constrained";
}

struct TopologyBoundary {
  std::string name;
  BoundaryKind kind = BoundaryKind::mask;
  std::vector<int> markers;  // indices into TopologyInput::points; loops close implicitly, midline is open
};

struct TopologyInput {
  std::vector<glm::dvec2> points;  // projected markers, domain units
  std::vector<std::string> names;  // one per marker, for messages
  std::vector<TopologyBoundary> boundaries;
  TopologyMode mode = TopologyMode::conforming;
  // Mirroring: partner[i] is i's mirror partner, i itself for midline markers. Left-hand members of
  // the pairs (given in `mirror_left`) and the midline markers form the triangulated half.
  bool mirror = false;
  std::vector<int> partner;
  std::vector<bool> mirror_left;
};

// A point inserted to keep a boundary segment: the midpoint (t = 1/2) of the segment between vertices
// a and b, which are markers or earlier Steiner points.
struct SteinerPoint {
  int a = -1, b = -1;
  double t = 0.5;
};

struct ControlTopology {
  int marker_count = 0;
  std::vector<glm::dvec2> domain_points;      // markers, then Steiner points
  std::vector<SteinerPoint> steiner;          // steiner[k] is vertex marker_count + k
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise in the domain (outward normals)
  // Per input boundary, its vertices in the given order with the Steiner points of each segment.
  std::vector<std::vector<int>> boundary_vertices;
  // Mirror image of each vertex (identity when not mirrored).
  std::vector<int> mirror;
  std::vector<std::string> warnings;

  int vertex_count() const { return static_cast<int>(domain_points.size()); }
  int euler_characteristic() const;  // over the vertices that triangles use
  int boundary_loop_count() const;   // loops of edges with one triangle
};

Expected<ControlTopology> build_control_topology(const TopologyInput& input);

// Crossing-number test of q against a closed polygon (either orientation); q must not be on it.
bool inside_polygon(const std::vector<glm::dvec2>& polygon, const glm::dvec2& q);

}  // namespace facewarp
