// Tests of the import helpers on hand-made meshes: the unit guess for heads modelled in mm, cm, m and inches,
// welding of a cube split at its UV seams (and of nearly coincident vertices), pieces of a mesh made of two
// parts, and boundary loops of a grid with and without a hole.
//
//   3x3 grid (vertex numbers)      4x4 grid with the middle quad removed
//     6 - 7 - 8                      12 - 13 - 14 - 15
//     | / | / |                       |  /|  /|  /|
//     3 - 4 - 5                       8 - 9 - 10 - 11
//     | / | / |                       |  /|    |  /|
//     0 - 1 - 2                       4 - 5 - 6 -  7
//                                     |  /|  /|  /|
//                                     0 - 1 - 2 -  3
#include "geometry/mesh_setup.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

namespace facewarp {
namespace {

using Vec3 = glm::dvec3;

// An nx × ny vertex grid in z = 0, counter-clockwise seen from +z; one quad polygon (two triangles, diagonal
// from lower left to upper right) per cell, corner UVs equal to (x, y) / extent. Cells in `skip` are left out.
Mesh grid(int nx, int ny, double spacing = 1.0, std::vector<std::array<int, 2>> skip = {}) {
  Mesh mesh;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) mesh.positions.push_back({i * spacing, j * spacing, 0.0});
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      if (std::find(skip.begin(), skip.end(), std::array<int, 2>{i, j}) != skip.end()) continue;
      int a = j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      for (std::array<int, 3> t : {std::array<int, 3>{a, b, c}, std::array<int, 3>{a, c, d}}) {
        mesh.triangles.push_back(t);
        mesh.triangle_polygon.push_back(mesh.polygon_count);
        for (int v : t) mesh.corner_uvs.push_back(glm::dvec2(mesh.positions[v]) / (spacing * (nx - 1)));
      }
      ++mesh.polygon_count;
    }
  return mesh;
}

// The unit cube as six quads with four vertices each (split at every edge, as a UV atlas does), outward.
// Corner k of the cube is (k & 1, k >> 1 & 1, k >> 2 & 1); face f has file vertices 4 f … 4 f + 3.
constexpr std::array<std::array<int, 4>, 6> kCubeFaces = {
    {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}}};

Mesh split_cube(Vec3 offset = Vec3(0.0)) {
  Mesh mesh;
  for (int f = 0; f < 6; ++f) {
    for (int corner : kCubeFaces[f])
      mesh.positions.push_back(offset + Vec3(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1));
    const int base = 4 * f;
    const glm::dvec2 square[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (std::array<int, 3> t : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
      mesh.triangles.push_back({base + t[0], base + t[1], base + t[2]});
      mesh.triangle_polygon.push_back(f);
      for (int k : t) mesh.corner_uvs.push_back((square[k] + glm::dvec2(f, 0)) / 6.0);  // an atlas row
    }
  }
  mesh.polygon_count = 6;
  return mesh;
}

Mesh append(Mesh a, const Mesh& b) {
  const int offset = static_cast<int>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  for (int p : b.triangle_polygon) a.triangle_polygon.push_back(p + a.polygon_count);
  a.corner_uvs.insert(a.corner_uvs.end(), b.corner_uvs.begin(), b.corner_uvs.end());
  a.polygon_count += b.polygon_count;
  return a;
}

Mesh box(Vec3 size) {
  Mesh mesh;
  mesh.positions = {Vec3(0.0), size};
  return mesh;
}

TEST(MeshSetup, LengthUnitNamesAndScales) {
  EXPECT_STREQ(to_string(LengthUnit::mm), "mm");
  EXPECT_STREQ(to_string(LengthUnit::cm), "cm");
  EXPECT_STREQ(to_string(LengthUnit::m), "m");
  EXPECT_STREQ(to_string(LengthUnit::inch), "in");
  EXPECT_EQ(parse_length_unit("mm"), LengthUnit::mm);
  EXPECT_EQ(parse_length_unit("cm"), LengthUnit::cm);
  EXPECT_EQ(parse_length_unit("m"), LengthUnit::m);
  EXPECT_EQ(parse_length_unit("in"), LengthUnit::inch);
  EXPECT_EQ(parse_length_unit("inch"), LengthUnit::inch);
  EXPECT_EQ(parse_length_unit("CM"), LengthUnit::cm);
  EXPECT_EQ(parse_length_unit(""), std::nullopt);
  EXPECT_EQ(parse_length_unit("ft"), std::nullopt);
  EXPECT_EQ(parse_length_unit("mmm"), std::nullopt);
  EXPECT_EQ(centimetres_per_unit(LengthUnit::mm), 0.1);
  EXPECT_EQ(centimetres_per_unit(LengthUnit::cm), 1.0);
  EXPECT_EQ(centimetres_per_unit(LengthUnit::m), 100.0);
  EXPECT_EQ(centimetres_per_unit(LengthUnit::inch), 2.54);
  for (LengthUnit unit : {LengthUnit::mm, LengthUnit::cm, LengthUnit::m, LengthUnit::inch})
    EXPECT_EQ(parse_length_unit(to_string(unit)), unit);
}

TEST(MeshSetup, GuessesTheUnitThatMakesAHeadAbout25CmTall) {
  UnitsGuess mm = guess_units(box({150.0, 251.3, 180.0}));
  EXPECT_EQ(mm.unit, LengthUnit::mm);
  EXPECT_EQ(mm.height, 251.3);
  EXPECT_NEAR(mm.height_cm, 25.13, 1e-12);
  EXPECT_EQ(mm.explanation, "the head is 251.3 units tall: 25.1 cm if the units are mm (a head is 20-30 cm tall)");

  EXPECT_EQ(guess_units(box({15.0, 23.0, 18.0})).unit, LengthUnit::cm);
  UnitsGuess m = guess_units(box({0.15, 0.18, 0.24}));  // the largest extent counts, whatever its axis
  EXPECT_EQ(m.unit, LengthUnit::m);
  EXPECT_EQ(m.height, 0.24);
  EXPECT_NEAR(m.height_cm, 24.0, 1e-12);
  UnitsGuess inch = guess_units(box({6.0, 10.0, 7.0}));  // 25.4 cm beats 10 cm
  EXPECT_EQ(inch.unit, LengthUnit::inch);
  EXPECT_NEAR(inch.height_cm, 25.4, 1e-12);
  EXPECT_EQ(inch.explanation, "the head is 10 units tall: 25.4 cm if the units are in (a head is 20-30 cm tall)");

  UnitsGuess empty = guess_units(Mesh{});
  EXPECT_EQ(empty.unit, LengthUnit::cm);
  EXPECT_EQ(empty.height, 0.0);
  EXPECT_FALSE(empty.explanation.empty());
  EXPECT_FALSE(empty.plausible);

  // 786 units: 78.6 cm if mm, 7.9 m if cm: no unit makes it a head, and the user is told what to do.
  EXPECT_TRUE(mm.plausible);
  UnitsGuess bust = guess_units(box({500.0, 786.0, 400.0}));
  EXPECT_FALSE(bust.plausible);
  EXPECT_NE(bust.explanation.find("no unit makes it a head's size"), std::string::npos) << bust.explanation;
  EXPECT_NE(bust.explanation.find("landmarks will set the scale"), std::string::npos) << bust.explanation;
}

TEST(MeshSetup, WeldsACubeSplitAtItsUvSeams) {
  Mesh cube = split_cube();
  WeldMap weld = weld_coincident_vertices(cube);
  // Welded vertices in the order the cube's corners first appear: 0 2 3 1 (face 0), then 4 5 7 6 (face 1).
  EXPECT_EQ(weld.welded_of, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 0, 3, 5, 4, 1, 7, 6, 2, 0, 4, 7, 1, 3, 2, 6, 5}));
  EXPECT_EQ(weld.first_of, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(weld.welded_count(), 8);
  EXPECT_EQ(weld.duplicates(), 16);

  Mesh welded = welded_mesh(cube, weld);
  ASSERT_EQ(welded.positions.size(), 8u);
  for (int w = 0; w < 8; ++w) EXPECT_EQ(welded.positions[w], cube.positions[weld.first_of[w]]);
  ASSERT_EQ(welded.triangles.size(), 12u);
  for (size_t t = 0; t < 12; ++t)
    for (int i = 0; i < 3; ++i) EXPECT_EQ(welded.triangles[t][i], weld.welded_of[cube.triangles[t][i]]);
  EXPECT_EQ(welded.corner_uvs, cube.corner_uvs);
  EXPECT_EQ(welded.triangle_polygon, cube.triangle_polygon);
  EXPECT_EQ(welded.polygon_count, 6);
  EXPECT_TRUE(boundary_loops(welded).empty());
  EXPECT_EQ(boundary_loops(cube).size(), 6u);  // unwelded, each face is a piece with its own border
}

TEST(MeshSetup, WeldingDropsTrianglesThatCollapseAndRenumbersPolygons) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1 + 1e-9, 0, 0}, {1, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {1, 3, 2}, {3, 4, 2}};
  mesh.triangle_polygon = {0, 1, 2};
  mesh.polygon_count = 3;
  mesh.corner_uvs = {{0, 0}, {1, 0}, {0, 1}, {1, 0}, {1, 0}, {0, 1}, {1, 0}, {1, 1}, {0, 1}};
  WeldMap weld = weld_coincident_vertices(mesh);
  EXPECT_EQ(weld.welded_of, (std::vector<int>{0, 1, 2, 1, 3}));
  EXPECT_EQ(weld.first_of, (std::vector<int>{0, 1, 2, 4}));
  EXPECT_EQ(weld.duplicates(), 1);
  Mesh welded = welded_mesh(mesh, weld);
  EXPECT_EQ(welded.triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(welded.triangle_polygon, (std::vector<int>{0, 1}));
  EXPECT_EQ(welded.polygon_count, 2);
  EXPECT_EQ(welded.corner_uvs, (std::vector<glm::dvec2>{{0, 0}, {1, 0}, {0, 1}, {1, 0}, {1, 1}, {0, 1}}));

  // A zero tolerance welds exactly equal positions only.
  EXPECT_EQ(weld_coincident_vertices(mesh, 0.0).welded_count(), 5);
}

TEST(MeshSetup, WeldToleranceIsAFractionOfTheDiagonalAndIgnoresGridCells) {
  Mesh mesh;  // diagonal 1, so a fraction of 0.01 is a tolerance of 0.01
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0.499, 0, 0}, {0.501, 0, 0}, {0.3, 0, 0}, {0.311, 0, 0}};
  WeldMap weld = weld_coincident_vertices(mesh, 0.01);
  // 0.499 and 0.501 lie in different cells but within the tolerance; 0.3 and 0.311 are 0.011 apart.
  EXPECT_EQ(weld.welded_of, (std::vector<int>{0, 1, 2, 2, 3, 4}));
  EXPECT_EQ(weld.first_of, (std::vector<int>{0, 1, 2, 4, 5}));
  EXPECT_EQ(weld_coincident_vertices(mesh).welded_count(), 6);  // the default tolerance, 1e-7
}

TEST(MeshSetup, BoundaryLoopOfAGridRunsCounterClockwise) {
  Mesh mesh = grid(3, 3);
  EXPECT_EQ(boundary_loops(mesh), (std::vector<std::vector<int>>{{0, 1, 2, 5, 8, 7, 6, 3}}));
}

TEST(MeshSetup, BoundaryLoopsOfAGridWithAHole) {
  Mesh mesh = grid(4, 4, 1.0, {{1, 1}});
  // The outer border counter-clockwise, the hole the other way round (as its neighbouring triangles see it).
  EXPECT_EQ(boundary_loops(mesh),
            (std::vector<std::vector<int>>{{0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4}, {5, 9, 10, 6}}));
  std::vector<MeshPiece> pieces = mesh_pieces(mesh, weld_coincident_vertices(mesh));
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(pieces[0].vertices.size(), 16u);
  EXPECT_EQ(pieces[0].triangle_count, 16);
  EXPECT_EQ(pieces[0].boundary_loops, 2);
  EXPECT_FALSE(pieces[0].closed());
}

TEST(MeshSetup, PiecesOfAGridAndASplitCube) {
  Mesh mesh = append(grid(3, 3), split_cube({5, 0, 0}));
  mesh.positions.push_back({-7, -7, -7});  // a stray vertex belongs to no piece
  WeldMap weld = weld_coincident_vertices(mesh);
  EXPECT_EQ(weld.welded_count(), 9 + 8 + 1);
  std::vector<MeshPiece> pieces = mesh_pieces(mesh, weld);
  ASSERT_EQ(pieces.size(), 2u);

  // The cube, larger by file vertices, first: its UV seams do not split it, and it is closed.
  std::vector<int> cube_vertices;
  for (int v = 9; v < 33; ++v) cube_vertices.push_back(v);
  EXPECT_EQ(pieces[0].vertices, cube_vertices);
  EXPECT_EQ(pieces[0].triangle_count, 12);
  EXPECT_EQ(pieces[0].lo, Vec3(5, 0, 0));
  EXPECT_EQ(pieces[0].hi, Vec3(6, 1, 1));
  EXPECT_EQ(pieces[0].boundary_loops, 0);
  EXPECT_TRUE(pieces[0].closed());

  EXPECT_EQ(pieces[1].vertices, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(pieces[1].triangle_count, 8);
  EXPECT_EQ(pieces[1].lo, Vec3(0, 0, 0));
  EXPECT_EQ(pieces[1].hi, Vec3(2, 2, 0));
  EXPECT_EQ(pieces[1].boundary_loops, 1);
  EXPECT_FALSE(pieces[1].closed());

  // Without welding, the cube falls apart into its six faces.
  WeldMap none;
  for (size_t v = 0; v < mesh.positions.size(); ++v) none.welded_of.push_back(static_cast<int>(v));
  none.first_of = none.welded_of;
  EXPECT_EQ(mesh_pieces(mesh, none).size(), 7u);
}

TEST(MeshSetup, UvSeamWeldingJoinsSeamsButNotSlits) {
  Mesh cube = split_cube();
  WeldMap seams = weld_uv_seams(cube);
  EXPECT_EQ(seams.welded_of, weld_coincident_vertices(cube).welded_of);
  EXPECT_EQ(seams.first_of, weld_coincident_vertices(cube).first_of);

  // Two triangles meeting along a split edge with the same UVs on both sides: a slit, kept open.
  Mesh slit;
  slit.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  slit.triangles = {{0, 1, 2}, {3, 5, 4}};
  slit.triangle_polygon = {0, 1};
  slit.polygon_count = 2;
  slit.corner_uvs = {{0, 0}, {1, 0}, {0, 1}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(weld_uv_seams(slit).welded_count(), 6);
  EXPECT_EQ(weld_coincident_vertices(slit).welded_count(), 4);
  // The same with different UVs on the second triangle: a seam, welded.
  Mesh seam = slit;
  for (int k = 3; k < 6; ++k) seam.corner_uvs[k] += glm::dvec2(2.0, 0.0);
  EXPECT_EQ(weld_uv_seams(seam).welded_of, (std::vector<int>{0, 1, 2, 1, 2, 3}));
  // Without UVs there are no seams to weld.
  Mesh bare = seam;
  bare.corner_uvs.clear();
  EXPECT_EQ(weld_uv_seams(bare).welded_count(), 6);
}

}  // namespace
}  // namespace facewarp
