#include "geometry/strain.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "geometry/texture_space.h"

namespace facewarp {

glm::dmat2 parameter_strain(const CubicTriangle& rest, const CubicTriangle& deformed, double u, double v,
                            StrainMeasure measure) {
  PatchSample r = evaluate(rest, u, v), d = evaluate(deformed, u, v);
  // The derivatives of the displacement interpolant (the net S' − S) are d − r, by linearity.
  std::array<glm::dvec3, 2> a = {r.du, r.dv}, g = {d.du - r.du, d.dv - r.dv};
  glm::dmat2 e(0.0);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      e[j][i] = 0.5 * (glm::dot(a[i], g[j]) + glm::dot(g[i], a[j]));
      if (measure == StrainMeasure::green) e[j][i] += 0.5 * glm::dot(g[i], g[j]);
    }
  return e;
}

glm::dmat2 clamp_to_compression(const glm::dmat2& tensor) {
  double a = tensor[0][0], b = 0.5 * (tensor[1][0] + tensor[0][1]), c = tensor[1][1];
  double mean = 0.5 * (a + c), radius = std::hypot(0.5 * (a - c), b);
  double large = std::min(mean + radius, 0.0), small = std::min(mean - radius, 0.0);
  double angle = 0.5 * std::atan2(2.0 * b, a - c);
  glm::dvec2 first(std::cos(angle), std::sin(angle)), second(-first.y, first.x);
  return large * glm::outerProduct(first, first) + small * glm::outerProduct(second, second);
}

namespace {

// Parameter coordinates q of a tangent vector x = A q (least squares, exact in the tangent plane).
glm::dvec2 to_parameters(const glm::dvec3& du, const glm::dvec3& dv, const glm::dvec3& x) {
  double a = glm::dot(du, du), b = glm::dot(du, dv), c = glm::dot(dv, dv);
  double det = a * c - b * b;
  if (det <= 0.0) return glm::dvec2(0.0);
  double pu = glm::dot(du, x), pv = glm::dot(dv, x);
  return {(c * pu - b * pv) / det, (a * pv - b * pu) / det};
}

}  // namespace

TextureDirections texture_directions(const CubicTriangle& rest, double u, double v, const glm::dvec3& dx_ds,
                                     const glm::dvec3& dx_dt) {
  PatchSample r = evaluate(rest, u, v);
  const glm::dvec3& n = r.normal;
  glm::dvec3 s = dx_ds - glm::dot(dx_ds, n) * n;
  if (glm::length(s) == 0.0) return {};
  s = glm::normalize(s);
  glm::dvec3 t = dx_dt - glm::dot(dx_dt, n) * n - glm::dot(dx_dt, s) * s;
  // A degenerate ∂x/∂t: the axis of the same handedness as the surface's normal.
  t = glm::length(t) > 0.0 ? glm::normalize(t) : glm::cross(n, s);
  return {to_parameters(r.du, r.dv, s), to_parameters(r.du, r.dv, t)};
}

TextureStrain texture_strain(const CubicTriangle& rest, const CubicTriangle& deformed, double u, double v,
                             const TextureDirections& directions, const StrainOptions& options) {
  glm::dmat2 e = parameter_strain(rest, deformed, u, v, options.measure);
  // With [s t] orthonormal in 3-D, Qᵀ E Q is the strain in that orthonormal frame.
  glm::dmat2 q(directions.s, directions.t);
  glm::dmat2 frame = glm::transpose(q) * e * q;
  if (options.compression_only) frame = clamp_to_compression(frame);
  return {frame[0][0], frame[1][1], frame[1][0] + frame[0][1]};
}

std::array<glm::dvec3, 2> texture_axes(const CubicTriangle& patch, double u, double v,
                                       const TextureDirections& directions) {
  PatchSample sample = evaluate(patch, u, v);
  return {directions.s.x * sample.du + directions.s.y * sample.dv,
          directions.t.x * sample.du + directions.t.y * sample.dv};
}

std::vector<TextureDirections> vertex_texture_directions(const Mesh& mesh, const ControlSurface& rest,
                                                         const Binding& binding) {
  auto derivatives = vertex_texture_derivatives(mesh);
  std::vector<TextureDirections> directions(mesh.positions.size());
  const auto& patches = rest.micro_patches();
  for (size_t i = 0; i < directions.size(); ++i) {
    const VertexBinding& b = binding.vertices[i];
    if (b.patch < 0) continue;
    directions[i] = texture_directions(patches[b.patch], b.u, b.v, derivatives[i][0], derivatives[i][1]);
  }
  return directions;
}

void vertex_strains(const ControlSurface& rest, const ControlSurface& deformed, const Binding& binding,
                    std::span<const TextureDirections> directions, const StrainOptions& options,
                    std::vector<TextureStrain>& strains) {
  strains.assign(binding.vertices.size(), TextureStrain{});
  const auto &rest_patches = rest.micro_patches(), &deformed_patches = deformed.micro_patches();
  for (size_t i = 0; i < strains.size(); ++i) {
    const VertexBinding& b = binding.vertices[i];
    if (b.patch < 0 || b.status == BindStatus::rigid) continue;
    TextureStrain s =
        texture_strain(rest_patches[b.patch], deformed_patches[b.patch], b.u, b.v, directions[i], options);
    strains[i] = {b.weight * s.ss, b.weight * s.tt, b.weight * s.st};
  }
}

}  // namespace facewarp
