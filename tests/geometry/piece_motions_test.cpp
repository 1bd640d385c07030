// The pieces' motions: a rigid piece follows its markers' best rigid motion exactly, a blend is each motion
// next to the pieces that move with it, a piece joined to the region stays attached along its border (also
// where it only touches it at the same places) and does not stretch, rigid head motion moves every piece
// rigidly, and clear errors name the piece or motion.
#include "geometry/piece_motions.h"

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace facewarp {
namespace {

// A flat sheet (cm) of `columns` × `rows` squares at z = 0 from (x0, y0), vertices appended to `mesh`.
void add_sheet(Mesh& mesh, double x0, double y0, int columns, int rows, double size, double z = 0.0) {
  const int base = static_cast<int>(mesh.positions.size());
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i <= columns; ++i) mesh.positions.push_back({x0 + size * i, y0 + size * j, z});
  auto index = [&](int i, int j) { return base + j * (columns + 1) + i; };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  mesh.triangle_polygon.resize(mesh.triangles.size());
  std::iota(mesh.triangle_polygon.begin(), mesh.triangle_polygon.end(), 0);
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
}

RigidTransform turn(double angle, glm::dvec3 axis, glm::dvec3 translation) {
  return {glm::mat3_cast(glm::angleAxis(angle, glm::normalize(axis))), translation};
}

// The "skin": a 10 × 10 sheet (vertices 0..120) with 9 markers on it; an "upper tooth" and a "lower tooth"
// (small sheets behind it) and a "gum" strip between them.
struct Head {
  Mesh mesh;
  std::vector<glm::dvec3> markers;
  std::vector<int> upper, lower, gum;
  std::vector<bool> region;
};

Head make_head() {
  Head head;
  add_sheet(head.mesh, 0, 0, 10, 10, 1.0);
  for (int j : {1, 5, 9})
    for (int i : {1, 5, 9}) head.markers.push_back(head.mesh.positions[j * 11 + i]);
  auto add = [&](std::vector<int>& into, double y0, int rows) {
    int first = static_cast<int>(head.mesh.positions.size());
    add_sheet(head.mesh, 3, y0, 4, rows, 1.0, -2.0);
    for (int v = first; v < static_cast<int>(head.mesh.positions.size()); ++v) into.push_back(v);
  };
  add(head.upper, 6.0, 1);
  add(head.gum, 3.5, 2);  // from y = 3.5 to 5.5: 0.5 cm from each tooth
  add(head.lower, 2.0, 1);
  head.region.assign(head.mesh.positions.size(), false);
  for (int v = 0; v < 121; ++v) head.region[v] = true;
  return head;
}

// Markers 0, 1 and 3 (bottom left) are the "jaw".
bool on_jaw(size_t k) {
  return k == 0 || k == 1 || k == 3;
}
std::vector<MarkerSetMotion> jaw_and_head() {
  return {{"head", {}}, {"jaw", {0, 1, 3}}};
}

std::vector<glm::dvec3> moved(const std::vector<glm::dvec3>& rest, const RigidTransform& head,
                              const RigidTransform& jaw) {
  std::vector<glm::dvec3> out;
  for (size_t k = 0; k < rest.size(); ++k) out.push_back(head.apply(on_jaw(k) ? jaw.apply(rest[k]) : rest[k]));
  return out;
}

TEST(PieceMotions, ARigidPieceFollowsItsMarkersRigidMotionExactly) {
  Head head = make_head();
  std::vector<MeshPieceMotion> pieces = {{"lower", head.lower, {PieceMotion::Kind::rigid, 1, 1}},
                                         {"upper", head.upper, {PieceMotion::Kind::rigid, 0, 0}}};
  auto motions = make_piece_motions(head.mesh, head.markers, jaw_and_head(), pieces, head.region);
  ASSERT_TRUE(motions) << motions.error().message;
  const RigidTransform h = turn(0.3, {0.2, 1, 0.1}, {1.0, -2.0, 0.5}), jaw = turn(0.25, {1, 0, 0}, {0, -0.4, 0.2});
  std::vector<glm::dvec3> markers = moved(head.markers, h, jaw);
  PieceFrame frame;
  motions->motion_frame(markers, frame);
  std::vector<glm::dvec3> positions = head.mesh.positions, normals(positions.size(), glm::dvec3(0, 0, 1));
  motions->apply(frame, positions, normals);
  // The jaw markers' best rigid motion is h ∘ jaw exactly; the head's fits all nine markers.
  std::vector<glm::dvec3> jaw_rest, jaw_now;
  for (size_t k : {0, 1, 3}) {
    jaw_rest.push_back(head.markers[k]);
    jaw_now.push_back(markers[k]);
  }
  const RigidTransform expected = best_rigid_transform(jaw_rest, jaw_now);
  for (int v : head.lower) {
    EXPECT_LT(glm::distance(positions[v], h.apply(jaw.apply(head.mesh.positions[v]))), 1e-9) << v;
    EXPECT_LT(glm::distance(positions[v], expected.apply(head.mesh.positions[v])), 1e-9) << v;
    EXPECT_LT(glm::distance(normals[v], expected.rotation * glm::dvec3(0, 0, 1)), 1e-9) << v;
  }
  const RigidTransform fitted = best_rigid_transform(head.markers, markers);
  for (int v : head.upper) EXPECT_LT(glm::distance(positions[v], fitted.apply(head.mesh.positions[v])), 1e-9) << v;
  // The skin is the deformer's: untouched.
  for (int v = 0; v < 121; ++v) EXPECT_EQ(positions[v], head.mesh.positions[v]);
}

TEST(PieceMotions, ABlendIsEachMotionNextToWhatMovesWithItAndBetweenInTheMiddle) {
  Head head = make_head();
  std::vector<MeshPieceMotion> pieces = {{"lower", head.lower, {PieceMotion::Kind::rigid, 1, 1}},
                                         {"upper", head.upper, {PieceMotion::Kind::rigid, 0, 0}},
                                         {"gum", head.gum, {PieceMotion::Kind::blend, 1, 0, 0.25}}};
  auto motions = make_piece_motions(head.mesh, head.markers, jaw_and_head(), pieces, head.region);
  ASSERT_TRUE(motions) << motions.error().message;
  const RigidTransform jaw = turn(0.3, {1, 0, 0}, {0, -0.5, 0});
  std::vector<glm::dvec3> markers = moved(head.markers, RigidTransform{}, jaw);
  PieceFrame frame;
  motions->motion_frame(markers, frame);
  const RigidTransform fitted_head = best_rigid_transform(head.markers, markers);
  std::vector<glm::dvec3> positions = head.mesh.positions, normals(positions.size(), glm::dvec3(0, 0, 1));
  motions->apply(frame, positions, normals);
  int near_lower = 0, near_upper = 0, between = 0;
  for (int v : head.gum) {
    const glm::dvec3& x = head.mesh.positions[v];
    glm::dvec3 with_jaw = jaw.apply(x), with_head = fitted_head.apply(x);
    if (x.y < 3.6) {  // the row next to the lower tooth (0.5 cm from it, 1.5 cm from the upper)
      EXPECT_LT(glm::distance(positions[v], with_jaw), 1e-9) << v;
      ++near_lower;
    } else if (x.y > 5.4) {
      EXPECT_LT(glm::distance(positions[v], with_head), 1e-9) << v;
      ++near_upper;
    } else {  // halfway: half of each
      EXPECT_LT(glm::distance(positions[v], 0.5 * (with_jaw + with_head)), 1e-9) << v;
      ++between;
    }
  }
  EXPECT_GT(near_lower, 0);
  EXPECT_GT(near_upper, 0);
  EXPECT_GT(between, 0);
}

// A sheet (the region) and a second sheet beside it: joined along a shared column, or with its own
// vertices at the same places (a separate piece touching it).
struct Joined {
  Mesh mesh;
  std::vector<glm::dvec3> markers;
  std::vector<int> piece, region_vertices;
  std::vector<bool> region;
};

Joined make_joined(bool shared) {
  Joined j;
  add_sheet(j.mesh, 0, 0, 10, 10, 1.0);
  for (int v = 0; v < 121; ++v) j.region_vertices.push_back(v);
  for (int row : {0, 5, 10})
    for (int i : {0, 5, 10}) j.markers.push_back(j.mesh.positions[row * 11 + i]);
  if (shared) {
    // Columns 10..20: its first column is the region's last.
    const int first = static_cast<int>(j.mesh.positions.size());
    for (int row = 0; row <= 10; ++row)
      for (int i = 1; i <= 10; ++i) j.mesh.positions.push_back({10.0 + i, row, 0.0});
    auto index = [&](int i, int row) { return i == 0 ? row * 11 + 10 : first + row * 10 + (i - 1); };
    for (int row = 0; row < 10; ++row)
      for (int i = 0; i < 10; ++i) {
        j.mesh.triangles.push_back({index(i, row), index(i + 1, row), index(i + 1, row + 1)});
        j.mesh.triangles.push_back({index(i, row), index(i + 1, row + 1), index(i, row + 1)});
      }
    for (int v = first; v < static_cast<int>(j.mesh.positions.size()); ++v) j.piece.push_back(v);
    j.mesh.triangle_polygon.resize(j.mesh.triangles.size());
    std::iota(j.mesh.triangle_polygon.begin(), j.mesh.triangle_polygon.end(), 0);
    j.mesh.polygon_count = static_cast<int>(j.mesh.triangles.size());
  } else {
    const int first = static_cast<int>(j.mesh.positions.size());
    add_sheet(j.mesh, 10, 0, 10, 10, 1.0);
    for (int v = first; v < static_cast<int>(j.mesh.positions.size()); ++v) j.piece.push_back(v);
  }
  j.region.assign(j.mesh.positions.size(), false);
  for (int v : j.region_vertices) j.region[v] = true;
  return j;
}

// A stand-in for a deformer: the region bends out of its plane, more towards its joined side.
void bend_region(const Joined& j, double amount, std::vector<glm::dvec3>& positions) {
  for (int v : j.region_vertices) {
    const glm::dvec3& x = j.mesh.positions[v];
    positions[v] = x + glm::dvec3(0.0, 0.0, amount * std::sin(0.3 * x.y) * x.x / 10.0);
  }
}

TEST(PieceMotions, APieceJoinedToTheRegionStaysAttachedAndDoesNotStretch) {
  for (bool shared : {true, false}) {
    Joined j = make_joined(shared);
    std::vector<MeshPieceMotion> pieces = {{"socket", j.piece, {PieceMotion::Kind::deformer, 0, 0}}};
    auto motions = make_piece_motions(j.mesh, j.markers, {{"head", {}}}, pieces, j.region);
    ASSERT_TRUE(motions) << motions.error().message;
    for (double amount : {0.5, 2.0, -3.0}) {
      std::vector<glm::dvec3> positions = j.mesh.positions, normals(positions.size(), glm::dvec3(0, 0, 1));
      bend_region(j, amount, positions);
      PieceFrame frame;
      motions->motion_frame(j.markers, frame);  // the markers at rest: the head stays
      motions->apply(frame, positions, normals);
      // Attached: where the piece meets the region (shared vertices, or its own at the same places) it is
      // exactly where the region is.
      for (int row = 0; row <= 10 && !shared; ++row)
        EXPECT_LT(glm::distance(positions[121 + row * 11], positions[row * 11 + 10]), 1e-12) << row;
      // Smooth: its edges stretch no more than the region's own (left as they were, the piece's first
      // edges would stretch by several times that), it moves most near the border and fades away from it.
      double piece_worst = 0.0, region_worst = 0.0, left_worst = 0.0;
      for (const auto& t : j.mesh.triangles)
        for (int k = 0; k < 3; ++k) {
          int a = t[k], b = t[(k + 1) % 3];
          double rest = glm::distance(j.mesh.positions[a], j.mesh.positions[b]);
          double stretch = std::abs(glm::distance(positions[a], positions[b]) / rest - 1.0);
          if (j.region[a] && j.region[b]) {
            region_worst = std::max(region_worst, stretch);
          } else {
            piece_worst = std::max(piece_worst, stretch);
            glm::dvec3 left_a = j.region[a] ? positions[a] : j.mesh.positions[a];
            glm::dvec3 left_b = j.region[b] ? positions[b] : j.mesh.positions[b];
            left_worst = std::max(left_worst, std::abs(glm::distance(left_a, left_b) / rest - 1.0));
          }
        }
      EXPECT_LT(piece_worst, 1.25 * region_worst) << shared << " " << amount;
      if (shared) {
        EXPECT_LT(piece_worst, 0.5 * left_worst) << amount;
      }
      const int next_to_border = shared ? 121 + 5 * 10 : 121 + 5 * 11 + 1;
      const int far_side = shared ? 121 + 5 * 10 + 9 : 121 + 5 * 11 + 10;
      EXPECT_GT(std::abs(positions[next_to_border].z), 0.5 * std::abs(positions[5 * 11 + 10].z));
      EXPECT_LT(std::abs(positions[far_side].z), 0.1 * std::abs(positions[5 * 11 + 10].z));
    }
  }
}

TEST(PieceMotions, RigidHeadMotionMovesEveryPieceRigidly) {
  Joined j = make_joined(true);
  std::vector<MeshPieceMotion> pieces = {{"socket", j.piece, {PieceMotion::Kind::deformer, 0, 0}}};
  auto motions = make_piece_motions(j.mesh, j.markers, {{"head", {}}}, pieces, j.region);
  ASSERT_TRUE(motions) << motions.error().message;
  const RigidTransform h = turn(0.8, {0.3, 0.4, 1.0}, {4.0, -1.0, 2.0});
  std::vector<glm::dvec3> markers, positions(j.mesh.positions.size()), normals(positions.size());
  for (const auto& m : j.markers) markers.push_back(h.apply(m));
  for (size_t v = 0; v < positions.size(); ++v) positions[v] = h.apply(j.mesh.positions[v]);  // an exact deformer
  PieceFrame frame;
  motions->motion_frame(markers, frame);
  motions->apply(frame, positions, normals);
  for (int v : j.piece) {
    EXPECT_LT(glm::distance(positions[v], h.apply(j.mesh.positions[v])), 1e-9) << v;
    EXPECT_LT(glm::distance(normals[v], h.rotation * glm::dvec3(0, 0, 1)), 1e-9) << v;
  }
}

TEST(PieceMotions, ClearErrorsNameThePieceOrTheMotion) {
  Head head = make_head();
  auto error = [&](std::vector<MarkerSetMotion> motions, std::vector<MeshPieceMotion> pieces) {
    auto made = make_piece_motions(head.mesh, head.markers, std::move(motions), pieces, head.region);
    return made ? std::string("no error") : made.error().message;
  };
  EXPECT_NE(error({{"head", {}}, {"jaw", {0, 1}}}, {}).find("motion 'jaw': 2 markers"), std::string::npos);
  EXPECT_NE(error({{"head", {}}, {"jaw", {0, 1, 40}}}, {}).find("motion 'jaw': marker 40"), std::string::npos);
  EXPECT_NE(error(jaw_and_head(), {{"teeth", head.lower, {PieceMotion::Kind::rigid, 2, 2}}}).find("piece 'teeth'"),
            std::string::npos);
  EXPECT_NE(error(jaw_and_head(), {{"teeth", {99999}, {PieceMotion::Kind::rigid, 1, 1}}}).find("vertex 99999"),
            std::string::npos);
  // The teeth are not joined to the skin.
  EXPECT_NE(error(jaw_and_head(), {{"teeth", head.lower, {PieceMotion::Kind::deformer, 0, 0}}})
                .find("piece 'teeth' follows the deformer but touches nothing the deformer moves"),
            std::string::npos);
}

}  // namespace
}  // namespace facewarp
