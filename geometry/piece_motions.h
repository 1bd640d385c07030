// How the mesh's pieces outside the deformer move. A head is made of pieces (skin, mouth socket, gums and
// tongue, teeth, eyes), and a face rig moves each its own way; the deformer covers the skin of the region,
// and every other piece gets one of three motions:
//   - rigid with a marker set: the best rigid motion (Kabsch) of named markers (the jaw's for the lower
//     teeth, every marker's, "the head", for the eyes);
//   - a blend of two rigid motions by distance: weight 1 for the first near the pieces that move rigidly
//     with it, 0 near those of the second (gums and tongue between the lower and the upper teeth);
//   - follows the deformer: a piece joined to the region along a border (the mouth socket behind the
//     lips) is interpolated from that border inwards, its far side held by a rigid or blended motion. The
//     field minimises bending (L M⁻¹ L, cotangent Laplacian and lumped mass over the piece) with the border
//     exact, pulled towards the far side's motion with a strength that makes `falloff` (a share of the
//     piece's size) the distance over which the border's motion fades.
// All three are linear in the same few quantities, so a vertex keeps one record: its anchors (border
// vertices and their weights), and per far motion m a point y_m and a share s_m; in the head's frame
//   q = x + Σ_j h_j D_j + Σ_m ((R_m − I) y_m + s_m t_m),
// D_j the anchor's displacement (from the deformer) and (R_m, t_m) the motion; for a rigid piece y = x,
// s = 1, no anchors. The head's motion (all markers) is factored out first and applied last, so rigid head
// motion is exact, and so is a rigid piece's motion of its markers.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/float_lanes.h"
#include "geometry/mesh.h"
#include "geometry/rigid_transform.h"

namespace facewarp {

class ParallelFor;

// A rigid motion: the best rigid motion of its markers (indices into the scene's markers). The first of
// a PieceMotions' motions is the head's: of every marker unless it names its own (the stable ones).
struct MarkerSetMotion {
  std::string name;
  std::vector<int> markers;
};

struct PieceMotion {
  enum class Kind { deformer, rigid, blend };
  Kind kind = Kind::rigid;
  // rigid: `motion`. blend: `motion` near its pieces, `other` near the other's. deformer: the far side
  // moves rigidly with `motion` (other == motion) or by the blend of the two.
  int motion = 0, other = 0;
  double transition = 0.25;  // blend: the width of the change, as a share of (d_other − d_motion)/(d_sum)
  double falloff = 0.1;      // deformer: the border's reach into the piece, as a share of its size
  bool operator==(const PieceMotion&) const = default;
};

struct MeshPieceMotion {
  std::string name;
  std::vector<int> vertices;  // mesh vertex indices
  PieceMotion motion;
};

// What each piece got, for reports.
struct PieceMotionReport {
  struct Piece {
    std::string name;
    int vertices = 0;
    std::string how;  // "rigid with jaw", "blend of jaw and head", "follows the deformer from 74 border vertices…"
  };
  std::vector<Piece> pieces;
  double setup_ms = 0.0;
};

// One record per moved vertex (see the formula above).
struct PieceVertex {
  int vertex = 0;
  int motion[2] = {0, 0};
  glm::dvec3 y[2]{glm::dvec3(0.0), glm::dvec3(0.0)};
  double s[2] = {0.0, 0.0};
  int first_anchor = 0, anchor_count = 0;  // into PieceMotions::anchor_slots / anchor_weights
  // Moves rigidly with motion[0] (s = (1, 0), y[0] the rest position, no anchors), set by make_piece_motions.
  bool rigid = false;
};

// The motions in the head's frame for one frame of markers.
struct PieceFrame {
  RigidTransform head;                    // every marker's best rigid motion (world)
  std::vector<RigidTransform> motions;    // per motion, in the head's frame (H⁻¹ M); the head's is identity
  std::vector<glm::dmat3> turns;          // per motion, its world rotation (the head's own for the head)
  std::vector<RigidTransform> world;      // per motion, itself in the world (the head's for the head)
  std::vector<glm::dvec3> displacements;  // per anchor slot, set by apply(): D in the head's frame
  std::vector<Lanes> lane_displacements;  // the same in single precision, for the rows' sums
};

class PieceMotions {
 public:
  PieceMotions() = default;
  bool empty() const { return rows_.empty(); }
  const std::vector<MarkerSetMotion>& motions() const { return motions_; }
  const std::vector<PieceVertex>& rows() const { return rows_; }
  const std::vector<int>& row_of() const { return row_of_; }  // per mesh vertex: its row, -1 for the deformer's
  // The border vertices the moved vertices hang from, once each; the rows' entries name these slots.
  const std::vector<int>& slots() const { return slots_; }
  const std::vector<int>& anchor_slots() const { return anchor_slots_; }
  const std::vector<double>& anchor_weights() const { return anchor_weights_; }
  const PieceMotionReport& report() const { return report_; }

  // Fills `frame` (no allocation once sized) from this frame's markers (one per scene marker).
  void motion_frame(std::span<const glm::dvec3> markers, PieceFrame& frame) const;
  // Replaces the moved vertices' positions and normals (the deformer's, for the whole mesh, in and out),
  // their anchors read from `positions` as the deformer left them (each slot's displacement once, into
  // `frame`).
  // `pool` (may be null) shares the moved vertices among its threads.
  void apply(PieceFrame& frame, std::vector<glm::dvec3>& positions, std::vector<glm::dvec3>& normals,
             ParallelFor* pool = nullptr) const;
  // The rotation a moved vertex's rest frame turns by (world), for its normal and texture axes.
  glm::dmat3 vertex_rotation(const PieceFrame& frame, const PieceVertex& row) const;

 private:
  void place_rows(const PieceFrame& frame, size_t begin, size_t end, std::vector<glm::dvec3>& positions,
                  std::vector<glm::dvec3>& normals) const;
  friend Expected<PieceMotions> make_piece_motions(const Mesh&, std::span<const glm::dvec3>,
                                                   std::vector<MarkerSetMotion>, std::span<const MeshPieceMotion>,
                                                   const std::vector<bool>&);
  std::vector<MarkerSetMotion> motions_;
  std::vector<glm::dvec3> rest_markers_, rest_positions_, rest_normals_;
  std::vector<PieceVertex> rows_;
  std::vector<int> row_of_, slots_, anchor_slots_;
  std::vector<double> anchor_weights_;
  std::vector<float> lane_weights_;  // anchor_weights_ in single precision, for the per-frame sums
  mutable std::vector<glm::dvec3> rest_set_, moved_set_;  // scratch for the per-motion fits, sized at set-up
  PieceMotionReport report_;
};

// `rest_markers`: the scene's markers at rest (one per name); `motions`: [0] the head's (every marker when it
// names none), then named sets; `pieces` in order (a later piece overrides an earlier one
// where they share vertices); `follows_deformer`: per vertex, whether the deformer places it (the region).
// Errors name the piece or motion: a motion index out of range, a marker set with fewer than 3 markers, a
// piece that follows the deformer but has no border with the region, a blend whose motions no piece or
// marker anchors, a vertex index out of range.
Expected<PieceMotions> make_piece_motions(const Mesh& rest, std::span<const glm::dvec3> rest_markers,
                                          std::vector<MarkerSetMotion> motions, std::span<const MeshPieceMotion> pieces,
                                          const std::vector<bool>& follows_deformer);

}  // namespace facewarp
