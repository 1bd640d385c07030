// The mesh's texture space: which mesh triangle (and barycentric point) each texel of a W×H map
// covers, ∂x/∂s and ∂x/∂t of the UV map per vertex, and texture coordinates from the 2-D projection
// for meshes without UVs. Texel (x, y) is centred at s = (x + ½)/W, t = 1 − (y + ½)/H: row 0 is the top
// of the picture (t near 1), as image files store it.
#pragma once

#include <array>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/mesh.h"
#include "geometry/projection.h"

namespace facewarp {

struct TexelCoverage {
  int width = 0, height = 0;
  // Row-major, one per texel; triangle -1 where no triangle covers the texel's centre.
  std::vector<SurfacePoint> texels;
  // Per texel: 1 if its centre is inside a triangle, 0 if uncovered or filled in by dilation.
  std::vector<unsigned char> inside;
};

// Rasterises the mesh's corner UVs, only the triangles set in `triangles` (all when empty: heads
// often map eyes, teeth and the back of the head onto the face's UVs); where UV triangles overlap, the
// later triangle wins. `dilation` extends every chart by that many texels (copying the nearest
// covered texel's surface point), so that bilinear sampling at a chart's border never reads an empty
// texel. The mesh must have UVs.
TexelCoverage rasterize_uvs(const Mesh& mesh, int width, int height, int dilation = 2,
                            const std::vector<bool>& triangles = {});

// Value at a surface point of a per-vertex quantity (barycentric interpolation).
template <class T>
T interpolate(const Mesh& mesh, const SurfacePoint& point, std::span<const T> values) {
  const auto& c = mesh.triangles[point.triangle];
  return point.barycentric.x * values[c[0]] + point.barycentric.y * values[c[1]] + point.barycentric.z * values[c[2]];
}

// Per vertex ∂x/∂s and ∂x/∂t (3-D, scene units per texture unit): the area-weighted mean of its
// triangles' affine UV maps; zero where no incident triangle has a non-degenerate UV map.
std::vector<std::array<glm::dvec3, 2>> vertex_texture_derivatives(const Mesh& mesh);

// The mesh with corner UVs from the projection's 2-D domain: the domain positions of the vertices
// in `region` (all when empty) scaled uniformly into [0, 1]² and centred.
Mesh with_projection_uvs(const Mesh& mesh, const Projection& projection, const std::vector<bool>& region = {});

}  // namespace facewarp
