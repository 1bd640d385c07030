// Tests of openings inside marker loops. A plane grid with a lens-shaped "mouth" loop and no hole is cut
// exactly along its middle row (also across a UV seam); the procedural head's open mouth and eyes are found
// with the loops of scenes/default.json, and the head with its mouth zipped shut is cut open again.
//
//   grid 21 × 11, spacing 0.5, x ∈ [-5, 5], y ∈ [-2.5, 2.5]; the loop, a lens with corners (±3, 0):
//
//          . . . . . . . . . . . . .
//          . . . . .-'-'-'-. . . . .      upper chain y = 1 - (x/3)²
//          . . . .<=============>. .      row y = 0: the cut, vertices x = -2.5 … 2.5 duplicated
//          . . . . .-.-.-.-. . . . .      lower chain y = -(1 - (x/3)²)
//          . . . . . . . . . . . . .
#include "geometry/openings.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <map>
#include <numeric>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"
#include "geometry/procedural_head.h"

namespace facewarp {
namespace {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;

constexpr int kColumns = 21, kRows = 11;
constexpr double kSpacing = 0.5;

int grid_vertex(int i, int j) {
  return j * kColumns + i;
}

// Counter-clockwise seen from +z, one quad polygon (two triangles) per cell, UVs = (x, y).
Mesh plane_grid() {
  Mesh mesh;
  for (int j = 0; j < kRows; ++j)
    for (int i = 0; i < kColumns; ++i) mesh.positions.push_back({-5.0 + kSpacing * i, -2.5 + kSpacing * j, 0.0});
  for (int j = 0; j + 1 < kRows; ++j)
    for (int i = 0; i + 1 < kColumns; ++i) {
      int a = grid_vertex(i, j), b = grid_vertex(i + 1, j), c = grid_vertex(i + 1, j + 1), d = grid_vertex(i, j + 1);
      for (std::array<int, 3> t : {std::array<int, 3>{a, b, c}, std::array<int, 3>{a, c, d}}) {
        mesh.triangles.push_back(t);
        mesh.triangle_polygon.push_back(mesh.polygon_count);
        for (int v : t) mesh.corner_uvs.push_back(Vec2(mesh.positions[v]));
      }
      ++mesh.polygon_count;
    }
  return mesh;
}

// The grid split along the column x = 0 as a UV seam: cells right of it use copies of its vertices (appended,
// 231 + j) and UVs shifted by 10 in u.
Mesh plane_grid_with_seam() {
  Mesh mesh = plane_grid();
  const int first_copy = static_cast<int>(mesh.positions.size());
  for (int j = 0; j < kRows; ++j) mesh.positions.push_back(mesh.positions[grid_vertex(10, j)]);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    Vec3 centroid = (mesh.positions[mesh.triangles[t][0]] + mesh.positions[mesh.triangles[t][1]] +
                     mesh.positions[mesh.triangles[t][2]]) /
                    3.0;
    if (centroid.x < 0.0) continue;
    for (int k = 0; k < 3; ++k) {
      int& v = mesh.triangles[t][k];
      if (v % kColumns == 10) v = first_copy + v / kColumns;
      mesh.corner_uvs[3 * t + k].x += 10.0;
    }
  }
  return mesh;
}

std::vector<Vec3> lens_loop(double half_width = 3.0, double half_height = 1.0, double y = 0.0) {
  std::vector<Vec3> loop{{-half_width, y, 0.0}};
  for (int k = -2; k <= 2; ++k) {
    double x = half_width * k / 3.0;
    loop.push_back({x, y + half_height * (1.0 - (x / half_width) * (x / half_width)), 0.0});
  }
  loop.push_back({half_width, y, 0.0});
  for (int k = 2; k >= -2; --k) {
    double x = half_width * k / 3.0;
    loop.push_back({x, y - half_height * (1.0 - (x / half_width) * (x / half_width)), 0.0});
  }
  return loop;
}

Vec3 centroid(const Mesh& mesh, int t) {
  const auto& tri = mesh.triangles[t];
  return (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0;
}

std::vector<std::vector<int>> seam_welded_loops(const Mesh& mesh) {
  return boundary_loops(welded_mesh(mesh, weld_uv_seams(mesh)));
}

// What a cut must keep: the input's vertices in order and place, the new ones copies, UVs and polygons.
void expect_input_kept(const Mesh& input, const CutOpening& cut) {
  ASSERT_EQ(cut.mesh.positions.size(), input.positions.size() + cut.duplicated_from.size());
  for (size_t v = 0; v < input.positions.size(); ++v) ASSERT_EQ(cut.mesh.positions[v], input.positions[v]);
  for (size_t k = 0; k < cut.duplicated_from.size(); ++k)
    EXPECT_EQ(cut.mesh.positions[input.positions.size() + k], input.positions[cut.duplicated_from[k]]);
  EXPECT_EQ(cut.mesh.triangles.size(), input.triangles.size());
  EXPECT_EQ(cut.mesh.corner_uvs, input.corner_uvs);
  EXPECT_EQ(cut.mesh.triangle_polygon, input.triangle_polygon);
  EXPECT_EQ(cut.mesh.polygon_count, input.polygon_count);
  // Each triangle either is unchanged or has some corners replaced by their copies.
  for (size_t t = 0; t < input.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      int v = cut.mesh.triangles[t][k];
      if (v >= static_cast<int>(input.positions.size()))
        EXPECT_EQ(cut.duplicated_from[v - input.positions.size()], input.triangles[t][k]);
      else
        EXPECT_EQ(v, input.triangles[t][k]);
    }
}

TEST(Openings, GridWithoutAHoleHasNoOpening) {
  Mesh mesh = plane_grid();
  EXPECT_EQ(opening_inside(mesh, lens_loop()), std::nullopt);
  // The grid's outer border is no opening of a loop inside it, nor of too short a loop.
  EXPECT_EQ(opening_inside(mesh, {{0, 0, 0}, {1, 0, 0}}), std::nullopt);
}

TEST(Openings, GridIsCutAlongTheMiddleRow) {
  const Mesh mesh = plane_grid();
  const std::vector<Vec3> loop = lens_loop();
  Expected<CutOpening> cut = cut_opening(mesh, loop);
  ASSERT_TRUE(cut.ok()) << cut.error().message;

  std::vector<int> path, inner;
  for (int i = 4; i <= 16; ++i) path.push_back(grid_vertex(i, 5));  // x = -3 … 3 on y = 0
  for (int i = 5; i <= 15; ++i) inner.push_back(grid_vertex(i, 5));
  EXPECT_EQ(cut->cut_path, path);
  EXPECT_EQ(cut->duplicated_from, inner);
  expect_input_kept(mesh, *cut);

  // Faces above the row keep the originals, faces below get the copies; none uses both.
  const int count = static_cast<int>(mesh.positions.size());
  const std::set<int> inner_set(inner.begin(), inner.end());
  int above = 0, below = 0;
  for (int t = 0; t < static_cast<int>(cut->mesh.triangles.size()); ++t) {
    bool uses_original = false, uses_copy = false;
    for (int v : cut->mesh.triangles[t]) {
      uses_original |= inner_set.count(v) > 0;
      uses_copy |= v >= count;
    }
    EXPECT_FALSE(uses_original && uses_copy);
    if (uses_original) {
      EXPECT_GT(centroid(cut->mesh, t).y, 0.0);
      ++above;
    }
    if (uses_copy) {
      EXPECT_LT(centroid(cut->mesh, t).y, 0.0);
      ++below;
    }
  }
  EXPECT_EQ(above, 23);  // 12 triangles on a row edge, 11 with their apex on the row
  EXPECT_EQ(below, 23);

  // The slit is a boundary loop of the corners, the inner vertices and their copies, and it is the opening.
  std::vector<std::vector<int>> loops = seam_welded_loops(cut->mesh);
  ASSERT_EQ(loops.size(), 2u);
  std::optional<int> opening = opening_inside(cut->mesh, loop);
  ASSERT_EQ(opening, 1);
  std::vector<int> slit = loops[1];
  std::sort(slit.begin(), slit.end());
  std::vector<int> expected = path;
  for (int k = 0; k < 11; ++k) expected.push_back(count + k);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(slit, expected);

  // A second cut refuses: the opening is there.
  Expected<CutOpening> again = cut_opening(cut->mesh, loop);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("already has an opening"), std::string::npos) << again.error().message;
}

TEST(Openings, UvSeamNeitherStopsTheCutNorCountsAsAnOpening) {
  const Mesh mesh = plane_grid_with_seam();
  const std::vector<Vec3> loop = lens_loop();
  EXPECT_EQ(opening_inside(mesh, loop), std::nullopt);
  Expected<CutOpening> cut = cut_opening(mesh, loop);
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  std::vector<int> path;
  for (int i = 4; i <= 16; ++i) path.push_back(grid_vertex(i, 5));
  EXPECT_EQ(cut->cut_path, path);  // the seam vertex is named by its first file vertex
  // Both file vertices of the seam vertex at (0, 0) are copied, in file order.
  EXPECT_EQ(cut->duplicated_from, (std::vector<int>{110, 111, 112, 113, 114, 115, 231 + 5, 116, 117, 118, 119, 120}));
  expect_input_kept(mesh, *cut);
  EXPECT_TRUE(opening_inside(cut->mesh, loop).has_value());
  // The seam stays welded on both sides of the slit: one piece.
  EXPECT_EQ(mesh_pieces(cut->mesh, weld_uv_seams(cut->mesh)).size(), 1u);
  EXPECT_EQ(seam_welded_loops(cut->mesh).size(), 2u);
}

TEST(Openings, CutErrorsNameTheReason) {
  const Mesh mesh = plane_grid();
  Expected<CutOpening> short_loop = cut_opening(mesh, {{0, 0, 0}, {1, 0, 0}});
  ASSERT_FALSE(short_loop.ok());
  EXPECT_NE(short_loop.error().message.find("at least 3"), std::string::npos) << short_loop.error().message;

  // A thin lens between two rows of vertices holds no vertex to cut through.
  Expected<CutOpening> thin = cut_opening(mesh, lens_loop(1.0, 0.1, 0.25));
  ASSERT_FALSE(thin.ok());
  EXPECT_NE(thin.error().message.find("no path"), std::string::npos) << thin.error().message;

  // A grid with a hole inside the loop already has its opening.
  Mesh holed = plane_grid();
  std::vector<std::array<int, 3>> kept;
  std::vector<int> kept_polygon;
  std::vector<Vec2> kept_uvs;
  for (size_t t = 0; t < holed.triangles.size(); ++t) {
    Vec3 c = centroid(holed, static_cast<int>(t));
    if (std::abs(c.x) < 1.0 && std::abs(c.y) < 0.5) continue;
    kept.push_back(holed.triangles[t]);
    kept_polygon.push_back(holed.triangle_polygon[t]);
    kept_uvs.insert(kept_uvs.end(), holed.corner_uvs.begin() + 3 * t, holed.corner_uvs.begin() + 3 * t + 3);
  }
  holed.triangles = kept;
  holed.triangle_polygon = kept_polygon;
  holed.corner_uvs = kept_uvs;
  EXPECT_EQ(opening_inside(holed, lens_loop()), 1);
  Expected<CutOpening> open = cut_opening(holed, lens_loop());
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.error().message.find("already has an opening"), std::string::npos) << open.error().message;
}

// ---------------------------------------------------------------------------------------------------------
// The procedural head with the boundary loops of scenes/default.json.

const ProceduralHead& default_head() {
  static const ProceduralHead head = make_procedural_head();
  return head;
}

// The scene's boundary loops by name, as marker positions (read with patterns that fit the file's layout).
std::map<std::string, std::vector<Vec3>> default_scene_loops() {
  std::ifstream file(std::string(FACEWARP_SOURCE_DIR) + "/scenes/default.json");
  std::stringstream text;
  text << file.rdbuf();
  const std::string json = text.str();
  std::map<std::string, Vec3> markers;
  const std::regex marker(R"re(\{"name":"([^"]+)","position":\[([^,\]]+),([^,\]]+),([^,\]]+)\]\})re");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), marker); it != std::sregex_iterator(); ++it)
    markers[(*it)[1]] = Vec3(std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4]));
  std::map<std::string, std::vector<Vec3>> loops;
  const std::regex boundary(R"re(\{"kind":"(mouth|eye)","markers":\[([^\]]*)\],"name":"([^"]+)"\})re");
  const std::regex quoted(R"re("([^"]+)")re");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), boundary); it != std::sregex_iterator(); ++it) {
    const std::string names = (*it)[2];
    std::vector<Vec3>& loop = loops[(*it)[3]];
    for (auto name = std::sregex_iterator(names.begin(), names.end(), quoted); name != std::sregex_iterator(); ++name)
      loop.push_back(markers.at((*name)[1]));
  }
  return loops;
}

double nearest_vertex_distance(const Mesh& mesh, Vec3 p) {
  double best = INFINITY;
  for (const Vec3& q : mesh.positions) best = std::min(best, glm::length(q - p));
  return best;
}

TEST(Openings, ProceduralHeadMouthAndEyesAreOpen) {
  const Mesh& mesh = default_head().mesh;
  const auto loops = default_scene_loops();
  ASSERT_EQ(loops.size(), 3u);
  ASSERT_EQ(loops.at("mouth").size(), 8u);
  ASSERT_EQ(loops.at("eye_L").size(), 6u);
  for (const auto& [name, loop] : loops)
    for (const Vec3& p : loop) EXPECT_LT(nearest_vertex_distance(mesh, p), 1e-6) << name;  // the scene's head

  // The face shell has its outer border and three openings; each loop finds its own.
  const std::vector<std::vector<int>> borders = seam_welded_loops(mesh);
  ASSERT_EQ(borders.size(), 4u);
  std::optional<int> mouth = opening_inside(mesh, loops.at("mouth"));
  std::optional<int> eye_left = opening_inside(mesh, loops.at("eye_L"));
  std::optional<int> eye_right = opening_inside(mesh, loops.at("eye_R"));
  ASSERT_TRUE(mouth && eye_left && eye_right);
  EXPECT_EQ((std::set<int>{*mouth, *eye_left, *eye_right}).size(), 3u);
  // The mouth's opening lies within the box of the lip markers.
  Vec3 lo(INFINITY), hi(-INFINITY);
  for (const Vec3& p : loops.at("mouth")) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  for (int v : borders[*mouth]) {
    EXPECT_GT(mesh.positions[v].x, lo.x);
    EXPECT_LT(mesh.positions[v].x, hi.x);
    EXPECT_GT(mesh.positions[v].y, lo.y);
    EXPECT_LT(mesh.positions[v].y, hi.y);
  }
  for (int v : borders[*eye_left]) EXPECT_GT(mesh.positions[v].x, 1.0);  // performer's left = +x
  for (int v : borders[*eye_right]) EXPECT_LT(mesh.positions[v].x, -1.0);

  Expected<CutOpening> cut = cut_opening(mesh, loops.at("mouth"));
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().message.find("already has an opening"), std::string::npos) << cut.error().message;
}

TEST(Openings, ClosedMouthOfTheProceduralHeadIsCutOpen) {
  const Mesh& head = default_head().mesh;
  const std::vector<Vec3> loop = default_scene_loops().at("mouth");
  const std::optional<int> mouth = opening_inside(head, loop);
  ASSERT_TRUE(mouth.has_value());
  // The same head with its lips touching along a contact line: they are one surface.
  HeadOptions closed_mouth;
  closed_mouth.closed_mouth = true;
  const Mesh closed = make_procedural_head(closed_mouth).mesh;
  ASSERT_GT(closed.positions.size(), head.positions.size());
  ASSERT_TRUE(std::equal(head.positions.begin(), head.positions.end(), closed.positions.begin()));
  ASSERT_EQ(seam_welded_loops(closed).size(), 3u);
  EXPECT_EQ(opening_inside(closed, loop), std::nullopt);

  Expected<CutOpening> cut = cut_opening(closed, loop);
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  expect_input_kept(closed, *cut);
  const int count = static_cast<int>(closed.positions.size());
  ASSERT_GE(cut->cut_path.size(), 3u);
  EXPECT_EQ(cut->duplicated_from, std::vector<int>(cut->cut_path.begin() + 1, cut->cut_path.end() - 1));
  // The cut runs from lip corner to lip corner (the markers are vertices of the head).
  EXPECT_LT(glm::length(closed.positions[cut->cut_path.front()] - loop[2]), 1e-6);  // lip_corner_R
  EXPECT_LT(glm::length(closed.positions[cut->cut_path.back()] - loop[6]), 1e-6);   // lip_corner_L

  std::optional<int> opened = opening_inside(cut->mesh, loop);
  ASSERT_TRUE(opened.has_value());
  const std::vector<std::vector<int>> borders = seam_welded_loops(cut->mesh);
  EXPECT_EQ(borders.size(), 4u);
  EXPECT_EQ(borders[*opened].size(), 2 * cut->cut_path.size() - 2);

  // The two lips are apart: of the triangles around the cut, those on the originals and those on the copies
  // are never joined by an edge among the triangles inside the loop; before the cut they were one piece.
  const std::set<int> inner(cut->duplicated_from.begin(), cut->duplicated_from.end());
  std::vector<int> original_side, copy_side;
  for (int t = 0; t < static_cast<int>(cut->mesh.triangles.size()); ++t) {
    bool uses_original = false, uses_copy = false;
    for (int v : cut->mesh.triangles[t]) {
      uses_original |= inner.count(v) > 0;
      uses_copy |= v >= count;
    }
    EXPECT_FALSE(uses_original && uses_copy);
    if (uses_original) original_side.push_back(t);
    if (uses_copy) copy_side.push_back(t);
  }
  ASSERT_FALSE(original_side.empty());
  ASSERT_FALSE(copy_side.empty());
  // Every inner vertex keeps faces on one side and gives its copy faces on the other.
  for (int k = 0; k < static_cast<int>(cut->duplicated_from.size()); ++k) {
    bool original_used = false, copy_used = false;
    for (const auto& tri : cut->mesh.triangles)
      for (int v : tri) {
        original_used |= v == cut->duplicated_from[k];
        copy_used |= v == count + k;
      }
    EXPECT_TRUE(original_used && copy_used) << k;
  }
  // The path runs left to right seen from the front, so the upper lip keeps the originals.
  double original_y = 0.0, copy_y = 0.0;
  for (int t : original_side) original_y += centroid(cut->mesh, t).y / static_cast<double>(original_side.size());
  for (int t : copy_side) copy_y += centroid(cut->mesh, t).y / static_cast<double>(copy_side.size());
  EXPECT_GT(original_y, copy_y);

  // Pieces of the triangles within the mouth region (centroid within the loop's box, shrunk away from the
  // corners), joined across shared edges.
  Vec3 lo(INFINITY), hi(-INFINITY);
  for (const Vec3& p : loop) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  auto region_pieces = [&](const Mesh& mesh) {
    std::vector<int> parent(mesh.triangles.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int t) {
      while (parent[t] != t) t = parent[t] = parent[parent[t]];
      return t;
    };
    std::map<std::pair<int, int>, int> first_of_edge;
    for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
      Vec3 c = centroid(mesh, t);
      if (c.x < lo.x + 0.5 || c.x > hi.x - 0.5 || c.y < lo.y || c.y > hi.y) continue;
      for (int k = 0; k < 3; ++k) {
        auto edge = std::minmax(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]);
        auto [it, added] = first_of_edge.try_emplace(edge, t);
        if (!added) parent[root(it->second)] = root(t);
      }
    }
    return std::vector<int>([&] {
      std::vector<int> roots(mesh.triangles.size());
      for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) roots[t] = root(t);
      return roots;
    }());
  };
  const std::vector<int> before = region_pieces(closed), after = region_pieces(cut->mesh);
  std::set<int> before_roots, after_original_roots, after_copy_roots;
  for (int t : original_side) {
    if (centroid(closed, t).x < lo.x + 0.5 || centroid(closed, t).x > hi.x - 0.5) continue;
    before_roots.insert(before[t]);
    after_original_roots.insert(after[t]);
  }
  for (int t : copy_side) {
    if (centroid(closed, t).x < lo.x + 0.5 || centroid(closed, t).x > hi.x - 0.5) continue;
    before_roots.insert(before[t]);
    after_copy_roots.insert(after[t]);
  }
  EXPECT_EQ(before_roots.size(), 1u);
  ASSERT_FALSE(after_original_roots.empty());
  ASSERT_FALSE(after_copy_roots.empty());
  for (int root : after_original_roots) EXPECT_EQ(after_copy_roots.count(root), 0u);
}

}  // namespace
}  // namespace facewarp
