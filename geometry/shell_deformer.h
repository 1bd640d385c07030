// The thin-shell deformer: the markers' displacement spread over the mesh itself as the smoothest field a
// linear thin shell allows, bending plus a little stretching, with every marker exact. With L the
// cotangent Laplacian and M the lumped mass of the region, the field d minimises
// dᵀ (L M⁻¹ L + α L) d subject to each marker's surface point (its barycentric combination of three
// vertices) moving by the marker's displacement. The field is linear in the displacements, so each vertex
// keeps its largest weights and their gradients, and a frame is a short weighted sum per vertex.
//
// The markers' best rigid motion is factored out first (displacements are taken in the head's frame) and
// applied last, so rigid head motion is exact. Normals and strain come from the field's deformation
// gradient F = I + Σ_k D_k ∇w_kᵀ, of which only its action on the tangent plane is kept. Vertices outside the region,
// and region pieces that no marker reaches (when the region is the whole mesh), follow the rigid motion.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/float_lanes.h"
#include "geometry/mesh.h"
#include "geometry/mesh_deformer.h"
#include "geometry/parallel.h"
#include "geometry/rigid_transform.h"

namespace facewarp {

struct ShellOptions {
  // Stretching against bending, unit-free: α = stretch / h², h the region's mean edge length. 0 is pure
  // bending (the displacement extrapolates linearly away from the markers); larger values pull the
  // field towards the markers' nearest values (membrane-like).
  double stretch = 0.1;
  // Weights kept per vertex (the largest by magnitude, renormalised to sum to one); 0 keeps all. The
  // vertices of the markers' own triangles keep all, so that the markers stay exact.
  int weights_per_vertex = 16;
  int threads = 0;  // 0 = hardware concurrency
  // Per marker: whether it constrains nothing and takes no part in the rigid fit (a scene marker that
  // the take does not carry: the field through the others completes it); empty: none.
  std::vector<bool> ignored;
  // Per mesh vertex, the share of the field it keeps (geometry/region_fade.h: 1 in the region, falling
  // to 0 across a band beyond it); empty: all of it. The markers' triangles must keep 1.
  std::vector<double> keep;
};

// What a shell covers, for the user.
struct ShellReport {
  int solved_vertices = 0;  // moved by the field
  int rigid_vertices = 0;   // outside the region or on a markerless piece: rigid motion
  struct Piece {
    int vertices = 0, around = 0;  // its vertex count, and one of its vertices
    bool operator==(const Piece&) const = default;
  };
  std::vector<Piece> markerless_pieces;  // region pieces without a marker: they move rigidly
  std::vector<int> markers_off_region;   // marker indices not on a region triangle (used for the rigid fit only)
  std::vector<int> ignored_markers;      // marker indices left out (ShellOptions::ignored)
  int faded_vertices = 0;                // vertices that keep part of the field (0 < ShellOptions::keep < 1)
  double precompute_ms = 0.0;
  double mean_weights_per_vertex = 0.0;
};

// The precomputed field, per mesh vertex (CSR): the markers it follows, their weights (summing to one) and
// the weights' slopes along the vertex's rest tangent frame (e1, e2; e1 × e2 the rest normal). The slopes
// are all a normal or a strain needs of a weight's gradient: the deformation gradient acts on tangent
// vectors as F e1 = e1 + Σ slope.x D, F e2 = e2 + Σ slope.y D.
struct ShellWeights {
  std::vector<int> offsets;  // per mesh vertex + 1, into the arrays below; empty rows for rigid vertices
  std::vector<int> markers;
  std::vector<double> weights;
  std::vector<glm::vec2> slopes;
  std::vector<std::array<glm::dvec3, 2>> tangents;  // per mesh vertex: e1, e2
};

// A frame's part that does not depend on the vertices: the markers' best rigid motion and their
// displacements in the head's frame (Rᵀ(m − t) − m_rest).
struct ShellFrame {
  RigidTransform rigid;
  std::vector<glm::dvec3> displacements;
  std::vector<glm::dvec3> rest_scratch, scratch;  // for the rigid fit over a subset
};
// Fills `frame` (no allocation once sized) from the rest markers and this frame's markers; the rigid
// motion is that of the markers `rigid_markers` names (all when it is empty).
void shell_frame(std::span<const glm::dvec3> rest_markers, std::span<const glm::dvec3> markers,
                 std::span<const int> rigid_markers, ShellFrame& frame);

class ShellDeformer final : public MeshDeformer {
 public:
  DeformerKind kind() const override { return DeformerKind::shell; }
  // One position per marker, scene units, finite.
  void deform(std::span<const glm::dvec3> markers) override;

  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  // From the deformation gradients (gradient_texture_frame, the rigid rotation taken out for the strain).
  void texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                      std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) override;
  const RigidTransform& rigid_motion() const { return frame_.rigid; }
  const ShellFrame& frame() const { return frame_; }

  const ShellWeights& weights() const { return weights_; }
  const std::vector<glm::dvec3>& rest_markers() const { return rest_markers_; }
  // The markers whose rigid motion is the head's (all but the ignored ones; empty: all).
  const std::vector<int>& rigid_markers() const { return rigid_markers_; }
  const ShellReport& report() const { return report_; }
  int threads() const override { return parallel_->threads(); }
  ParallelFor* parallel() override { return parallel_.get(); }
  void skip_vertices(const std::vector<bool>& skipped) override;

 private:
  friend Expected<ShellDeformer> make_shell_deformer(const Mesh&, std::span<const SurfacePoint>,
                                                     std::span<const std::string>, const std::vector<bool>&,
                                                     const ShellOptions&);
  ShellDeformer() = default;

 public:
  ShellDeformer(ShellDeformer&&) noexcept = default;
  ShellDeformer& operator=(ShellDeformer&&) noexcept = default;

 private:
  void deform_range(size_t begin, size_t end);
  // The tangent images F e1, F e2 of vertex i in the head's frame, for the last deform().
  std::array<glm::dvec3, 2> tangent_images(size_t i) const;

  // The per-frame sum in single precision, four lanes at a time: per entry (weight, slope.x, slope.y, 0),
  // per marker its displacement; rows that keep all weights (the markers' own triangles) add their
  // positions in double precision, so that the markers stay exact.
  std::vector<Lanes> packed_, lane_displacements_;
  std::vector<char> full_row_;
  std::vector<int> placed_;  // the vertices deform() places, ascending (all but the skipped ones)

  std::vector<glm::dvec3> rest_positions_, rest_normals_, rest_markers_;
  std::vector<int> rigid_markers_;
  ShellWeights weights_;
  ShellReport report_;
  ShellFrame frame_;
  std::vector<glm::dvec3> positions_, normals_;
  std::unique_ptr<ParallelFor> parallel_;
};

// `markers`: each marker's place on `rest`; `names` (one per marker, or empty) for messages. `region`: per vertex, or
// empty for all. A region piece that no marker reaches (an eye caught by a region brush, say) moves rigidly and is
// reported. Errors, naming what is wrong: fewer than 3 markers, a marker outside the mesh, two markers constraining
// the same point, a non-manifold region edge, a system that cannot be solved.
Expected<ShellDeformer> make_shell_deformer(const Mesh& rest, std::span<const SurfacePoint> markers,
                                            std::span<const std::string> names, const std::vector<bool>& region,
                                            const ShellOptions& options = {});

}  // namespace facewarp
