// The thin-shell deformer: exact at rest, rigid motions exact (positions, normals, gradients), every marker
// met exactly also between vertices, the same up to scale in other units, a hole separating its two sides,
// truncated weights close to the full field, and clear errors for layouts it cannot solve.
#include "geometry/shell_deformer.h"

#include "geometry/cotangent_laplacian.h"
#include "geometry/region_fade.h"

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/SparseLU>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace facewarp {
namespace {

// A face-sized curved sheet (cm): a cylinder section, 4 cm radius ... 12 cm wide, 14 cm tall, with a
// rectangular hole (a mouth) in the middle, triangulated on a grid; optionally a separate small piece.
Mesh curved_sheet(bool with_hole, bool with_island = false) {
  Mesh mesh;
  const int columns = 36, rows = 40;
  auto index = [&](int i, int j) { return j * (columns + 1) + i; };
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i <= columns; ++i) {
      double angle = (i / static_cast<double>(columns) - 0.5) * 1.6;
      mesh.positions.push_back({8.0 * std::sin(angle), 14.0 * j / rows - 7.0, 8.0 * std::cos(angle)});
    }
  auto in_hole = [&](int i, int j) { return with_hole && i >= 12 && i < 24 && j == 14; };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      if (in_hole(i, j)) continue;
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  if (with_island) {
    int base = static_cast<int>(mesh.positions.size());
    mesh.positions.push_back({0.0, 2.0, 6.0});
    mesh.positions.push_back({1.0, 2.0, 6.0});
    mesh.positions.push_back({0.0, 3.0, 6.0});
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) mesh.triangle_polygon.push_back(static_cast<int>(t));
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
  return mesh;
}

// Markers ~2 cm apart, each inside a triangle (not on a vertex).
std::vector<SurfacePoint> scatter_markers(const Mesh& mesh, unsigned seed = 3) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(0.15, 0.7);
  std::vector<SurfacePoint> points;
  std::vector<glm::dvec3> placed;
  for (int attempt = 0; attempt < 4000 && points.size() < 40; ++attempt) {
    int t = static_cast<int>(random() % (mesh.triangles.size() - 1));
    double a = unit(random), b = unit(random) * (1.0 - a);
    SurfacePoint p{t, {a, b, 1.0 - a - b}};
    glm::dvec3 x = evaluate(mesh, p);
    bool far = true;
    for (const auto& q : placed) far = far && glm::distance(q, x) > 2.0;
    if (!far) continue;
    points.push_back(p);
    placed.push_back(x);
  }
  return points;
}

double test_largest_difference(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double largest = 0.0;
  for (size_t i = 0; i < a.size(); ++i) largest = std::max(largest, glm::distance(a[i], b[i]));
  return largest;
}

std::vector<glm::dvec3> rest_positions(const Mesh& mesh, const std::vector<SurfacePoint>& points) {
  std::vector<glm::dvec3> out;
  for (const auto& p : points) out.push_back(evaluate(mesh, p));
  return out;
}

ShellDeformer make(const Mesh& mesh, const std::vector<SurfacePoint>& points, ShellOptions options = {}) {
  auto made = make_shell_deformer(mesh, points, {}, {}, options);
  EXPECT_TRUE(made.ok()) << (made.ok() ? "" : made.error().message);
  return std::move(*made);
}

// A smooth non-rigid motion of the markers (a few mm), as skin moves.
std::vector<glm::dvec3> smooth_motion(const std::vector<glm::dvec3>& rest) {
  std::vector<glm::dvec3> out;
  for (const auto& p : rest)
    out.push_back(p + glm::dvec3(0.3 * std::sin(0.4 * p.y), 0.5 * std::cos(0.3 * p.x) - 0.2 * p.y * 0.05,
                                 0.2 * std::sin(0.5 * p.x + 0.2 * p.y)));
  return out;
}

// The energy's assembly (column by column) against Eigen's sparse products, on a sheet with a hole.
TEST(ShellDeformer, BendingEnergyIsTheLaplaciansProductThroughTheMassPlusStretching) {
  const Mesh mesh = curved_sheet(true);
  std::vector<Eigen::Triplet<double>> entries;
  const int n = static_cast<int>(mesh.positions.size());
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
  for (const auto& t : mesh.triangles)
    add_cotangent_triangle({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]}, t, entries, mass);
  for (double& m : mass) m = std::max(m, 1e-3);  // vertices on no triangle
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  for (double stretch : {0.0, 0.37}) {
    const Eigen::SparseMatrix<double> expected =
        Eigen::SparseMatrix<double>(laplacian * mass.cwiseInverse().asDiagonal() * laplacian) + stretch * laplacian;
    const Eigen::SparseMatrix<double> energy = bending_energy(laplacian, mass, stretch);
    const Eigen::SparseMatrix<double> difference = energy - expected;
    EXPECT_LE(difference.coeffs().cwiseAbs().maxCoeff(), 1e-12 * expected.coeffs().cwiseAbs().maxCoeff());
    EXPECT_LE(energy.nonZeros(), expected.nonZeros());
  }
}

// The weights against the constrained minimiser solved directly (the KKT system of dᵀ (L M⁻¹ L + α L) d
// with C d = D), on two pieces with markers on each (each has its own constant), with stretching (down to
// almost none) and without, the markers inside triangles and on vertices.
TEST(ShellDeformer, TheWeightsAreTheConstrainedMinimiserOfBendingAndStretching) {
  Mesh mesh = curved_sheet(true);
  const Mesh second = curved_sheet(false);
  auto points = scatter_markers(mesh);
  const int first_vertices = static_cast<int>(mesh.positions.size());
  const int first_triangles = static_cast<int>(mesh.triangles.size());
  for (const auto& more : scatter_markers(second, 11))
    points.push_back({more.triangle + first_triangles, more.barycentric});
  for (const auto& p : second.positions) mesh.positions.push_back(p + glm::dvec3(20.0, 0.0, 0.0));
  for (const auto& t : second.triangles) {
    mesh.triangles.push_back({t[0] + first_vertices, t[1] + first_vertices, t[2] + first_vertices});
    mesh.triangle_polygon.push_back(static_cast<int>(mesh.triangle_polygon.size()));
  }
  mesh.polygon_count = static_cast<int>(mesh.triangles.size());
  // Markers on and beside the vertices that ground each piece's Laplacian (the first of each), and one on
  // a vertex of neither.
  points.push_back({0, {1.0, 0.0, 0.0}});
  points.push_back({first_triangles, {0.5, 0.3, 0.2}});
  points.push_back({first_triangles + 301, {0.0, 1.0, 0.0}});
  const int n = static_cast<int>(mesh.positions.size()), c = static_cast<int>(points.size());
  ASSERT_GT(c, 60);

  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
  double edges = 0.0;
  for (const auto& t : mesh.triangles) {
    add_cotangent_triangle({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]}, t, entries, mass);
    for (int k = 0; k < 3; ++k) edges += glm::distance(mesh.positions[t[k]], mesh.positions[t[(k + 1) % 3]]);
  }
  const double h = edges / (3.0 * static_cast<double>(mesh.triangles.size()));
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  for (double stretch : {0.0, 1e-8, 0.1, 2.0}) {
    SCOPED_TRACE(stretch);
    const Eigen::SparseMatrix<double> energy = bending_energy(laplacian, mass, stretch / (h * h));
    std::vector<Eigen::Triplet<double>> kkt;
    for (int j = 0; j < n; ++j)
      for (Eigen::SparseMatrix<double>::InnerIterator it(energy, j); it; ++it)
        kkt.emplace_back(static_cast<int>(it.row()), j, it.value());
    for (int r = 0; r < c; ++r)
      for (int k = 0; k < 3; ++k) {
        kkt.emplace_back(n + r, mesh.triangles[points[r].triangle][k], points[r].barycentric[k]);
        kkt.emplace_back(mesh.triangles[points[r].triangle][k], n + r, points[r].barycentric[k]);
      }
    Eigen::SparseMatrix<double> system(n + c, n + c);
    system.setFromTriplets(kkt.begin(), kkt.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(system);
    ASSERT_EQ(lu.info(), Eigen::Success);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + c, c);
    rhs.bottomRows(c).setIdentity();
    const Eigen::MatrixXd expected = lu.solve(rhs).topRows(n);  // a vertex's weight for each marker

    ShellOptions options;
    options.stretch = stretch;
    options.weights_per_vertex = 0;
    const ShellDeformer deformer = make(mesh, points, options);
    const ShellWeights& weights = deformer.weights();
    double worst = 0.0;
    for (int v = 0; v < n; ++v) {
      Eigen::VectorXd row = Eigen::VectorXd::Zero(c);
      for (int e = weights.offsets[v]; e < weights.offsets[v + 1]; ++e) row[weights.markers[e]] = weights.weights[e];
      worst = std::max(worst, (row - expected.row(v).transpose()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9) << "largest weight " << expected.cwiseAbs().maxCoeff();
  }
}

TEST(ShellDeformer, RestPoseIsReproducedExactly) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  ShellDeformer deformer = make(mesh, points);
  deformer.deform(rest_positions(mesh, points));
  auto normals = vertex_normals(mesh);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_LT(glm::distance(deformer.positions()[i], mesh.positions[i]), 1e-12) << i;
    EXPECT_LT(glm::distance(deformer.normals()[i], normals[i]), 1e-12) << i;
  }
}

TEST(ShellDeformer, RigidMotionsAreExact) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  ShellDeformer deformer = make(mesh, points);
  auto normals = vertex_normals(mesh);
  glm::dmat3 rotation = glm::mat3_cast(glm::angleAxis(1.1, glm::normalize(glm::dvec3(0.3, 1.0, -0.4))));
  glm::dvec3 translation(4.0, -20.0, 7.5);
  std::vector<glm::dvec3> moved;
  for (const auto& p : rest_positions(mesh, points)) moved.push_back(rotation * p + translation);
  deformer.deform(moved);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_LT(glm::distance(deformer.positions()[i], rotation * mesh.positions[i] + translation), 1e-9) << i;
    EXPECT_LT(glm::distance(deformer.normals()[i], rotation * normals[i]), 1e-9) << i;
  }
}

TEST(ShellDeformer, MarkersBetweenVerticesAreMetExactly) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  ASSERT_GE(points.size(), 25u);
  auto targets = smooth_motion(rest_positions(mesh, points));
  for (int k : {16, 0}) {
    ShellOptions options;
    options.weights_per_vertex = k;
    ShellDeformer deformer = make(mesh, points, options);
    deformer.deform(targets);
    Mesh deformed = mesh;
    deformed.positions = deformer.positions();
    for (size_t m = 0; m < points.size(); ++m)
      EXPECT_LT(glm::distance(evaluate(deformed, points[m]), targets[m]), 1e-9) << "k " << k << " marker " << m;
  }
}

// A layer that places some vertices itself (the mesh's pieces) has the deformer leave them out: the
// others come out exactly as before, and the skipped ones keep what they held.
TEST(ShellDeformer, SkippedVerticesAreLeftAndTheOthersUnchanged) {
  Mesh mesh = curved_sheet(true, true);
  auto points = scatter_markers(mesh);
  auto targets = smooth_motion(rest_positions(mesh, points));
  ShellDeformer all = make(mesh, points), some = make(mesh, points);
  std::vector<bool> skipped(mesh.positions.size(), false);
  for (size_t i = 0; i < skipped.size(); i += 3) skipped[i] = true;
  skipped.back() = true;  // on the island, which moves rigidly
  some.skip_vertices(skipped);
  const std::vector<glm::dvec3> before = some.positions();
  all.deform(targets);
  some.deform(targets);
  int moved = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (skipped[i]) {
      EXPECT_EQ(some.positions()[i], before[i]) << i;
      continue;
    }
    EXPECT_EQ(some.positions()[i], all.positions()[i]) << i;
    EXPECT_EQ(some.normals()[i], all.normals()[i]) << i;
    moved += some.positions()[i] != mesh.positions[i];
  }
  EXPECT_GT(moved, 100);
  some.skip_vertices({});  // none skipped again
  some.deform(targets);
  EXPECT_EQ(some.positions(), all.positions());
}

TEST(ShellDeformer, TheSameSceneInMillimetresDeformsTheSameUpToScale) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  auto targets = smooth_motion(rest_positions(mesh, points));
  Mesh millimetres = mesh;
  for (auto& p : millimetres.positions) p *= 10.0;
  std::vector<glm::dvec3> scaled_targets;
  for (const auto& p : targets) scaled_targets.push_back(10.0 * p);
  ShellDeformer cm = make(mesh, points), mm = make(millimetres, points);
  cm.deform(targets);
  mm.deform(scaled_targets);
  // The per-frame sum runs in single precision (as on the GPU): equal to float rounding of displacements of
  // a few cm (a scale error would be of the size of the displacements).
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_LT(glm::distance(mm.positions()[i], 10.0 * cm.positions()[i]), 1e-5) << i;
    EXPECT_LT(glm::distance(mm.normals()[i], cm.normals()[i]), 1e-6) << i;
  }
}

TEST(ShellDeformer, NormalsFollowTheDeformedSurface) {
  Mesh mesh = curved_sheet(false);
  auto points = scatter_markers(mesh);
  auto targets = smooth_motion(rest_positions(mesh, points));
  ShellDeformer deformer = make(mesh, points);
  deformer.deform(targets);
  Mesh deformed = mesh;
  deformed.positions = deformer.positions();
  auto mesh_normals = vertex_normals(deformed);
  double worst = 0.0, sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    double y = std::abs(mesh.positions[i].y), x = std::abs(mesh.positions[i].x);
    if (y > 6.0 || x > 5.5) continue;  // the sheet's border, where vertex normals are one-sided
    double angle = std::acos(std::min(1.0, glm::dot(deformer.normals()[i], mesh_normals[i]))) * 180.0 / M_PI;
    worst = std::max(worst, angle);
    sum += angle;
    ++count;
  }
  // Both are discrete estimates of the deformed surface's normal; they agree to a few tenths of a degree.
  EXPECT_LT(sum / count, 0.5);
  EXPECT_LT(worst, 3.0);
}

TEST(ShellDeformer, TruncatedWeightsStayCloseToTheFullField) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  auto targets = smooth_motion(rest_positions(mesh, points));
  ShellOptions full_options;
  full_options.weights_per_vertex = 0;
  ShellDeformer truncated = make(mesh, points), full = make(mesh, points, full_options);
  EXPECT_LE(truncated.report().mean_weights_per_vertex, 18.0);  // the markers' own triangles keep all
  truncated.deform(targets);
  full.deform(targets);
  double worst = 0.0, largest = 0.0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    worst = std::max(worst, glm::distance(truncated.positions()[i], full.positions()[i]));
    largest = std::max(largest, glm::distance(full.positions()[i], mesh.positions[i]));
  }
  EXPECT_LT(worst, 0.05 * largest) << "largest displacement " << largest;
}

TEST(ShellDeformer, AHoleSeparatesItsSides) {
  // Markers just above and below the mouth pulled apart: the lips part, the far side of the hole does not
  // follow the near side's marker.
  Mesh mesh = curved_sheet(true);
  std::vector<SurfacePoint> points;
  auto triangle_at = [&](int i, int j) {  // the first triangle of grid cell (i, j)
    int t = 0;
    for (; t < static_cast<int>(mesh.triangles.size()); ++t)
      if (mesh.triangles[t][0] == j * 37 + i) break;
    return t;
  };
  for (int i = 2; i < 36; i += 5)
    for (int j = 2; j < 40; j += 5) points.push_back({triangle_at(i, j), {0.4, 0.3, 0.3}});
  points.push_back({triangle_at(18, 15), {0.4, 0.3, 0.3}});  // just above the hole (row 14)
  points.push_back({triangle_at(18, 13), {0.4, 0.3, 0.3}});  // just below
  auto rest = rest_positions(mesh, points);
  auto targets = rest;
  targets[targets.size() - 1].y -= 1.0;  // the lower lip down by 1 cm
  ShellDeformer deformer = make(mesh, points);
  deformer.deform(targets);
  int above = 15 * 37 + 18, below = 14 * 37 + 18;  // the hole's two rims at its middle column
  double rim_above = deformer.positions()[above].y - mesh.positions[above].y;
  double rim_below = deformer.positions()[below].y - mesh.positions[below].y;
  EXPECT_LT(rim_below, -0.5);
  EXPECT_GT(rim_above, -0.25) << "the upper rim follows the lower lip's marker";
}

TEST(ShellDeformer, PiecesWithoutMarkersMoveRigidlyAndAreReported) {
  Mesh mesh = curved_sheet(true, true);
  auto points = scatter_markers(mesh);
  auto made = make_shell_deformer(mesh, points, {}, {}, {});
  ASSERT_TRUE(made.ok()) << made.error().message;
  ASSERT_EQ(made->report().markerless_pieces.size(), 1u);
  EXPECT_EQ(made->report().markerless_pieces[0].vertices, 3);
  EXPECT_EQ(made->report().markerless_pieces[0].around, static_cast<int>(mesh.positions.size()) - 3);
  EXPECT_EQ(made->report().rigid_vertices, 3);
  glm::dmat3 rotation = glm::mat3_cast(glm::angleAxis(0.4, glm::dvec3(0.0, 1.0, 0.0)));
  std::vector<glm::dvec3> moved;
  for (const auto& p : rest_positions(mesh, points)) moved.push_back(rotation * p);
  made->deform(moved);
  EXPECT_LT(glm::distance(made->positions().back(), rotation * mesh.positions.back()), 1e-9);

  // The same with the region named: the piece caught by the region still moves rigidly.
  std::vector<bool> region(mesh.positions.size(), true);
  auto named = make_shell_deformer(mesh, points, {}, region, {});
  ASSERT_TRUE(named.ok()) << named.error().message;
  EXPECT_EQ(named->report().markerless_pieces.size(), 1u);
}

// A region that ends across the sheet, with a band beyond it: markers exact, no step where the region
// ends (the field at the border's outer vertices is the border's, less a little), rigid beyond the band,
// and the rest pose and rigid motions exact as without it.
TEST(ShellDeformer, TheFieldFadesToTheRigidMotionAcrossTheBand) {
  Mesh mesh = curved_sheet(false);
  std::vector<SurfacePoint> points;
  for (const auto& p : scatter_markers(mesh))
    if (evaluate(mesh, p).y < 0.5) points.push_back(p);
  ASSERT_GE(points.size(), 12u);
  std::vector<bool> region(mesh.positions.size());
  for (size_t v = 0; v < region.size(); ++v) region[v] = mesh.positions[v].y <= 1.0;
  const RegionFade fade = fade_beyond_region(mesh, region, points, 3.0);
  ShellOptions options;
  options.keep = fade.keep;
  auto faded = make_shell_deformer(mesh, points, {}, fade.covered, options);
  ASSERT_TRUE(faded.ok()) << faded.error().message;
  auto stepped = make_shell_deformer(mesh, points, {}, region, {});
  ASSERT_TRUE(stepped.ok()) << stepped.error().message;
  EXPECT_EQ(faded->report().faded_vertices, fade.band_vertices);

  const std::vector<glm::dvec3> rest = rest_positions(mesh, points);
  faded->deform(rest);
  EXPECT_LT(test_largest_difference(faded->positions(), mesh.positions), 1e-12);
  const auto targets = smooth_motion(rest);
  faded->deform(targets);
  stepped->deform(targets);
  Mesh deformed = mesh;
  deformed.positions = faded->positions();
  for (size_t m = 0; m < points.size(); ++m) EXPECT_LT(glm::distance(evaluate(deformed, points[m]), targets[m]), 1e-9);
  // The jump of the displacement (from the markers' rigid motion) across each edge leaving the region.
  auto largest_jump = [&](const ShellDeformer& deformer) {
    double jump = 0.0;
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (region[a] == region[b]) continue;
        const RigidTransform& rigid = deformer.rigid_motion();
        const glm::dvec3 da = deformer.positions()[a] - rigid.apply(mesh.positions[a]);
        const glm::dvec3 db = deformer.positions()[b] - rigid.apply(mesh.positions[b]);
        jump = std::max(jump, glm::distance(da, db));
      }
    return jump;
  };
  const double step = largest_jump(*stepped), faded_jump = largest_jump(*faded);
  EXPECT_GT(step, 0.05);
  EXPECT_LT(faded_jump, 0.25 * step) << "step " << step << ", faded " << faded_jump;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!fade.covered[v] || fade.keep[v] == 0.0) {
      EXPECT_LT(glm::distance(faded->positions()[v], faded->rigid_motion().apply(mesh.positions[v])), 1e-9) << v;
    }
  }
  // Rigid motions stay exact.
  glm::dmat3 rotation = glm::mat3_cast(glm::angleAxis(0.7, glm::normalize(glm::dvec3(0.3, 1.0, -0.4))));
  std::vector<glm::dvec3> moved;
  for (const auto& p : rest) moved.push_back(rotation * p + glm::dvec3(1.0, 2.0, 3.0));
  faded->deform(moved);
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    EXPECT_LT(glm::distance(faded->positions()[v], rotation * mesh.positions[v] + glm::dvec3(1.0, 2.0, 3.0)), 1e-9);
  // The normals come from the faded field's gradient: they agree with the deformed mesh's in the band too.
  faded->deform(targets);
  deformed.positions = faded->positions();
  const auto mesh_normals = vertex_normals(deformed);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    if (fade.keep[v] > 0.0 && fade.keep[v] < 1.0 && std::abs(mesh.positions[v].x) < 5.5) {
      EXPECT_LT(std::acos(std::min(1.0, glm::dot(faded->normals()[v], mesh_normals[v]))) * 180.0 / M_PI, 3.0) << v;
    }
  }
}

// Markers marked ignored constrain nothing and take no part in the rigid fit: the field is the one the
// other markers make alone, whatever the ignored ones do.
TEST(ShellDeformer, IgnoredMarkersConstrainNothing) {
  Mesh mesh = curved_sheet(true);
  const auto points = scatter_markers(mesh);
  std::vector<SurfacePoint> kept;
  ShellOptions options;
  options.ignored.assign(points.size(), false);
  for (size_t m = 0; m < points.size(); ++m) {
    options.ignored[m] = m % 3 == 1;
    if (!options.ignored[m]) kept.push_back(points[m]);
  }
  auto with_ignored = make_shell_deformer(mesh, points, {}, {}, options);
  ASSERT_TRUE(with_ignored.ok()) << with_ignored.error().message;
  EXPECT_EQ(with_ignored->report().ignored_markers.size(), points.size() / 3);
  ShellDeformer alone = make(mesh, kept);
  auto targets = smooth_motion(rest_positions(mesh, points));
  std::vector<glm::dvec3> kept_targets;
  for (size_t m = 0; m < points.size(); ++m) {
    if (options.ignored[m])
      targets[m] += glm::dvec3(5.0, -3.0, 2.0);  // wherever they are
    else
      kept_targets.push_back(targets[m]);
  }
  with_ignored->deform(targets);
  alone.deform(kept_targets);
  EXPECT_LT(test_largest_difference(with_ignored->positions(), alone.positions()), 1e-9);
  options.ignored.assign(points.size(), true);
  options.ignored[0] = options.ignored[1] = false;
  EXPECT_FALSE(make_shell_deformer(mesh, points, {}, {}, options).ok());
}

TEST(ShellDeformer, BadLayoutsAreRefusedWithTheReason) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  std::vector<std::string> names;
  for (size_t m = 0; m < points.size(); ++m) names.push_back("m" + std::to_string(m));
  {
    auto twice = points;
    twice.push_back(points[4]);
    names.push_back("again");
    auto made = make_shell_deformer(mesh, twice, names, {}, {});
    ASSERT_FALSE(made.ok());
    EXPECT_NE(made.error().message.find("'m4' and 'again' are on the same point"), std::string::npos)
        << made.error().message;
  }
  {
    auto made = make_shell_deformer(mesh, std::vector<SurfacePoint>(points.begin(), points.begin() + 2), {}, {}, {});
    ASSERT_FALSE(made.ok());
    EXPECT_NE(made.error().message.find("at least 3"), std::string::npos);
  }
  {
    auto off = points;
    off[2].triangle = static_cast<int>(mesh.triangles.size());
    auto made = make_shell_deformer(mesh, off, names, {}, {});
    ASSERT_FALSE(made.ok());
    EXPECT_NE(made.error().message.find("'m2' is not on the mesh"), std::string::npos) << made.error().message;
  }
  {
    Mesh fin = mesh;  // a third triangle on one edge
    int base = static_cast<int>(fin.positions.size());
    fin.positions.push_back({0.0, 0.0, 20.0});
    fin.triangles.push_back({fin.triangles[0][0], fin.triangles[0][2], base});  // the cell's diagonal
    auto made = make_shell_deformer(fin, points, {}, {}, {});
    ASSERT_FALSE(made.ok());
    EXPECT_NE(made.error().message.find("not manifold"), std::string::npos) << made.error().message;
  }
  {  // four markers in one triangle: their constraints can not all be met
    auto crowded = points;
    const int t = points[5].triangle;
    for (auto b :
         {glm::dvec3(0.6, 0.2, 0.2), glm::dvec3(0.2, 0.6, 0.2), glm::dvec3(0.2, 0.2, 0.6), glm::dvec3(0.4, 0.3, 0.3)})
      crowded.push_back({t, b});
    crowded.erase(crowded.begin() + 5);
    auto made = make_shell_deformer(mesh, crowded, {}, {}, {});
    ASSERT_FALSE(made.ok());
    EXPECT_NE(made.error().message.find("dependent"), std::string::npos) << made.error().message;
  }
  {  // two markers close together but apart (a hundredth of an edge): met, both
    auto close = points;
    SurfacePoint near = points[5];
    near.barycentric += glm::dvec3(0.01, -0.005, -0.005);
    close.push_back(near);
    for (double stretch : {0.0, 0.1}) {
      ShellOptions options;
      options.stretch = stretch;
      auto made = make_shell_deformer(mesh, close, {}, {}, options);
      ASSERT_TRUE(made.ok()) << made.error().message;
    }
  }
  {
    ShellOptions bad;
    bad.stretch = -1.0;
    EXPECT_FALSE(make_shell_deformer(mesh, points, {}, {}, bad).ok());
  }
}

// A farm's tasks run with other thread counts than a workstation: the same bytes either way.
TEST(ShellDeformer, AnyThreadCountGivesTheSameBits) {
  Mesh mesh = curved_sheet(true);
  auto points = scatter_markers(mesh);
  const auto moved = smooth_motion(rest_positions(mesh, points));
  std::vector<glm::dvec3> positions, normals;
  for (int threads : {1, 2, 3, 5}) {
    ShellOptions options;
    options.threads = threads;
    ShellDeformer deformer = make(mesh, points, options);
    deformer.deform(moved);
    if (positions.empty()) {
      positions = deformer.positions();
      normals = deformer.normals();
      continue;
    }
    ASSERT_EQ(std::memcmp(positions.data(), deformer.positions().data(), positions.size() * sizeof(glm::dvec3)), 0)
        << threads << " threads";
    ASSERT_EQ(std::memcmp(normals.data(), deformer.normals().data(), normals.size() * sizeof(glm::dvec3)), 0)
        << threads << " threads";
  }
}

}  // namespace
}  // namespace facewarp
