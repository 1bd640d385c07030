// Projections fitted to markers sampled on known primitives recover the primitive, and `auto` picks
// the projection that distorts the layout least.
#include "geometry/projection.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace facewarp {
namespace {

// Markers on the front of a primitive (facing +z), with outward normals and _L/_R pairs (x ↔ -x).
template <class Surface>
ProjectionFitInput sample(Surface surface, int columns = 9, int rows = 9) {
  ProjectionFitInput input;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      double s = (i - (columns - 1) / 2.0) / ((columns - 1) / 2.0);  // -1 .. 1
      double t = (j - (rows - 1) / 2.0) / ((rows - 1) / 2.0);
      auto [p, n] = surface(s, t);
      input.positions.push_back(p);
      input.normals.push_back(n);
    }
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns / 2; ++i)
      input.mirror_pairs.push_back({j * columns + (columns - 1 - i), j * columns + i});  // (left = +x, right)
  return input;
}

auto cylinder(glm::dvec3 centre, double radius) {
  return [=](double s, double t) {
    double angle = 1.1 * s;
    glm::dvec3 n(std::sin(angle), 0, std::cos(angle));
    return std::pair{centre + radius * n + glm::dvec3(0, 8 * t, 0), n};
  };
}

TEST(Projection, CylinderIsRecovered) {
  auto input = sample(cylinder({1, 2, -3}, 8.0));
  auto fit = fit_projection(ProjectionType::cylindrical, input);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->radii.x, 8.0, 1e-9);
  EXPECT_NEAR(fit->centre.x, 1.0, 1e-9);
  EXPECT_NEAR(fit->centre.z, -3.0, 1e-9);
  EXPECT_NEAR(std::abs(fit->up.y), 1.0, 1e-12);
  EXPECT_NEAR(fit->forward.z, 1.0, 1e-12);
  EXPECT_NEAR(fit->right.x, 1.0, 1e-12);
  EXPECT_LT(fit->rms_residual, 1e-9);
  // Unrolled, the cylinder is isometric up to chord-versus-arc lengths between neighbours.
  EXPECT_LT(fit->distortion, 5e-3);
  // Domain orientation: u grows with +x (the performer's left), v with +y.
  glm::dvec2 a = fit->project({1 + 8 * std::sin(0.1), 2, -3 + 8 * std::cos(0.1)});
  glm::dvec2 b = fit->project({1, 3, 5});
  EXPECT_GT(a.x, 0.0);
  EXPECT_GT(b.y, 0.0);
}

TEST(Projection, TiltedCylinderAxisIsFound) {
  double pitch = 0.2;
  auto input = sample([&](double s, double t) {
    auto [p, n] = cylinder({0, 0, 0}, 7.0)(s, t);
    auto rotate = [&](glm::dvec3 v) {  // about x
      return glm::dvec3(v.x, std::cos(pitch) * v.y - std::sin(pitch) * v.z,
                        std::sin(pitch) * v.y + std::cos(pitch) * v.z);
    };
    return std::pair{rotate(p), rotate(n)};
  });
  auto fit = fit_projection(ProjectionType::cylindrical, input);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->radii.x, 7.0, 0.05);  // the pitch search is in 1° steps
  EXPECT_NEAR(std::asin(fit->up.z), pitch, 0.5 * M_PI / 180.0 + 1e-9);
}

TEST(Projection, EllipsoidIsRecovered) {
  glm::dvec3 radii(7, 10, 9);
  auto input = sample([&](double s, double t) {
    double longitude = 1.2 * s, latitude = 0.9 * t;
    glm::dvec3 d(std::sin(longitude) * std::cos(latitude), std::sin(latitude),
                 std::cos(longitude) * std::cos(latitude));
    glm::dvec3 p = radii * d;
    glm::dvec3 n = glm::normalize(p / (radii * radii));
    return std::pair{p + glm::dvec3(0, 1, 0), n};
  });
  auto fit = fit_projection(ProjectionType::ellipsoidal, input);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->radii.x, 7.0, 0.02);
  EXPECT_NEAR(fit->radii.y, 10.0, 0.05);
  EXPECT_NEAR(fit->radii.z, 9.0, 0.02);
  EXPECT_NEAR(fit->centre.y, 1.0, 0.02);
  EXPECT_LT(fit->rms_residual, 1e-2);
}

TEST(Projection, AutoPicksTheLeastDistortion) {
  auto plane = sample([](double s, double t) {
    return std::pair{glm::dvec3(5 * s, 6 * t, 0.01 * s * s), glm::dvec3(0, 0, 1)};
  });
  auto on_plane = fit_auto_projection(plane);
  ASSERT_TRUE(on_plane.ok()) << on_plane.error().message;
  EXPECT_EQ(on_plane->chosen.type, ProjectionType::planar);

  auto on_cylinder = fit_auto_projection(sample(cylinder({0, 0, 0}, 6.0)));
  ASSERT_TRUE(on_cylinder.ok());
  EXPECT_EQ(on_cylinder->chosen.type, ProjectionType::cylindrical);
  EXPECT_EQ(on_cylinder->candidates.size(), 3u);

  auto sphere = sample([](double s, double t) {
    double longitude = 1.3 * s, latitude = 1.1 * t;
    glm::dvec3 d(std::sin(longitude) * std::cos(latitude), std::sin(latitude),
                 std::cos(longitude) * std::cos(latitude));
    return std::pair{8.0 * d, d};
  });
  auto on_sphere = fit_auto_projection(sphere);
  ASSERT_TRUE(on_sphere.ok());
  EXPECT_EQ(on_sphere->chosen.type, ProjectionType::ellipsoidal);
  for (const auto& [type, candidate] : on_sphere->candidates) {
    if (!candidate.ok()) continue;
    EXPECT_GE(candidate->distortion, on_sphere->chosen.distortion);
  }
}

TEST(Projection, DegenerateInputIsRejected) {
  ProjectionFitInput two{{{0, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {0, 0, 1}}, {}};
  EXPECT_FALSE(fit_projection(ProjectionType::planar, two).ok());
  ProjectionFitInput same{{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}}, {}};
  auto fit = fit_projection(ProjectionType::planar, same);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("same position"), std::string::npos);
  auto flat = sample([](double s, double t) { return std::pair{glm::dvec3(5 * s, 6 * t, 0), glm::dvec3(0, 0, 1)}; });
  EXPECT_FALSE(fit_projection(ProjectionType::cylindrical, flat).ok());
}

// Markers all on the midline (a profile curve: forehead, nose, lips, chin) span no width across the face:
// every projection would squash them onto a line and the triangulation would be slivers. Each fit is
// refused with the reason, and so is the automatic choice; an ellipsoid far larger than the face is too.
TEST(Projection, MarkersOnALineAcrossTheFaceAreRefused) {
  ProjectionFitInput midline;
  for (int k = 0; k < 12; ++k) {
    double t = k / 11.0 * 2.0 - 1.0;                                                               // up the face
    midline.positions.push_back({0.0, 10.0 * t, 3.0 * std::cos(1.2 * t) + (k == 6 ? 1.5 : 0.0)});  // the nose
    midline.normals.push_back(glm::normalize(glm::dvec3(0.0, 0.3 * std::sin(1.2 * t), 1.0)));
  }
  for (auto type : {ProjectionType::planar, ProjectionType::cylindrical, ProjectionType::ellipsoidal}) {
    auto fit = fit_projection(type, midline);
    ASSERT_FALSE(fit.ok()) << to_string(type) << " fitted " << fit->describe();
  }
  auto chosen = fit_auto_projection(midline);
  ASSERT_FALSE(chosen.ok());
  EXPECT_NE(chosen.error().message.find("the markers lie along one line across the face"), std::string::npos)
      << chosen.error().message;

  // A gently curved patch: an ellipsoid that explains it would be far larger than the face.
  auto shallow = sample([](double s, double t) {
    return std::pair{glm::dvec3(5 * s, 6 * t, 1e-4 * (s * s + t * t)), glm::dvec3(0, 0, 1)};
  });
  auto ellipsoid = fit_projection(ProjectionType::ellipsoidal, shallow);
  if (ellipsoid.ok()) {
    EXPECT_LE(std::max({ellipsoid->radii.x, ellipsoid->radii.y, ellipsoid->radii.z}), 100.0 * 16.0)
        << ellipsoid->describe();
  }
}

}  // namespace
}  // namespace facewarp
