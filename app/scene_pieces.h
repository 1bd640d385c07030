// The vertices of a scene's piece, and pieces and motions suggested from a scene's geometry and markers, for a new
// head: the markers below the mouth loop make the jaw's motion, those above the eye loops and away from them (not the
// lids or brows) the head's; each piece of the mesh that carries no marker gets a motion from where it is: joined to
// the skin (sharing its border, or touching it at the same places) → follows the deformer; nearest an eye loop → the
// head; by the mouth, below its centre → the jaw, above → the head, spanning both → a blend of the two. Pieces with the
// same motion are gathered into one, split by the mesh file's groups (each named after its group). The user edits the
// result (studio Pieces panel, set_piece).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "app/scene.h"
#include "app/scene_topology.h"
#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

struct PieceSuggestion {
  std::vector<MotionSpec> motions;
  std::vector<PieceSpec> pieces;
  std::vector<std::string> reasons;  // one line per motion and piece, for the user
};

// The piece's vertices: its ranges and the vertices of the mesh file's groups it names, ascending and
// distinct. An error names the piece and what is wrong: a range past the mesh, a group the file does not
// have (listing those it has).
// `groups` are the mesh's (vertex_groups), for callers that keep them.
Expected<std::vector<int>> piece_vertices(const PieceSpec& piece, size_t vertex_count,
                                          std::span<const VertexGroup> groups);
Expected<std::vector<int>> piece_vertices(const PieceSpec& piece, const Mesh& mesh);

PieceSuggestion suggest_pieces(const Scene& scene, const Mesh& mesh, const SceneTopology& topology);

}  // namespace facewarp
