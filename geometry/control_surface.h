// The control surface S of Sect. 2.4: over each triangle of the control polyhedron, three cubic Bézier
// micro-patches (Clough–Tocher split at the centroid). Vertex and edge normals come from the
// polyhedron's face normals; each edge is a cubic curve whose inner points lie in the tangent planes of
// its ends; the micro-patches' inner points make them C1 inside a macro-triangle and G1 across its
// edges at the corners and edge midpoints (the G1 defect elsewhere is measured, not zero).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "geometry/bezier_triangle.h"
#include "geometry/control_topology.h"

namespace facewarp {

// Connectivity of the control polyhedron, fixed while the markers move.
struct ControlMesh {
  int marker_count = 0;
  int vertex_count = 0;                            // markers, then Steiner points
  std::vector<std::array<int, 3>> triangles;       // counter-clockwise seen from outside
  std::vector<SteinerPoint> steiner;               // vertex marker_count + k, parents first
  std::vector<std::array<int, 2>> edges;           // unique, edges[e][0] < edges[e][1]
  std::vector<std::array<int, 3>> triangle_edges;  // edge of corners (k+1, k+2) for k = 0, 1, 2
  std::vector<std::array<int, 2>> edge_triangles;  // -1 on the border
};

ControlMesh make_control_mesh(const ControlTopology& topology);

// Macro-triangle coordinates of the point at s ∈ [0, 1] from vertex a to vertex b on an edge of triangle t.
glm::dvec3 weights_on_edge(const ControlMesh& mesh, int triangle, int a, int b, double s);

// Offset of an edge curve's inner point at one end, in the tangent plane there: `along` the edge's
// tangent direction and `across` it (n × along), both in units of the edge's length, so that offsets
// follow the deformation and keep the point in the tangent plane.
struct EdgeOffset {
  double along = 0.0, across = 0.0;
  bool operator==(const EdgeOffset&) const = default;
};
// offsets[e][end]: end 0 at vertex edges[e][0], end 1 at edges[e][1]. Empty: no offsets.
using EdgeOffsets = std::vector<std::array<EdgeOffset, 2>>;

// `bids` is the smooth surface of Sect. 2.4; `flat` puts every micro-patch in the plane of its macro-
// triangle (the control polyhedron itself, as a baseline that interpolates flat triangles the way
// surface-deform tools do).
enum class SurfaceKind { bids, flat };

class ControlSurface {
 public:
  explicit ControlSurface(ControlMesh mesh, SurfaceKind kind = SurfaceKind::bids);

  // Rebuilds S from the marker positions (one per marker, scene units). Allocation-free after the
  // first call.
  void update(std::span<const glm::dvec3> marker_positions, const EdgeOffsets& offsets = {});

  const ControlMesh& mesh() const { return mesh_; }
  SurfaceKind kind() const { return kind_; }
  // Micro-patch 3 t + k of triangle t has corners (P[k+1], P[k+2], centre), P the triangle's corners.
  const std::vector<CubicTriangle>& micro_patches() const { return patches_; }
  const std::vector<glm::dvec3>& positions() const { return positions_; }  // markers, then Steiner points
  const std::vector<glm::dvec3>& vertex_normals() const { return vertex_normals_; }
  // Inner control point of edge e at `end` (0: near edges[e][0]).
  const glm::dvec3& edge_point(int e, int end) const { return edge_points_[2 * e + end]; }
  // Edge e's cubic curve at samples + 1 equal parameter steps, from edges[e][0] to edges[e][1].
  std::vector<glm::dvec3> edge_curve(int e, int samples) const;

  // The frame an edge end's offset is measured in: the end's vertex and normal, the unit direction
  // along the chord in the tangent plane, across = normal × along, and the chord's length. None where
  // the chord runs along the normal.
  struct OffsetFrame {
    glm::dvec3 origin, normal, along, across;
    double length;
  };
  std::optional<OffsetFrame> offset_frame(int e, int end) const;
  // The offset that moves edge e's inner point at `end` to `point`'s projection onto the tangent plane
  // there, the point being at `current` offset now (a handle dragged in the studio).
  EdgeOffset offset_towards(int e, int end, const glm::dvec3& point, const EdgeOffset& current) const;

  // Macro-triangle coordinates (weights of its three corners) → micro-patch and its (u, v).
  struct MicroPoint {
    int patch;
    double u, v;
  };
  static MicroPoint to_micro(int triangle, const glm::dvec3& weights);
  PatchSample evaluate(int triangle, const glm::dvec3& weights) const;

 private:
  void compute_normals();
  void place_steiner_points();
  void build_edge_points(const EdgeOffsets& offsets);
  void build_patches();
  void build_flat_patches();

  ControlMesh mesh_;
  SurfaceKind kind_;
  std::vector<glm::dvec3> positions_, vertex_normals_, face_normals_, edge_normals_, edge_points_;
  std::vector<CubicTriangle> patches_;
};

// Largest angle (degrees) between the unit normals of the two patches meeting along an edge,
// sampled at `samples` interior points per edge: across macro-edges (where G1 is approximate) and
// across the split edges inside macro-triangles (C1 there, so only rounding).
struct G1Defect {
  double max_macro_edge_degrees = 0.0;
  int worst_edge = -1;
  double max_split_edge_degrees = 0.0;
  std::vector<double> per_edge_degrees;  // per ControlMesh edge; 0 on the border
};
G1Defect measure_g1_defect(const ControlSurface& surface, int samples = 16);

// The cubic edge curve between two vertices with the given unit normals, as its two inner points:
// each lies in the tangent plane of its end, pushed from the chord's third point along the edge
// normal. Coplanarity (b - p_l)·n_l = 0 fixes the push: b = (2 p_l + p_m)/3 - ((p_m - p_l)·n_l /
// (3 n_lm·n_l)) n_lm.
glm::dvec3 edge_curve_point(const glm::dvec3& pl, const glm::dvec3& pm, const glm::dvec3& nl, const glm::dvec3& nlm);

}  // namespace facewarp
