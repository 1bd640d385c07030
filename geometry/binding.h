// Binding of mesh vertices to the control surface (Sect. 2.1): each vertex gets its foot on S (the
// normal projection with the smallest |h|, by Gauss–Newton per candidate micro-patch) and its offset
// from the foot in the foot's tangent frame. Candidate patches come from the markers that are nearest
// to the vertex along the mesh (region growing that cannot cross the mesh's holes nor the openings'
// barriers), so that a lip vertex never binds to the other lip. Vertices with no normal foot follow a
// documented fallback; vertices with two nearly equally close feet, or in triangles the projection
// folds, are flagged singular.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/control_surface.h"
#include "geometry/mesh.h"
#include "geometry/mesh_setup.h"

namespace facewarp {

enum class BindStatus : uint8_t {
  bound,     // a normal foot inside S's coverage
  outside,   // the closest point of S is on its border and not a normal foot
  singular,  // bound, but two distinct feet are nearly equally close, or its triangle folds
  rigid,     // not in the bound region (or unreachable from every marker): follows the head's rigid motion
};
const char* to_string(BindStatus status);

struct VertexBinding {
  int patch = -1;  // micro-patch of the foot; -1 for rigid vertices
  double u = 0.0, v = 0.0;
  // q - s(u, v) and the rest vertex normal in the foot's frame (tangent T, bitangent N × T, normal N):
  // (0, 0, h) for a bound vertex at height h.
  glm::dvec3 offset{0.0};
  glm::dvec3 normal{0.0};
  // Share of the surface's motion the vertex follows: 1 in the coverage, falling off smoothly with the
  // distance beyond S's border for `outside` vertices, 0 for rigid ones (which follow the markers'
  // best rigid motion instead).
  double weight = 1.0;
  BindStatus status = BindStatus::rigid;
};

struct BindOptions {
  int newton_iterations = 16;
  // Two feet whose distances differ by less than this share of the distance make a vertex singular.
  double singular_tolerance = 0.05;
  // Distance beyond S's border over which `outside` vertices fade from following S to rigid motion,
  // scene units; <= 0 means 0.25 × the control polyhedron's bounding diagonal.
  double falloff_distance = 0.0;
  // Markers considered per vertex (nearest along the mesh); their incident triangles are the candidates.
  int nearest_markers = 4;
  int threads = 0;  // 0: one per hardware thread
  // When set, counts the vertices done so far (out of the mesh's), for a progress display on another
  // thread.
  std::atomic<int>* progress = nullptr;
};

struct Binding;

// What the candidate search needs besides the mesh and the surface.
struct BindInput {
  std::vector<SurfacePoint> marker_points;  // each marker's place on the mesh
  std::vector<bool> region;                 // per mesh vertex; empty = all vertices
  // Mesh edges whose ends' domain positions straddle one of these 2-D segments are not crossed by the
  // region growing (the chords of the openings, for meshes whose lips or lids are connected).
  std::vector<glm::dvec2> domain_positions;  // per mesh vertex, or empty
  std::vector<std::array<glm::dvec2, 2>> barriers;
  // Per control-polyhedron vertex: on a mouth or eye loop. Vertices beyond an opening's border (the
  // lips inside a mouth loop, the lids inside an eye loop) follow S fully; only beyond the mask's
  // border do they fade to the rigid motion.
  std::vector<bool> on_opening;
  // Per control-polyhedron vertex: the side of its opening's loop it is on (the loop split at its
  // corners, its leftmost and rightmost vertices in the domain: upper and lower lip, upper and lower
  // lid), 1, 2 for the first opening, 3, 4 for the next…; 0 for a corner or a vertex on no loop. Per mesh
  // vertex: whether its domain position lies inside an opening's loop. A vertex inside a loop binds to
  // the side of the first of its nearest markers that is on a side, never to triangles of the other
  // side (by a mouth corner, the other lip's triangles can hold the closest foot). Empty: no sides.
  std::vector<int> loop_side;
  std::vector<bool> inside_opening;
  // A binding of the same mesh to an earlier surface (a marker drag's previous step). Vertices whose
  // nearest markers are the same and whose candidate macro-triangles are unchanged (same corners in
  // the same order, the same control points) keep their result, so that the result equals a full
  // bind while only the changed neighbourhood is projected again.
  const Binding* previous = nullptr;
  const ControlSurface* previous_surface = nullptr;
  // The mesh's UV seams welded (weld_uv_seams), where the caller has them; none: bind welds them.
  std::optional<WeldMap> weld;
};

struct Binding {
  std::vector<VertexBinding> vertices;   // one per mesh vertex, in mesh order
  std::vector<glm::dvec3> rest_markers;  // for the rigid part of the motion
  std::array<int, 4> counts{};           // per BindStatus
  std::vector<int> folded_triangles;     // mesh triangles whose feet are folded over
  // For rebinding after an edit: each vertex's nearest markers (nearest_count per vertex, -1 padded),
  // the surface's extent, and how many vertices the last bind projected (the rest were reused).
  std::vector<int> nearest;
  int nearest_count = 0;
  double extent = 0.0;
  int projected_vertices = 0;
};

Binding bind(const Mesh& mesh, const ControlSurface& surface, const BindInput& input, const BindOptions& options = {});

// The foot's frame on a micro-patch: T along du (made perpendicular to N), B = N × T, N.
struct FootFrame {
  glm::dvec3 position, tangent, bitangent, normal;
};
FootFrame foot_frame(const CubicTriangle& patch, double u, double v);

}  // namespace facewarp
