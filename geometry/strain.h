// Skin strain of the deformed control surface S' against the rest surface S (Sect. 3.2, Eqs. 5–6):
// per micro-patch, the displacement is the difference of the two Bézier nets; its Jacobian in the
// barycentric tangent basis {s_,u, s_,v} (s_,l = ∂s/∂l − ∂s/∂w) gives the strain, which is eigen-
// decomposed with its positive (stretching) part clamped to 0 and expressed in texture coordinates
// (s, t). Per vertex it needs only static data (the binding's patch, u, v and the vertex's
// TextureDirections) and the two patches, so a vertex shader can evaluate it the same way.
#pragma once

#include <array>
#include <span>
#include <vector>

#include <glm/mat2x2.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/bezier_triangle.h"
#include "geometry/binding.h"
#include "geometry/control_surface.h"
#include "geometry/mesh.h"

namespace facewarp {

// `linear` is the report's infinitesimal strain: the symmetric part of the displacement Jacobian,
// E = ½(Aᵀ G + Gᵀ A) with A = [s_,u s_,v] of S and G the same derivatives of the displacement S' − S.
// It is zero for translations but not for finite rotations (a turn by θ reads as a compression of
// 1 − cos θ), so the default adds the quadratic term, E = ½(A'ᵀ A' − Aᵀ A) (Green–Lagrange), which
// agrees with `linear` to first order and is exactly zero for every rigid motion of the markers.
enum class StrainMeasure { green, linear };

struct StrainOptions {
  StrainMeasure measure = StrainMeasure::green;
  bool compression_only = true;  // clamp positive eigenvalues to 0 (the wrinkle model's input)
};

// Strain in an orthonormal frame of the rest tangent plane aligned with the texture: ss and tt are
// the normal strains along s and t, st = γ_st = 2 ε_st the engineering shear. Dimensionless; negative
// is compression.
struct TextureStrain {
  double ss = 0.0, tt = 0.0, st = 0.0;
};

// Covariant strain in the patch's barycentric tangent basis at (u, v): for a parameter step δ,
// δᵀ E δ = ½ (|δx'|² − |δx|²) (green) or its linearisation (linear). Column-major, symmetric.
glm::dmat2 parameter_strain(const CubicTriangle& rest, const CubicTriangle& deformed, double u, double v,
                            StrainMeasure measure);

// A symmetric 2×2 tensor eigen-decomposed, its positive eigenvalues set to 0, recomposed.
glm::dmat2 clamp_to_compression(const glm::dmat2& tensor);

// The texture directions at a point of a patch, in the patch's parameter coordinates: with
// A = [s_,u s_,v] of the rest patch there, A·s and A·t are orthonormal, in the tangent plane, A·s along
// ∂x/∂s and A·t on the side of ∂x/∂t (so mirrored UV charts keep their handedness). The chain rule
// (u, v) → S → (s, t) in one 2×2 matrix [s t].
struct TextureDirections {
  glm::dvec2 s{0.0}, t{0.0};
};
TextureDirections texture_directions(const CubicTriangle& rest, double u, double v, const glm::dvec3& dx_ds,
                                     const glm::dvec3& dx_dt);

TextureStrain texture_strain(const CubicTriangle& rest, const CubicTriangle& deformed, double u, double v,
                             const TextureDirections& directions, const StrainOptions& options = {});

// The texture directions pushed onto a (deformed) patch at (u, v): A'·s and A'·t, 3-D. On S they are
// orthonormal; on S' they are the material's texture axes after the deformation (tangent-space frames
// of normal maps on the warped mesh are built from them).
std::array<glm::dvec3, 2> texture_axes(const CubicTriangle& patch, double u, double v,
                                       const TextureDirections& directions);

// Per mesh vertex, its TextureDirections at its binding's foot (zero for vertices without a patch),
// from ∂x/∂s, ∂x/∂t of the mesh's UV map (vertex_texture_derivatives). The mesh must have UVs.
std::vector<TextureDirections> vertex_texture_directions(const Mesh& mesh, const ControlSurface& rest,
                                                         const Binding& binding);

// Per mesh vertex, the strain of `deformed` against `rest` at its foot. Vertices fading to rigid
// motion beyond S's border (weight < 1) get weight × strain; rigid vertices 0. `strains` is resized.
void vertex_strains(const ControlSurface& rest, const ControlSurface& deformed, const Binding& binding,
                    std::span<const TextureDirections> directions, const StrainOptions& options,
                    std::vector<TextureStrain>& strains);

}  // namespace facewarp
