// Example shapes: sculpted expressions of the scene's mesh (FACS sculpts, scans, a blendshape rig's
// targets) that correct what the deformer gets wrong. Each example carries its markers (the scene's
// markers evaluated on it) and its residual: the example minus what the deformer makes of those markers.
// Per frame, in the head's frame (its rigid motion factored out first and applied last):
//   c = argmin |A c − D|² + λ |c|²    (ridge; A's columns the examples' marker displacements, D the frame's)
//   e = 1 − |D − A c|² / |D|²         (how much of the markers' displacement the examples explain)
//   g = smoothstep(e₀, e₁, e)         (the confidence gate)
//   x' = x + g R Σ_k c_k r_k          (r_k the examples' residuals, positions and normals alike)
// so an example's own markers bring it back (up to the ridge's shrinkage), mixtures of examples bring the
// mixture of their corrections, and markers the examples do not explain leave the deformer's result as it
// was. The vertices marked inside (the mouth's interior, teeth, eyes: what no marker sits on) have a gate
// of their own, g' = smoothstep(e₀', e₁', e), on the same coefficients. λ and the gates are chosen by
// leave-one-example-out cross-validation unless given: each example in turn is rebuilt from its markers
// with the others, and each gate is the one with the least total relative error over its vertices (mean
// position and normal error, each over the deformer alone's) that makes no left-out example worse there
// than the deformer alone by more than `max_loss`, in positions or in normals; λ the one whose two gates
// give the least total.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/rigid_transform.h"

namespace facewarp {

class ParallelFor;

struct ExampleShape {
  std::string name;
  std::vector<glm::dvec3> markers;            // the scene's markers on the example, one per scene marker
  std::vector<glm::dvec3> position_residual;  // per mesh vertex: example − deformer(markers)
  std::vector<glm::dvec3> normal_residual;    // per mesh vertex: example's normal − deformer's
};

struct ExampleShapeOptions {
  std::optional<double> ridge;                // λ as a share of A's mean squared column norm; none: chosen
  std::optional<std::array<double, 2>> gate;  // e₀, e₁; none: chosen
  std::optional<std::array<double, 2>> inside_gate;  // e₀', e₁' of the inside vertices; none: chosen
  std::vector<char> inside;                          // per mesh vertex, 1: gated as inside (empty: no vertex is)
  double max_loss = 0.02;                            // the choice's bound on a left-out example's loss (rms error)
  // Vertex sets tried as affine pieces (e.g. the mesh's connected pieces), with the rest pose's positions
  // and normals (one per mesh vertex): a set whose residual is, in every example, an affine map of its
  // rest positions (and its normal residual a linear map of its rest normals) within 1e-5 of the markers'
  // extent (1e-3 in normals) is corrected per frame by one combined map instead of per vertex. Pieces that
  // the deformer and the examples both move rigidly (teeth, eyes) are: there the residual is the
  // difference of two rigid motions.
  std::vector<std::vector<int>> pieces;
  std::span<const glm::dvec3> rest_positions, rest_normals;
};

// What the set-up chose and how each example fared left out: mean errors over (a sample of) the corrected
// vertices, positions in scene units, normals as the length of the unit normals' difference.
struct ExampleShapeReport {
  double ridge = 0.0;  // relative λ
  std::array<double, 2> gate = {0.0, 0.0}, inside_gate = {0.0, 0.0};
  bool ridge_chosen = false, gate_chosen = false;
  struct Example {
    std::string name;
    double displacement = 0.0;  // rms of its markers' displacement in the head's frame
    double explained = 0.0;     // left out: e from the others
    double gate = 0.0;          // left out: g
    double inside_gate = 0.0;   // left out: g'
    double alone = 0.0;         // the deformer alone
    double left_out = 0.0;      // rebuilt from the others (gated)
    double normal_alone = 0.0, normal_left_out = 0.0;
  };
  std::vector<Example> examples;
  std::vector<std::string> still;  // examples left out: their markers do not move from the neutral's
  int vertices = 0;                // with a residual in some example
  int inside_vertices = 0;         // of them, gated as inside
  int affine_vertices = 0;         // of them, in affine pieces
  int affine_pieces = 0;
  double setup_ms = 0.0;
};

// One frame's coefficients.
struct ExampleFrame {
  RigidTransform head;          // the head markers' best rigid motion (world)
  std::vector<double> weights;  // c, one per example
  double explained = 0.0, gate = 0.0;
  double inside_gate = 0.0;  // g' (the inside vertices')
};

class ExampleShapes {
 public:
  ExampleShapes() = default;
  bool empty() const { return names_.empty(); }
  const std::vector<std::string>& names() const { return names_; }
  const ExampleShapeReport& report() const { return report_; }
  const std::vector<int>& head_markers() const { return head_markers_; }
  const std::vector<glm::dvec3>& rest_markers() const { return rest_markers_; }
  // The vertices with a residual, and per such vertex its residuals in the head's frame as they are
  // applied: six rows (position x, y, z, normal x, y, z) of stride() floats, one per example, then zeros.
  // Outside the affine pieces they are kept as 16-bit integers with one scale per vertex and row (each
  // within 1/65532 of the row's largest magnitude), eight vertices side by side, so that a frame reads
  // 12 bytes per vertex and example; in an affine piece they are its maps' values at the vertex.
  const std::vector<int>& vertices() const { return vertices_; }
  // Per vertex of vertices(): 1 where it is gated as inside.
  const std::vector<char>& inside() const { return inside_; }
  std::vector<float> basis() const;
  size_t stride() const { return (names_.size() + 7) / 8 * 8; }

  // Fills `frame` (no allocation once sized) from this frame's markers (one per scene marker).
  void coefficients(std::span<const glm::dvec3> markers, ExampleFrame& frame) const;
  // Adds g R Σ c_k r_k (g' inside) to the positions and normals (normals renormalised); `pool` may be null.
  // `plain`: the loops built for plain x86-64 even where those for AVX2 would run (to compare them).
  void apply(const ExampleFrame& frame, std::vector<glm::dvec3>& positions, std::vector<glm::dvec3>& normals,
             ParallelFor* pool, bool plain = false) const;

 private:
  friend Expected<ExampleShapes> make_example_shapes(std::span<const glm::dvec3>, std::vector<int>,
                                                     std::vector<ExampleShape>, const ExampleShapeOptions&);
  std::vector<std::string> names_;
  std::vector<int> head_markers_;
  std::vector<glm::dvec3> rest_markers_;
  std::vector<double> gram_;           // AᵀA: N × N
  double lambda_ = 0.0;                // λ
  std::vector<double> solve_;          // (AᵀA + λI)⁻¹Aᵀ: N × 3M, row-major
  std::array<double, 2> gate_ = {0.0, 0.0}, inside_gate_ = {0.0, 0.0};
  std::vector<int> vertices_;        // those corrected per vertex (outside, inside), then those in affine pieces
  std::vector<char> inside_;         // per vertex of vertices_
  std::vector<int> block_vertices_;  // the former, each group padded with −1 to whole blocks of eight
  size_t first_inside_block_ = 0;
  std::vector<int16_t> quantised_;  // per block, example and row: eight vertices' values
  std::vector<float> scales_;       // per block and row: eight vertices' scales
  // Affine pieces: per piece and example A (row-major), t and B, 21 numbers, residual = A (x − c) + t and
  // normal residual = B n in the head's frame; per vertex its piece. Their vertices in blocks of eight,
  // each piece's padded with −1 to whole blocks: per block its piece and its vertices' rest x − c and n
  // (six rows of eight floats).
  std::vector<double> affine_maps_;
  std::vector<int> affine_vertices_, affine_piece_;
  std::vector<char> affine_piece_inside_;  // per piece
  std::vector<int> affine_block_vertices_, affine_block_piece_;
  std::vector<float> affine_block_rest_;
  mutable std::vector<double> combined_;                  // per piece: R g Σ c_k A_k, R g Σ c_k t_k, R g Σ c_k B_k
  mutable std::vector<glm::dvec3> rest_set_, moved_set_;  // scratch for the head's fit
  mutable std::vector<double> local_;                     // D
  mutable std::vector<float> scaled_;                     // g c, then g' c
  double at_rest_ = 0.0;                                  // |D|² below which the markers are at rest
  ExampleShapeReport report_;
};

// `rest_markers`: the scene's markers at rest; `head_markers`: those whose rigid motion is the head's
// (empty: every marker). Examples whose markers do not move from the neutral's tell nothing and are left
// out (ExampleShapeReport::still). Errors: no example (or none whose markers move), an example with another
// marker or vertex count or a non-finite value, two examples of one name.
Expected<ExampleShapes> make_example_shapes(std::span<const glm::dvec3> rest_markers, std::vector<int> head_markers,
                                            std::vector<ExampleShape> examples,
                                            const ExampleShapeOptions& options = {});

}  // namespace facewarp
