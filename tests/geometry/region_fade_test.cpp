// The fade beyond a region: the full field in the region and on the markers' triangles, the smoothstep
// of the distance along the mesh across the band, nothing beyond it, UV seams crossed as if welded, and a
// shallow band through an opening.
#include "geometry/region_fade.h"

#include <array>
#include <cmath>

#include <gtest/gtest.h>

namespace facewarp {
namespace {

// A flat strip of unit squares, `columns` wide and `rows` tall, split into triangles along one diagonal.
Mesh strip(int columns, int rows) {
  Mesh mesh;
  auto index = [&](int i, int j) { return j * (columns + 1) + i; };
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i <= columns; ++i) mesh.positions.push_back({static_cast<double>(i), static_cast<double>(j), 0.0});
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) mesh.triangle_polygon.push_back(static_cast<int>(t));
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
  return mesh;
}

double smoothstep_fade(double d, double width) {
  const double t = d / width;
  return 1.0 - t * t * (3.0 - 2.0 * t);
}

TEST(RegionFade, TheFieldFadesWithTheDistanceAlongTheMesh) {
  const int columns = 4, rows = 20;
  Mesh mesh = strip(columns, rows);
  std::vector<bool> region(mesh.positions.size(), false);
  for (size_t v = 0; v < mesh.positions.size(); ++v) region[v] = mesh.positions[v].y <= 5.0;
  const RegionFade fade = fade_beyond_region(mesh, region, {}, 6.0);
  int band = 0;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    // Rows above the region are reached straight up the strip's vertical edges.
    const double d = std::max(0.0, mesh.positions[v].y - 5.0);
    EXPECT_EQ(fade.covered[v], d <= 6.0) << v;
    EXPECT_NEAR(fade.keep[v], d <= 6.0 ? smoothstep_fade(d, 6.0) : 0.0, 1e-12) << v;
    band += d > 0.0 && d <= 6.0;
  }
  EXPECT_EQ(fade.band_vertices, band);
  // The markers' own triangles keep the full field even outside the region.
  const SurfacePoint marker{static_cast<int>(2 * (columns * 12 + 1)), {0.3, 0.3, 0.4}};  // a triangle of row 12
  const RegionFade with_marker = fade_beyond_region(mesh, region, std::span(&marker, 1), 6.0);
  for (int v : mesh.triangles[marker.triangle]) {
    EXPECT_TRUE(with_marker.covered[v]);
    EXPECT_EQ(with_marker.keep[v], 1.0);
  }
  // Without a region (every vertex), nothing fades.
  const RegionFade everything = fade_beyond_region(mesh, {}, {}, 6.0);
  EXPECT_EQ(everything.keep, std::vector<double>(mesh.positions.size(), 1.0));
}

TEST(RegionFade, AUvSeamIsCrossedAsIfWelded) {
  // A strip 2 wide and 16 tall cut at y = 8 into two pieces: the upper one has its own copies of the seam's
  // vertices, and the pieces' texture coordinates differ there (a UV seam, not a slit).
  const int per_row = 3, rows = 16, seam = 8;
  Mesh mesh;
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i < per_row; ++i) mesh.positions.push_back({static_cast<double>(i), static_cast<double>(j), 0.0});
  const int copy = static_cast<int>(mesh.positions.size());
  for (int i = 0; i < per_row; ++i) mesh.positions.push_back({static_cast<double>(i), static_cast<double>(seam), 0.0});
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < per_row - 1; ++i) {
      const bool upper = j >= seam;
      auto index = [&](int ii, int jj) { return upper && jj == seam ? copy + ii : jj * per_row + ii; };
      for (const auto& t : {std::array{index(i, j), index(i + 1, j), index(i + 1, j + 1)},
                            std::array{index(i, j), index(i + 1, j + 1), index(i, j + 1)}}) {
        mesh.triangles.push_back(t);
        for (int v : t)
          mesh.corner_uvs.push_back({mesh.positions[v].x / 4.0 + (upper ? 0.5 : 0.0), mesh.positions[v].y / 16.0});
      }
    }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) mesh.triangle_polygon.push_back(static_cast<int>(t));
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
  std::vector<bool> region(mesh.positions.size(), false);
  for (size_t v = 0; v < mesh.positions.size(); ++v) region[v] = mesh.positions[v].y <= 4.0;
  const RegionFade fade = fade_beyond_region(mesh, region, {}, 8.0);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const double d = std::max(0.0, mesh.positions[v].y - 4.0);
    EXPECT_NEAR(fade.keep[v], d <= 8.0 ? smoothstep_fade(d, 8.0) : 0.0, 1e-12) << v;
  }
}

// An opening on the region's border (a mouth loop at its inner lips): the band through it is a quarter of
// the loop's size deep, so that it does not reach on into what lies behind the opening; elsewhere on the
// border the band keeps its width.
TEST(RegionFade, TheBandThroughAnOpeningIsAsShallowAsTheOpeningIsSmall) {
  const int columns = 40, rows = 20;
  Mesh mesh = strip(columns, rows);
  auto at = [&](int i, int j) { return static_cast<size_t>(j * (columns + 1) + i); };
  std::vector<bool> region(mesh.positions.size(), false);
  for (size_t v = 0; v < mesh.positions.size(); ++v) region[v] = mesh.positions[v].y <= 5.0;
  const std::vector<std::vector<glm::dvec3>> openings = {
      {{0.0, 5.0, 0.0}, {16.0, 5.0, 0.0}, {16.0, 4.0, 0.0}, {0.0, 4.0, 0.0}}};
  const double opening_width = 0.25 * std::sqrt(257.0);
  const RegionFade fade = fade_beyond_region(mesh, region, {}, 6.0, openings);
  // Straight up from the loop: the opening's band, and nothing beyond it.
  EXPECT_NEAR(fade.keep[at(2, 6)], smoothstep_fade(1.0, opening_width), 1e-12);
  EXPECT_FALSE(fade.covered[at(2, 10)]);
  EXPECT_EQ(fade.keep[at(2, 10)], 0.0);
  // Far along the border, the full width.
  EXPECT_NEAR(fade.keep[at(35, 8)], smoothstep_fade(3.0, 6.0), 1e-12);
  // Without the opening, the full width everywhere.
  const RegionFade plain = fade_beyond_region(mesh, region, {}, 6.0);
  EXPECT_NEAR(plain.keep[at(2, 10)], smoothstep_fade(5.0, 6.0), 1e-12);
}

}  // namespace
}  // namespace facewarp
