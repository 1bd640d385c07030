// The BIDS deformer (Sect. 2.5): keeps a binding and, per frame, rebuilds the control surface S' from
// the marker positions and places every vertex at q' = s'(u, v) + T' a + B' b + h N' (a = b = 0 for
// bound vertices), with its normal turned by the same frame. Vertices outside the coverage blend
// towards, and rigid vertices follow, the markers' best rigid motion. Multithreaded; a frame does not
// allocate.
#pragma once

#include <span>
#include <vector>

#include "geometry/binding.h"
#include "geometry/control_surface.h"
#include "geometry/mesh_deformer.h"
#include "geometry/parallel.h"
#include "geometry/rigid_transform.h"

namespace facewarp {

// Where BIDS places a vertex on S' (its micro-patches `patches`), and its normal: a rigid vertex follows
// `rigid`, the markers' best rigid motion; one outside the coverage blends towards it by its weight.
struct PlacedVertex {
  glm::dvec3 position, normal;
};
inline PlacedVertex place_bound_vertex(const VertexBinding& b, const std::vector<CubicTriangle>& patches,
                                       const RigidTransform& rigid, const glm::dvec3& rest_position,
                                       const glm::dvec3& rest_normal) {
  if (b.status == BindStatus::rigid) return {rigid.apply(rest_position), rigid.rotation * rest_normal};
  FootFrame f = foot_frame(patches[b.patch], b.u, b.v);
  glm::dvec3 p = f.position + b.offset.x * f.tangent + b.offset.y * f.bitangent + b.offset.z * f.normal;
  glm::dvec3 n = b.normal.x * f.tangent + b.normal.y * f.bitangent + b.normal.z * f.normal;
  if (b.weight < 1.0) {
    glm::dvec3 rigid_position = rigid.apply(rest_position), rigid_normal = rigid.rotation * rest_normal;
    p = rigid_position + b.weight * (p - rigid_position);
    n = glm::normalize(rigid_normal + b.weight * (n - rigid_normal));
  }
  return {p, n};
}

class BidsDeformer final : public MeshDeformer {
 public:
  // `surface` is copied and updated per frame; `rest` gives the rigid vertices' positions and normals.
  BidsDeformer(const ControlSurface& surface, Binding binding, const Mesh& rest, EdgeOffsets offsets = {},
               int threads = 0);

  DeformerKind kind() const override { return DeformerKind::bids; }
  // One position per marker, scene units.
  void deform(std::span<const glm::dvec3> markers) override;

  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  // Strain of S' against S at each vertex's foot (vertex_strains) and the texture axes pushed onto S'
  // (texture_axes); vertices without a patch keep their rest derivatives and no strain.
  void texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                      std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) override;
  const ControlSurface& surface() const { return surface_; }
  const Binding& binding() const { return binding_; }
  int threads() const override { return parallel_.threads(); }
  ParallelFor* parallel() override { return &parallel_; }
  void skip_vertices(const std::vector<bool>& skipped) override;

 private:
  ControlSurface rest_surface_, surface_;
  Binding binding_;
  std::vector<TextureDirections> directions_;  // for texture_frames, made at its first call
  EdgeOffsets offsets_;
  std::vector<glm::dvec3> rest_positions_, rest_normals_, positions_, normals_;
  RigidTransform rigid_;  // this frame's best rigid motion of the markers
  std::vector<int> placed_;  // the vertices deform() places, ascending (all but the skipped ones)
  ParallelFor parallel_;
};

}  // namespace facewarp
