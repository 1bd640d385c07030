// Mouths and eyes of a head mesh, seen from their boundary loops of markers (closed polylines of points on
// the surface around the lips or lids): whether the mesh has an opening there and, for heads modelled with
// the mouth or eyes closed, a cut along the lip (lid) line that opens a slit, which the binding needs.
#pragma once

#include <optional>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

// Both work on the surface welded along its UV seams (weld_uv_seams), so that seams neither stop a cut nor
// count as openings, while the slit of a cut stays open.

// The boundary loop (index into boundary_loops(welded_mesh(mesh, weld_uv_seams(mesh)))) that lies inside the
// marker loop, or nullopt when the mesh has no opening there. The loop is projected onto the plane through
// its centroid normal to its vector area (the plane of largest projected area; a best-fit PCA plane would
// lie along the face for a mouth loop that curves around it). A boundary loop is inside when at least half
// of its vertices project inside the loop's polygon and lie within 0.5 × the loop's diameter of the plane;
// of several, the one with most vertices inside.
std::optional<int> opening_inside(const Mesh& mesh, const std::vector<glm::dvec3>& loop);

struct CutOpening {
  Mesh mesh;                         // the input's vertices first, in order, then the new ones
  std::vector<int> duplicated_from;  // per new vertex (appended), the original vertex it copies
  std::vector<int> cut_path;         // original vertex indices along the cut, corner to corner
};

// Splits the mesh along a path of mesh edges from corner to corner of the loop (the two loop points farthest
// apart, each snapped to its nearest vertex), through the loop's interior along the midline between its two
// chains: Dijkstra over the edges of the seam-welded mesh, restricted to interior vertices that project
// inside the loop's polygon (or near a corner), with a cost that grows with the distance from the midline. Interior
// vertices of the path (every file vertex of a welded one) are duplicated: faces on the left of the path keep
// the original vertices, faces on its right get the copies, so the mesh has a slit hole there and the two
// lips are no longer connected. Positions, corner UVs, triangle_polygon and polygon_count are kept; the path
// never runs along an inner diagonal of a polygon, so a polygon's triangles stay on one side.
// cut_path names the first file vertex of each welded path vertex.
// Errors when the loop has fewer than 3 points, when the mesh already has an opening inside the loop, when
// no path can be found inside it, or when the cut would not open the mesh inside it.
Expected<CutOpening> cut_opening(const Mesh& mesh, const std::vector<glm::dvec3>& loop);

}  // namespace facewarp
