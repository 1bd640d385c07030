// What the studio needs when it imports a bare head mesh: a guess of the file's length unit, the welding of
// vertices that UV seams split into several file vertices, the connected pieces of the surface and the
// boundary loops (holes and open borders) of the welded surface.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/mesh.h"

namespace facewarp {

enum class LengthUnit { mm, cm, m, inch };
const char* to_string(LengthUnit unit);                              // "mm", "cm", "m", "in"
std::optional<LengthUnit> parse_length_unit(std::string_view text);  // mm, cm, m, in, inch (any case)
double centimetres_per_unit(LengthUnit unit);                        // 0.1, 1, 100, 2.54

struct UnitsGuess {
  LengthUnit unit = LengthUnit::cm;
  double height = 0.0;     // the mesh's largest bounding-box extent, in file units
  double height_cm = 0.0;  // that extent in cm under `unit`
  // Whether `unit` makes it a head's or a bust's size (12-60 cm): otherwise the mesh's size says nothing of
  // its unit (a head modelled at no standard scale).
  bool plausible = true;
  std::string explanation;  // one sentence for the user, naming the extent and the reason for the unit
};

// The unit that makes the largest bounding-box extent closest (in log scale) to 25 cm, the height of a
// head. A mesh without extent gets cm, not plausible.
UnitsGuess guess_units(const Mesh& mesh);

// UV seams split one surface point into several file vertices at the same position.
struct WeldMap {
  std::vector<int> welded_of;  // per file vertex: its welded vertex
  std::vector<int> first_of;   // per welded vertex: the lowest file vertex index that maps to it
  int welded_count() const { return static_cast<int>(first_of.size()); }
  int duplicates() const { return static_cast<int>(welded_of.size()) - welded_count(); }  // file minus welded
};

// Vertices closer than tolerance_fraction × the bounding diagonal to a welded vertex's first file vertex
// become that welded vertex (grid hashing, O(n)). Welded indices follow the file order of first occurrence.
// A tolerance of zero welds exactly equal positions only.
WeldMap weld_coincident_vertices(const Mesh& mesh, double tolerance_fraction = 1e-7);

// The welding that keeps cuts open: file vertices are joined only along UV seams, that is where two boundary
// edges (edges of one triangle in the file) coincide within the tolerance, run opposite ways, and carry
// different corner UVs. Coincident edges with equal UVs are a slit (as cut_opening makes) and stay apart; a
// mesh without UVs has no seams and is left as it is. Welded indices follow the file order of first occurrence.
WeldMap weld_uv_seams(const Mesh& mesh, double tolerance_fraction = 1e-7);

// vertex_normals (geometry/mesh.h) with the welding already made.
std::vector<glm::dvec3> vertex_normals(const Mesh& mesh, const WeldMap& weld);

// The mesh on welded vertices: positions of first_of, triangles renumbered (those degenerate after welding
// dropped), corner UVs kept per corner of the kept triangles, polygons without triangles left renumbered away.
Mesh welded_mesh(const Mesh& mesh, const WeldMap& weld);

struct MeshPiece {
  std::vector<int> vertices;  // file vertex indices, ascending
  int triangle_count = 0;
  glm::dvec3 lo{0.0}, hi{0.0};  // bounding box of the vertices
  int boundary_loops = 0;       // holes / open borders of the piece (after welding)
  bool closed() const { return boundary_loops == 0; }
};

// Connected pieces of the mesh after welding (so that UV-seam splits do not separate pieces), largest (by
// vertex count) first, ties in the order of their lowest vertex. Vertices used by no triangle that survives
// welding belong to no piece.
std::vector<MeshPiece> mesh_pieces(const Mesh& mesh, const WeldMap& weld);

// Closed loops of boundary edges (edges used by exactly one triangle) of a welded mesh, as vertex indices in
// order. Each loop runs the way its triangles traverse its edges (so an open border of a counter-clockwise
// mesh runs counter-clockwise seen from outside) and starts at its lowest vertex; loops are ordered by that
// vertex. Chains of boundary edges that do not close (at non-manifold vertices) are left out.
std::vector<std::vector<int>> boundary_loops(const Mesh& welded);

}  // namespace facewarp
