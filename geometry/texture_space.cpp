#include "geometry/texture_space.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/mat2x2.hpp>

namespace facewarp {

TexelCoverage rasterize_uvs(const Mesh& mesh, int width, int height, int dilation, const std::vector<bool>& triangles) {
  TexelCoverage coverage;
  coverage.width = width;
  coverage.height = height;
  coverage.texels.assign(static_cast<size_t>(width) * static_cast<size_t>(height), SurfacePoint{});
  coverage.inside.assign(coverage.texels.size(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!triangles.empty() && !triangles[t]) continue;
    // Corners in texel units, y down.
    std::array<glm::dvec2, 3> p;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2& uv = mesh.corner_uvs[3 * t + k];
      p[k] = {uv.x * width - 0.5, (1.0 - uv.y) * height - 0.5};
    }
    double area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
    if (std::abs(area) < 1e-14) continue;
    int x0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0].x, p[1].x, p[2].x}))));
    int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({p[0].x, p[1].x, p[2].x}))));
    int y0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0].y, p[1].y, p[2].y}))));
    int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max({p[0].y, p[1].y, p[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        auto edge = [&](const glm::dvec2& a, const glm::dvec2& b) {
          return ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / area;
        };
        double w0 = edge(p[1], p[2]), w1 = edge(p[2], p[0]), w2 = 1.0 - w0 - w1;
        const double tolerance = -1e-9;
        if (w0 < tolerance || w1 < tolerance || w2 < tolerance) continue;
        size_t index = static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
        coverage.texels[index] = {static_cast<int>(t), {w0, w1, w2}};
        coverage.inside[index] = 1;
      }
  }
  for (int pass = 0; pass < dilation; ++pass) {
    std::vector<SurfacePoint> next = coverage.texels;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        size_t index = static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
        if (coverage.texels[index].triangle >= 0) continue;
        static constexpr int offsets[8][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, 1}, {-1, 1}, {1, -1}};
        for (const auto& offset : offsets) {
          int nx = x + offset[0], ny = y + offset[1];
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          const SurfacePoint& neighbour =
              coverage.texels[static_cast<size_t>(ny) * static_cast<size_t>(width) + static_cast<size_t>(nx)];
          if (neighbour.triangle >= 0) {
            next[index] = neighbour;
            break;
          }
        }
      }
    coverage.texels = std::move(next);
  }
  return coverage;
}

std::vector<std::array<glm::dvec3, 2>> vertex_texture_derivatives(const Mesh& mesh) {
  std::vector<std::array<glm::dvec3, 2>> sums(mesh.positions.size(), {glm::dvec3(0.0), glm::dvec3(0.0)});
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& c = mesh.triangles[t];
    glm::dvec3 e1 = mesh.positions[c[1]] - mesh.positions[c[0]], e2 = mesh.positions[c[2]] - mesh.positions[c[0]];
    glm::dvec2 d1 = mesh.corner_uvs[3 * t + 1] - mesh.corner_uvs[3 * t];
    glm::dvec2 d2 = mesh.corner_uvs[3 * t + 2] - mesh.corner_uvs[3 * t];
    double det = d1.x * d2.y - d2.x * d1.y;
    double area = 0.5 * glm::length(glm::cross(e1, e2));
    if (std::abs(det) < 1e-300 || area <= 0.0) continue;
    // [e1 e2] = [x_s x_t] [d1 d2]  →  [x_s x_t] = [e1 e2] [d1 d2]⁻¹.
    glm::dvec3 dx_ds = (d2.y * e1 - d1.y * e2) / det;
    glm::dvec3 dx_dt = (-d2.x * e1 + d1.x * e2) / det;
    for (int k = 0; k < 3; ++k) {
      sums[c[k]][0] += area * dx_ds;
      sums[c[k]][1] += area * dx_dt;
    }
  }
  // Normalise the weights: the mean, not the sum, keeps units of scene length per texture unit.
  std::vector<double> weights(mesh.positions.size(), 0.0);
  for (const auto& c : mesh.triangles) {
    double area = 0.5 * glm::length(glm::cross(mesh.positions[c[1]] - mesh.positions[c[0]],
                                               mesh.positions[c[2]] - mesh.positions[c[0]]));
    for (int k = 0; k < 3; ++k) weights[c[k]] += area;
  }
  for (size_t v = 0; v < sums.size(); ++v)
    if (weights[v] > 0.0) {
      sums[v][0] /= weights[v];
      sums[v][1] /= weights[v];
    }
  return sums;
}

Mesh with_projection_uvs(const Mesh& mesh, const Projection& projection, const std::vector<bool>& region) {
  std::vector<glm::dvec2> domain(mesh.positions.size());
  glm::dvec2 low(std::numeric_limits<double>::max()), high(std::numeric_limits<double>::lowest());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    domain[v] = projection.project(mesh.positions[v]);
    if (!region.empty() && !region[v]) continue;
    low = glm::min(low, domain[v]);
    high = glm::max(high, domain[v]);
  }
  double size = std::max({high.x - low.x, high.y - low.y, 1e-300});
  glm::dvec2 centre = 0.5 * (low + high);
  Mesh result = mesh;
  result.corner_uvs.resize(3 * mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      result.corner_uvs[3 * t + k] = glm::dvec2(0.5) + (domain[mesh.triangles[t][k]] - centre) / size;
  return result;
}

}  // namespace facewarp
