// What every deformer offers the rest of facewarp: bound once to a rest mesh and its markers, then per
// frame the markers' positions in, positions and normals of every mesh vertex out, and, for the wrinkle
// model and the strain pictures, the texture frame pushed onto the deformed skin with the strain in it.
// The BIDS, thin-shell and RBF deformers implement it; app/scene_deformer.h makes the one a scene names.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/strain.h"

namespace facewarp {

enum class DeformerKind { bids, shell, rbf };
// Every kind, in the order the studio, the command line and the benchmark list them: the one list of
// deformers that the scene file, its commands and the options read.
inline constexpr std::array<DeformerKind, 3> deformer_kinds = {DeformerKind::bids, DeformerKind::shell,
                                                               DeformerKind::rbf};
inline const char* to_string(DeformerKind kind) {  // "bids", "shell", "rbf"
  switch (kind) {
    case DeformerKind::bids:
      return "bids";
    case DeformerKind::shell:
      return "shell";
    case DeformerKind::rbf:
      return "rbf";
  }
  return "bids";
}

class ParallelFor;

class MeshDeformer {
 public:
  virtual ~MeshDeformer() = default;
  virtual DeformerKind kind() const = 0;
  // One position per marker, scene units, finite (fill gaps first). A frame does not allocate.
  virtual void deform(std::span<const glm::dvec3> markers) = 0;
  virtual const std::vector<glm::dvec3>& positions() const = 0;
  virtual const std::vector<glm::dvec3>& normals() const = 0;
  // Per vertex, for the last deform(): the texture's axes pushed onto the deformed surface and the
  // strain in the rest texture frame (TextureStrain). `derivatives` are the rest mesh's ∂x/∂s, ∂x/∂t
  // per vertex (vertex_texture_derivatives). Both outputs are resized.
  virtual void texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                              std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) = 0;
  virtual int threads() const = 0;
  // The deformer's threads, for a layer's passes to share (null: the layer makes its own).
  virtual ParallelFor* parallel() { return nullptr; }
  // Vertices (per mesh vertex) that a later layer places on every frame, the mesh's pieces: the deformer
  // may leave them out, and its positions and normals there are then left as they were. By default it
  // places them anyway.
  virtual void skip_vertices(const std::vector<bool>& /*skipped*/) {}
  // The deformer itself under any layer that moves the mesh's other pieces (app/scene_deformer.h).
  virtual const MeshDeformer& base() const { return *this; }
};

// The vertices of 0 … count − 1 that `skipped` (per vertex, or shorter) does not name, ascending: those
// a deformer places after skip_vertices.
std::vector<int> placed_vertices(size_t count, const std::vector<bool>& skipped);

// The normal `n` under a map with Jacobian `f`: cof(f) n = det(f) f⁻ᵀ n without dividing by a determinant
// that may vanish, its sign keeping the orientation where the map folds; unit (n where the map is singular).
glm::dvec3 deformed_normal(const glm::dmat3& f, const glm::dvec3& n);

// The rest texture frame at a vertex: ∂x/∂s made a unit tangent `s` (orthogonal to `rest_normal`) and the
// unit tangent `t` orthogonal to it on the side of ∂x/∂t. False (s, t untouched) where ∂x/∂s has no
// tangent part or there is no normal.
bool rest_texture_frame(const glm::dvec3& rest_normal, const std::array<glm::dvec3, 2>& derivatives, glm::dvec3& s,
                        glm::dvec3& t);

// The texture frame and strain of a deformation gradient: the rest frame is ∂x/∂s made a unit tangent
// (orthogonal to `rest_normal`) and the unit tangent orthogonal to it on the side of ∂x/∂t; its axes are
// pushed by `gradient` (world space), and the strain is measured on `rotation`ᵀ × `gradient` (the
// deformation with a rotation taken out; the Green measure does not depend on it).
void gradient_texture_frame(const glm::dmat3& gradient, const glm::dmat3& rotation, const glm::dvec3& rest_normal,
                            const std::array<glm::dvec3, 2>& derivatives, const StrainOptions& options,
                            TextureStrain& strain, std::array<glm::dvec3, 2>& axes);

}  // namespace facewarp
