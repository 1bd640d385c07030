// The comparison deformer: radial basis functions on the markers (Noh et al. 2000 style, as riggers use
// today) move every mesh vertex by a polyharmonic interpolant of the marker displacements plus an affine
// part, with no control surface or binding in between. Built once per rest pose, then one call per frame.
#pragma once

#include <cstddef>
#include <memory>
#include <span>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/expected.h"

namespace facewarp {

struct RbfOptions {
  enum class Kernel {
    linear,  // φ(r) = r: biharmonic in 3-D, the most local; continuous but with a crease at each marker
    cubic,   // φ(r) = r³: triharmonic, C2 everywhere, smoother and less local
  } kernel = Kernel::linear;
  // Smoothing λ ≥ 0 on the kernel diagonal, in kernel units (scene units for linear, scene units³ for
  // cubic); 0 = exact interpolation. Applied with the sign that keeps the system definite (for r, whose
  // conditionally definite form is −r, it is subtracted), so every λ gives a smoothing spline. Affine
  // motions are reproduced exactly for every λ.
  double regularization = 0.0;
  int threads = 0;  // 0 = hardware concurrency; small meshes use fewer (≥ 2048 vertices per thread)
  // Each vertex's row of the influence matrix (m floats) is precomputed when all rows fit in this many
  // bytes (26,719 vertices × 100 markers = 10.7 MB); beyond it, as for 400k vertices, each frame evaluates
  // the kernel per vertex instead. Both give the same result to ~1e-6 of the non-affine part of the
  // motion; affine motions are exact in both.
  std::size_t max_influence_bytes = std::size_t{64} << 20;
};

// Made by make_rbf_deformer; movable, and a moved-from deformer may only be assigned to or destroyed.
class RbfDeformer {
 public:
  ~RbfDeformer();
  RbfDeformer(RbfDeformer&&) noexcept;
  RbfDeformer& operator=(RbfDeformer&&) noexcept;

  // Deformed positions of all vertices for the given marker positions (one per marker, in the order of
  // the rest markers, scene units, finite: fill gaps first). Allocation-free; not reentrant.
  void deform(std::span<const glm::dvec3> markers, std::span<glm::dvec3> vertices_out);
  // Deformed vertex normals under the map of the last deform() (identity before the first): each rest
  // normal times the inverse transpose of the map's Jacobian at its rest vertex, renormalised. With the
  // linear kernel, a vertex exactly on a marker takes the one-sided limit without that marker's cone.
  void deform_normals(std::span<const glm::dvec3> rest_normals, std::span<glm::dvec3> normals_out);
  // The map's Jacobian at every rest vertex for the last deform() (identity before the first).
  void deform_gradients(std::span<glm::dmat3> out);

  int marker_count() const;
  int vertex_count() const;
  bool precomputed_influence() const;  // which of the two per-frame evaluations max_influence_bytes chose

 private:
  struct Impl;
  explicit RbfDeformer(std::unique_ptr<Impl> impl);
  friend Expected<RbfDeformer> make_rbf_deformer(std::span<const glm::dvec3>, std::span<const glm::dvec3>, RbfOptions);
  std::unique_ptr<Impl> impl_;
};

// Factorises the interpolation system for the rest markers (scene units) and precomputes what each rest
// vertex needs. Fails, with the marker indices at fault, for fewer than 4 markers, coincident markers,
// coplanar or collinear markers (the affine part is then undetermined), non-finite input, or a negative
// or non-finite regularization.
Expected<RbfDeformer> make_rbf_deformer(std::span<const glm::dvec3> rest_markers,
                                        std::span<const glm::dvec3> rest_vertices, RbfOptions options = {});

}  // namespace facewarp
