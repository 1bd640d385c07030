// The procedural head of the embedded default scene: a C1-smooth star-shaped face shell defined over a
// sinusoidal parameter domain, meshed by a constrained Delaunay triangulation whose points are relaxed
// towards even 3-D edge lengths, and a facial mocap marker template whose markers are vertices of that mesh.

#include "geometry/procedural_head.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <glm/geometric.hpp>

#include "geometry/mesh_setup.h"

namespace facewarp {
namespace {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;
using Triangle = std::array<int, 3>;
using Polyline = std::vector<Vec2>;

constexpr double kPi = std::numbers::pi;
constexpr double radians(double degrees) {
  return degrees * kPi / 180.0;
}

// ---------------------------------------------------------------------------------------------------------
// Shape. The parameter domain is the sinusoidal projection of a sphere of radius kDomainRadius:
// U = R · longitude · cos(latitude), V = R · latitude, in cm. Longitude 0 faces +z, latitude 0 passes just
// below the eyes. Near the front U and V are close to x and y, so features are placed in (U, V).
// The surface is r(direction) · direction with r > 0 smooth, so it can neither fold nor self-intersect.

constexpr double kDomainRadius = 10.0;

// The open border of the shell: a superellipse in (longitude, latitude), so it has no corners.
constexpr double kBorderLongitude = radians(108.0);
constexpr double kBorderLatitudeCentre = radians(2.5);
constexpr double kBorderLatitudeHalf = radians(72.5);
constexpr double kBorderExponent = 5.0;

double logistic(double t) {
  return 1.0 / (1.0 + std::exp(-t));
}

Vec2 domain_from_angles(double longitude, double latitude) {
  return {kDomainRadius * longitude * std::cos(latitude), kDomainRadius * latitude};
}

// An axis-aligned Gaussian in the domain; height in cm along the radial direction.
struct Bump {
  double u, v, sigma_u, sigma_v, height;
};

double gaussian(const Bump& bump, double u, double v) {
  double du = (u - bump.u) / bump.sigma_u;
  double dv = (v - bump.v) / bump.sigma_v;
  return bump.height * std::exp(-0.5 * (du * du + dv * dv));
}

constexpr double kEyeCentreU = 3.2;
constexpr double kEyeCentreV = 1.8;
constexpr double kMouthCentreV = -5.5;
constexpr double kNoseTipV = -2.4;
constexpr double kEyeHalfWidth = 1.5;
constexpr double kEyeUpperHeight = 0.62;
constexpr double kEyeLowerHeight = 0.55;
constexpr double kEyeTilt = 0.12;  // outer corner higher than the inner one
constexpr double kMouthHalfWidth = 2.5;
constexpr double kMouthCornerLift = -0.05;  // the face curving away makes level corners look raised

constexpr Bump kMidlineBumps[] = {
    {0.0, 7.0, 4.5, 2.8, 0.7},                    // forehead
    {0.0, 3.1, 1.1, 0.6, 0.25},                   // glabella
    {0.0, kNoseTipV + 0.05, 0.55, 0.5, 0.55},     // rounded nose tip
    {0.0, kMouthCentreV + 0.3, 2.6, 1.5, 0.6},    // muzzle over the teeth
    {0.0, kMouthCentreV + 0.4, 1.7, 0.3, 0.5},    // upper lip
    {0.0, kMouthCentreV - 0.45, 1.5, 0.35, 0.6},  // lower lip
    {0.0, kMouthCentreV, 2.0, 0.2, -0.15},        // lips rolling into the opening
    {0.0, kMouthCentreV - 1.5, 1.4, 0.4, -0.2},   // groove under the lower lip
    {0.0, -8.5, 1.8, 1.2, 0.9},                   // chin
};

// Listed for the +x side; each also acts mirrored, so the relief is an even function of U.
constexpr Bump kPairedBumps[] = {
    {3.0, 3.3, 1.8, 0.6, 0.55},                                // brow ridge
    {kEyeCentreU, kEyeCentreV, 1.7, 1.1, -0.9},                // eye socket
    {kEyeCentreU, kEyeCentreV - 0.05, 1.0, 0.75, 0.45},        // eyeball under the lids
    {4.8, -0.6, 1.5, 1.0, 0.6},                                // cheekbone
    {3.4, -3.2, 1.6, 1.4, 0.35},                               // cheek
    {1.25, kNoseTipV - 0.45, 0.45, 0.42, 0.85},                // nostril wing
    {kMouthHalfWidth + 0.15, kMouthCentreV, 0.4, 0.4, -0.15},  // mouth corner
    {6.8, 4.2, 1.4, 1.6, -0.3},                                // temple
    {9.6, -6.3, 1.6, 1.4, 0.6},                                // angle of the jaw
    {6.4, -8.4, 1.5, 1.2, 0.5},                                // body of the jaw
};

// Nose ridge from the nasion to the tip: a profile along V that grows towards the tip and ends in a steep
// underside, with a width that widens towards the tip.
double nose_height(double u, double v) {
  double along = (2.2 - v) / (2.2 - kNoseTipV);  // 0 at the nasion, 1 at the tip
  double profile = (0.35 + 1.65 * along) * logistic((2.6 - v) / 0.4) * logistic((v - kNoseTipV + 0.45) / 0.22);
  double half_width = 0.45 + 0.5 * logistic((0.2 - v) / 1.2);
  return profile * std::exp(-0.5 * (u / half_width) * (u / half_width));
}

double relief(double u, double v) {
  double height = nose_height(u, v);
  for (const Bump& bump : kMidlineBumps) height += gaussian(bump, u, v);
  for (const Bump& bump : kPairedBumps) height += gaussian(bump, u, v) + gaussian(bump, -u, v);
  return height;
}

// A skull-like base: ellipsoidal vertically, a superellipse horizontally (flatter front than an ellipse),
// with a narrower jaw and a lower face that reaches further forward.
double skull_radius(double longitude, double latitude) {
  double dx = std::cos(latitude) * std::sin(longitude);
  double dy = std::sin(latitude);
  double dz = std::cos(latitude) * std::cos(longitude);
  double half_width = 7.6 - 1.2 * logistic((-dy - 0.45) / 0.12);
  double mandible = (dy + 0.75) / 0.12;
  double half_depth = 9.2 + 1.4 * logistic((-dy - 0.3) / 0.1) + 4.0 * std::exp(-mandible * mandible);
  double half_height = 11.6 + 0.4 * std::tanh(dy / 0.2);
  constexpr double exponent = 2.4;
  double horizontal = std::pow(
      std::pow(std::abs(dx) / half_width, exponent) + std::pow(std::abs(dz) / half_depth, exponent), 2.0 / exponent);
  double vertical = (dy / half_height) * (dy / half_height);
  return 1.0 / std::sqrt(horizontal + vertical);
}

// Evaluated on |U| and mirrored afterwards, so mirrored parameters give exactly mirrored points.
Vec3 head_point(Vec2 domain) {
  double u = std::abs(domain.x);
  double latitude = domain.y / kDomainRadius;
  double longitude = u / (kDomainRadius * std::cos(latitude));
  double radius = skull_radius(longitude, latitude) + relief(u, domain.y);
  Vec3 point = radius * Vec3(std::cos(latitude) * std::sin(longitude), std::sin(latitude),
                             std::cos(latitude) * std::cos(longitude));
  if (domain.x < 0.0) point.x = -point.x;
  return point;
}

struct Chart {
  Vec3 position, d_du, d_dv;
};

Chart chart_at(Vec2 domain) {
  constexpr double step = 1e-4;
  Vec3 du = head_point(domain + Vec2(step, 0.0)) - head_point(domain - Vec2(step, 0.0));
  Vec3 dv = head_point(domain + Vec2(0.0, step)) - head_point(domain - Vec2(0.0, step));
  return {head_point(domain), du / (2.0 * step), dv / (2.0 * step)};
}

// ---------------------------------------------------------------------------------------------------------
// Curves in the domain. Openings are lens shapes between an upper and a lower curve over t ∈ [-1, 1],
// meeting at corners t = ±1. For the +x eye t = -1 is the inner (medial) corner.

Vec2 eyelid(double t, bool upper) {
  double opening = 1.0 - t * t;
  double v = upper ? kEyeUpperHeight * opening * (1.0 - 0.15 * t) : -kEyeLowerHeight * opening * (1.0 + 0.1 * t);
  return {kEyeCentreU + kEyeHalfWidth * t, kEyeCentreV + kEyeTilt * t + v};
}

Vec2 lip(double t, bool upper, double lip_gap) {
  double opening = lip_gap * (1.0 - t * t);
  return {kMouthHalfWidth * t, kMouthCentreV + kMouthCornerLift * t * t + (upper ? opening : -opening)};
}

Vec2 border_point(double angle) {
  auto signed_power = [](double value) {
    return std::copysign(std::pow(std::abs(value), 2.0 / kBorderExponent), value);
  };
  return domain_from_angles(kBorderLongitude * signed_power(std::cos(angle)),
                            kBorderLatitudeCentre + kBorderLatitudeHalf * signed_power(std::sin(angle)));
}

template <class Curve>
Polyline dense_curve(Curve curve, double t0, double t1, int segments) {
  Polyline points;
  for (int i = 0; i <= segments; ++i) points.push_back(curve(t0 + (t1 - t0) * i / segments));
  return points;
}

// The +x half of the border from the top of the midline to its bottom. cos(±π/2) is not exactly zero in
// floating point, so the ends are put on the midline explicitly: mirroring must map them onto themselves.
Polyline half_border() {
  Polyline points = dense_curve(border_point, kPi / 2, -kPi / 2, 4000);
  points.front().x = 0.0;
  points.back().x = 0.0;
  return points;
}

// A point beside an upper or lower curve of an opening, along its normal in the domain, away from the hole.
template <class Curve>
Vec2 beside_curve(Curve curve, double t, bool upper, double distance) {
  constexpr double dt = 1e-4;
  Vec2 tangent = glm::normalize(curve(t + dt) - curve(t - dt));
  Vec2 normal(-tangent.y, tangent.x);
  if ((normal.y > 0.0) != upper) normal = -normal;
  return curve(t) + distance * normal;
}

// ---------------------------------------------------------------------------------------------------------
// Target edge length: finer near the openings, where lips and lids need more resolution.

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 ab = b - a;
  double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

// Distance to the polyline, or `far` when it is at least that far away.
double distance_to_polyline(Vec2 p, const Polyline& line, double far) {
  double best = far;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    Vec2 low = glm::min(line[i], line[i + 1]), high = glm::max(line[i], line[i + 1]);
    Vec2 outside = glm::max(glm::max(low - p, p - high), Vec2(0.0));
    if (outside.x >= best || outside.y >= best) continue;
    best = std::min(best, distance_to_segment(p, line[i], line[i + 1]));
  }
  return best;
}

class SizeField {
 public:
  SizeField(double spacing, std::vector<Polyline> openings)
      : coarse_(spacing), fine_(std::min(0.5 * spacing, kFinestNeeded)), openings_(std::move(openings)) {}

  double operator()(Vec2 p) const {
    double distance = kFineBand + kGradingWidth;  // beyond it the size is coarse anyway
    for (const Polyline& opening : openings_) distance = distance_to_polyline(p, opening, distance);
    double s = std::clamp((distance - kFineBand) / kGradingWidth, 0.0, 1.0);
    return fine_ + (coarse_ - fine_) * s * s * (3.0 - 2.0 * s);
  }
  double finest() const { return fine_; }

 private:
  static constexpr double kFinestNeeded = 0.25;  // lid and lip markers sit about this far from the openings
  static constexpr double kFineBand = 0.3;
  static constexpr double kGradingWidth = 2.0;
  double coarse_, fine_;
  std::vector<Polyline> openings_;
};

// Points along a dense polyline, spaced by the size field measured along the 3-D curve; ends kept.
Polyline resample(const Polyline& dense, const SizeField& size) {
  std::vector<double> cumulative{0.0};
  for (size_t i = 1; i < dense.size(); ++i) {
    double length = glm::length(head_point(dense[i]) - head_point(dense[i - 1]));
    cumulative.push_back(cumulative.back() + length / size(0.5 * (dense[i] + dense[i - 1])));
  }
  int count = std::max(1, static_cast<int>(std::lround(cumulative.back())));
  Polyline points{dense.front()};
  size_t segment = 1;
  for (int k = 1; k < count; ++k) {
    double target = cumulative.back() * k / count;
    while (cumulative[segment] < target) ++segment;
    double t = (target - cumulative[segment - 1]) / (cumulative[segment] - cumulative[segment - 1]);
    points.push_back(dense[segment - 1] + t * (dense[segment] - dense[segment - 1]));
  }
  points.push_back(dense.back());
  return points;
}

Polyline straight_line(Vec2 a, Vec2 b) {
  return dense_curve([&](double t) { return a + t * (b - a); }, 0.0, 1.0, 400);
}

struct PolygonProbe {
  bool inside;
  bool clear;  // no edge nearer than the clearance
};

PolygonProbe probe_polygon(const Polyline& polygon, Vec2 p, double clearance) {
  PolygonProbe probe{false, true};
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    Vec2 a = polygon[j], b = polygon[i];
    if ((a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y)) probe.inside = !probe.inside;
    Vec2 outside = glm::max(glm::max(glm::min(a, b) - p, p - glm::max(a, b)), Vec2(0.0));
    if (probe.clear && outside.x < clearance && outside.y < clearance)
      probe.clear = distance_to_segment(p, a, b) >= clearance;
  }
  return probe;
}

// ---------------------------------------------------------------------------------------------------------
// Constrained Delaunay triangulation of the +x half domain.

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase =
    CGAL::Constrained_triangulation_face_base_2<Kernel, CGAL::Triangulation_face_base_with_info_2<int, Kernel>>;
using Cdt =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel, CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>,
                                               CGAL::No_constraint_intersection_tag>;

// Faces reached from the infinite face crossing `level` constraints get `level`; inside the region is odd.
void mark_nesting_levels(Cdt& cdt) {
  for (auto face : cdt.all_face_handles()) face->info() = -1;
  std::vector<Cdt::Face_handle> frontier{cdt.infinite_face()};
  for (int level = 0; !frontier.empty(); ++level) {
    std::vector<Cdt::Face_handle> next_frontier;
    while (!frontier.empty()) {
      Cdt::Face_handle face = frontier.back();
      frontier.pop_back();
      if (face->info() != -1) continue;
      face->info() = level;
      for (int i = 0; i < 3; ++i) {
        Cdt::Face_handle neighbour = face->neighbor(i);
        if (neighbour->info() != -1) continue;
        (cdt.is_constrained({face, i}) ? next_frontier : frontier).push_back(neighbour);
      }
    }
    frontier = std::move(next_frontier);
  }
}

// Triangles inside the region bounded by the loops, counter-clockwise in the domain.
std::vector<Triangle> triangulate(const Polyline& points, const std::vector<std::vector<int>>& loops) {
  Cdt cdt;
  std::vector<Cdt::Vertex_handle> handles;
  Cdt::Face_handle hint;
  for (size_t i = 0; i < points.size(); ++i) {
    Cdt::Vertex_handle handle = cdt.insert(Cdt::Point(points[i].x, points[i].y), hint);
    handle->info() = static_cast<int>(i);
    hint = handle->face();
    handles.push_back(handle);
  }
  for (const auto& loop : loops)
    for (size_t i = 0; i < loop.size(); ++i)
      cdt.insert_constraint(handles[loop[i]], handles[loop[(i + 1) % loop.size()]]);
  if (cdt.number_of_vertices() != points.size()) throw std::logic_error("procedural head: duplicate domain points");
  mark_nesting_levels(cdt);
  std::vector<Triangle> triangles;
  for (auto face : cdt.finite_face_handles())
    if (face->info() % 2 == 1)
      triangles.push_back({face->vertex(0)->info(), face->vertex(1)->info(), face->vertex(2)->info()});
  return triangles;
}

std::vector<std::pair<int, int>> unique_edges(const std::vector<Triangle>& triangles) {
  std::vector<std::pair<int, int>> edges;
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) edges.emplace_back(std::minmax(t[i], t[(i + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

// ---------------------------------------------------------------------------------------------------------
// Quality in 3-D.

double corner_angle(Vec3 at, Vec3 a, Vec3 b) {
  Vec3 u = a - at, w = b - at;
  return std::atan2(glm::length(glm::cross(u, w)), glm::dot(u, w));
}

double min_angle(Vec3 a, Vec3 b, Vec3 c) {
  return std::min({corner_angle(a, b, c), corner_angle(b, c, a), corner_angle(c, a, b)});
}

double orientation(Vec2 a, Vec2 b, Vec2 c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Lawson flips that raise the smaller 3-D angle of each flipped pair; the domain triangulation stays valid
// (flips only inside convex quads), and since each flip raises the sorted angle vector it terminates.
void flip_to_max_min_angle(const Polyline& domain, const std::vector<Vec3>& positions,
                           std::vector<Triangle>& triangles) {
  std::map<std::pair<int, int>, int> triangle_of_edge;  // directed edge → triangle having it
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int i = 0; i < 3; ++i) triangle_of_edge[{triangles[t][i], triangles[t][(i + 1) % 3]}] = static_cast<int>(t);
  constexpr double kMinGain = 1e-6;
  for (bool flipped = true; flipped;) {
    flipped = false;
    for (size_t t1 = 0; t1 < triangles.size(); ++t1) {
      for (int i = 0; i < 3; ++i) {
        int a = triangles[t1][i], b = triangles[t1][(i + 1) % 3], c = triangles[t1][(i + 2) % 3];
        auto across = triangle_of_edge.find({b, a});
        if (across == triangle_of_edge.end()) continue;
        int t2 = across->second;
        const Triangle& other = triangles[t2];
        int d = other[0] + other[1] + other[2] - a - b;
        double scale = glm::dot(domain[a] - domain[b], domain[a] - domain[b]);
        if (orientation(domain[a], domain[d], domain[c]) <= 1e-9 * scale ||
            orientation(domain[d], domain[b], domain[c]) <= 1e-9 * scale)
          continue;
        const auto& p = positions;
        double before = std::min(min_angle(p[a], p[b], p[c]), min_angle(p[b], p[a], p[d]));
        double after = std::min(min_angle(p[a], p[d], p[c]), min_angle(p[d], p[b], p[c]));
        if (after <= before + kMinGain) continue;
        triangle_of_edge.erase({a, b});
        triangle_of_edge.erase({b, a});
        triangles[t1] = {a, d, c};
        triangles[t2] = {d, b, c};
        triangle_of_edge[{a, d}] = static_cast<int>(t1);
        triangle_of_edge[{d, c}] = static_cast<int>(t1);
        triangle_of_edge[{b, c}] = t2;
        triangle_of_edge[{c, d}] = t2;
        flipped = true;
        break;  // triangle t1 changed; its new edges are visited on the next pass
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Marker template, in the domain. Side markers are listed for the +x side (suffix _L) and mirrored.

struct MarkerSpec {
  std::string name;
  Vec2 domain;
};

struct MarkerLayout {
  std::vector<MarkerSpec> midline;  // top to bottom
  std::vector<MarkerSpec> left;     // +x side
  std::vector<TemplateBoundary> boundaries;
};

Vec2 at_angles(double longitude_degrees, double latitude_degrees) {
  return domain_from_angles(radians(longitude_degrees), radians(latitude_degrees));
}

MarkerLayout marker_layout(double lip_gap) {
  // Offsets from the openings in domain units (about 0.2–0.4 cm on the surface). The upper lip contour
  // dips at the centre (Cupid's bow) and the lower one is deepest there, so no three are collinear.
  constexpr double kLidOffset = 0.25;
  constexpr double kUpperLipCentreOffset = 0.22, kUpperLipSideOffset = 0.34;
  constexpr double kLowerLipCentreOffset = 0.23, kLowerLipSideOffset = 0.18;
  constexpr double kLipCornerOffset = 0.28;
  auto lid_marker = [&](double t, bool upper) {
    return beside_curve([&](double s) { return eyelid(s, upper); }, t, upper, kLidOffset);
  };
  auto lip_marker = [&](double t, bool upper, double offset) {
    return beside_curve([&](double s) { return lip(s, upper, lip_gap); }, t, upper, offset);
  };
  Vec2 inner_corner = eyelid(-1.0, true), outer_corner = eyelid(1.0, true);
  Vec2 eye_axis = glm::normalize(outer_corner - inner_corner);
  Vec2 mouth_corner = lip(1.0, true, lip_gap);

  MarkerLayout layout;
  layout.midline = {
      {"forehead_top", at_angles(0.0, 67.5)},
      {"forehead_mid", {0.0, 7.6}},
      {"brow_center", {0.0, 3.3}},
      {"nose_bridge", {0.0, 0.6}},
      {"nose_tip", {0.0, kNoseTipV}},
      {"nose_base", {0.0, kNoseTipV - 1.35}},
      {"lip_upper", lip_marker(0.0, true, kUpperLipCentreOffset)},
      {"lip_lower", lip_marker(0.0, false, kLowerLipCentreOffset)},
      {"chin", {0.0, -7.5}},
      {"chin_bottom", {0.0, -9.2}},
  };
  // The mask ring on the +x side, from the forehead down to the chin.
  const std::vector<MarkerSpec> mask_left = {
      {"mask_forehead", at_angles(20.0, 66.0)},   {"mask_forehead_outer", at_angles(42.0, 60.0)},
      {"mask_temple", at_angles(60.0, 45.0)},     {"mask_temple_low", at_angles(70.0, 27.0)},
      {"mask_ear_front", at_angles(76.0, 5.0)},   {"mask_ear_low", at_angles(74.0, -18.0)},
      {"mask_jaw_angle", at_angles(68.0, -35.0)}, {"mask_jaw", at_angles(52.0, -48.5)},
      {"mask_jaw_front", at_angles(34.0, -53.5)}, {"mask_chin_side", at_angles(16.0, -53.5)},
  };
  const std::vector<MarkerSpec> eye_left = {
      // counter-clockwise from the front, starting at the outer corner
      {"eye_outer", outer_corner + kLidOffset * eye_axis}, {"eyelid_upper_outer", lid_marker(0.45, true)},
      {"eyelid_upper_inner", lid_marker(-0.45, true)},     {"eye_inner", inner_corner - kLidOffset * eye_axis},
      {"eyelid_lower_inner", lid_marker(-0.4, false)},     {"eyelid_lower_outer", lid_marker(0.45, false)},
  };
  const std::vector<MarkerSpec> mouth_left = {
      {"lip_lower", lip_marker(0.55, false, kLowerLipSideOffset)},
      {"lip_corner", mouth_corner + Vec2(kLipCornerOffset, 0.0)},
      {"lip_upper", lip_marker(0.45, true, kUpperLipSideOffset)},
  };
  layout.left = mask_left;
  layout.left.insert(layout.left.end(), eye_left.begin(), eye_left.end());
  layout.left.insert(layout.left.end(), mouth_left.begin(), mouth_left.end());
  const std::vector<MarkerSpec> interior_left = {
      {"brow_inner", {1.4, 3.4}},     {"brow_mid", {3.1, 3.95}},
      {"brow_outer", {4.8, 3.6}},     {"forehead_inner", {1.9, 6.6}},
      {"forehead_outer", {4.9, 6.3}}, {"forehead_high", {3.0, 8.8}},
      {"temple", {7.0, 3.4}},         {"under_eye", {3.3, 0.1}},
      {"cheekbone", {5.2, -0.4}},     {"cheek", {3.9, -2.9}},
      {"cheek_outer", {7.4, -1.6}},   {"cheek_low", {5.0, -5.3}},
      {"nose_side", {1.25, -0.7}},    {"nose_wing", {1.55, kNoseTipV - 0.55}},
      {"nasolabial", {2.4, -4.3}},    {"jaw", {3.9, -6.6}},
      {"chin_side", {2.1, -7.7}},
  };
  layout.left.insert(layout.left.end(), interior_left.begin(), interior_left.end());

  auto side = [](const std::vector<MarkerSpec>& specs, const char* suffix, bool reverse) {
    std::vector<std::string> names;
    for (const MarkerSpec& spec : specs) names.push_back(spec.name + suffix);
    if (reverse) std::reverse(names.begin(), names.end());
    return names;
  };
  auto concat = [](std::initializer_list<std::vector<std::string>> parts) {
    std::vector<std::string> all;
    for (const auto& part : parts) all.insert(all.end(), part.begin(), part.end());
    return all;
  };
  // Counter-clockwise from the front (x to the right, y up): from the top down the -x side and back up +x.
  layout.boundaries.push_back(
      {"mask", "mask",
       concat({{"forehead_top"}, side(mask_left, "_R", false), {"chin_bottom"}, side(mask_left, "_L", true)})});
  layout.boundaries.push_back({"mouth",
                               "mouth",
                               {"lip_upper", "lip_upper_R", "lip_corner_R", "lip_lower_R", "lip_lower", "lip_lower_L",
                                "lip_corner_L", "lip_upper_L"}});
  layout.boundaries.push_back({"eye_L", "eye", side(eye_left, "_L", false)});
  // Mirroring reverses the turning sense; starting at the inner corner keeps the loops alike.
  std::vector<std::string> eye_right = side(eye_left, "_R", true);
  std::rotate(eye_right.begin(), eye_right.begin() + 2, eye_right.end());
  layout.boundaries.push_back({"eye_R", "eye", eye_right});
  std::vector<std::string> midline;
  for (const MarkerSpec& spec : layout.midline) midline.push_back(spec.name);
  layout.boundaries.push_back({"midline", "midline", midline});
  return layout;
}

// ---------------------------------------------------------------------------------------------------------
// Meshing the +x half domain: fixed points on the curves and at the markers, free points relaxed so that
// 3-D edges approach the size field (Persson–Strang style bar forces, mapped back through the chart).

struct HalfMesh {
  Polyline domain;  // fixed points first
  int fixed_count = 0;
  std::vector<std::vector<int>> loops;  // region boundary (with the midline and the mouth notch), eye
  std::vector<Triangle> triangles;
};

class HalfMesher {
 public:
  HalfMesher(const HeadOptions& options, const MarkerLayout& layout)
      : lip_gap_(options.lip_gap_cm), size_(options.spacing_cm, openings(options.lip_gap_cm)) {
    build_fixed_points(layout);
    seed_free_points();
    relax();
    mesh_.triangles = triangulate(mesh_.domain, mesh_.loops);
    std::vector<Vec3> positions;
    for (Vec2 p : mesh_.domain) positions.push_back(head_point(p));
    flip_to_max_min_angle(mesh_.domain, positions, mesh_.triangles);
  }

  const HalfMesh& mesh() const { return mesh_; }

 private:
  static constexpr int kRelaxIterations = 45;
  static constexpr double kBarScale = 1.2;  // rest lengths above the mean keep every bar pushing
  static constexpr double kTimeStep = 0.2;

  // Both eyes and the whole mouth, so that the field is symmetric across the midline.
  std::vector<Polyline> openings(double lip_gap) const {
    std::vector<Polyline> curves;
    for (bool upper : {true, false}) {
      curves.push_back(dense_curve([&](double t) { return eyelid(t, upper); }, -1.0, 1.0, 24));
      Polyline mirrored = curves.back();
      for (Vec2& p : mirrored) p.x = -p.x;
      curves.push_back(mirrored);
      curves.push_back(dense_curve([&](double t) { return lip(t, upper, lip_gap); }, -1.0, 1.0, 48));
    }
    return curves;
  }

  int add_fixed(Vec2 p) {
    mesh_.domain.push_back(p);
    return static_cast<int>(mesh_.domain.size()) - 1;
  }

  // Appends a resampled piece to a loop; the piece's first point is the loop's current last point.
  void append_piece(std::vector<int>& loop, const Polyline& dense, bool include_end) {
    Polyline points = resample(dense, size_);
    if (loop.empty()) loop.push_back(add_fixed(points.front()));
    for (size_t i = 1; i + 1 < points.size(); ++i) loop.push_back(add_fixed(points[i]));
    if (include_end) loop.push_back(add_fixed(points.back()));
  }

  // Midline from a to b through the given markers (ordered along it): markers become loop points.
  void append_midline(std::vector<int>& loop, Vec2 from, Vec2 to, const std::vector<Vec2>& through, bool include_end) {
    std::vector<Vec2> stops{from};
    stops.insert(stops.end(), through.begin(), through.end());
    stops.push_back(to);
    for (size_t i = 0; i + 1 < stops.size(); ++i)
      append_piece(loop, straight_line(stops[i], stops[i + 1]), include_end || i + 2 < stops.size());
  }

  void build_fixed_points(const MarkerLayout& layout) {
    const Polyline border = half_border();
    const Vec2 top = border.front(), bottom = border.back();
    const Vec2 mouth_upper = lip(0.0, true, lip_gap_), mouth_lower = lip(0.0, false, lip_gap_);
    std::vector<Vec2> above_mouth, below_mouth;  // midline markers, ordered from the top down
    for (const MarkerSpec& marker : layout.midline)
      (marker.domain.y > kMouthCentreV ? above_mouth : below_mouth).push_back(marker.domain);

    std::vector<int> region;
    append_piece(region, border, true);
    append_midline(region, bottom, mouth_lower, {below_mouth.rbegin(), below_mouth.rend()}, true);
    append_piece(region, dense_curve([&](double t) { return lip(t, false, lip_gap_); }, 0.0, 1.0, 400), true);
    append_piece(region, dense_curve([&](double t) { return lip(t, true, lip_gap_); }, 1.0, 0.0, 400), true);
    append_midline(region, mouth_upper, top, {above_mouth.rbegin(), above_mouth.rend()}, false);
    mesh_.loops.push_back(region);

    std::vector<int> eye;
    append_piece(eye, dense_curve([](double t) { return eyelid(t, true); }, -1.0, 1.0, 400), true);
    append_piece(eye, dense_curve([](double t) { return eyelid(t, false); }, 1.0, -1.0, 400), false);
    mesh_.loops.push_back(eye);

    for (const MarkerSpec& marker : layout.left) add_fixed(marker.domain);
    mesh_.fixed_count = static_cast<int>(mesh_.domain.size());
    for (const auto& loop : mesh_.loops) {
      Polyline polygon;
      for (int index : loop) polygon.push_back(mesh_.domain[index]);
      polygons_.push_back(polygon);
    }
  }

  // Away from the constraints by a fraction of the local size, inside the region, outside the eye.
  bool admissible(Vec2 p, double clearance) const {
    PolygonProbe region = probe_polygon(polygons_[0], p, clearance);
    if (!region.inside || !region.clear) return false;
    PolygonProbe eye = probe_polygon(polygons_[1], p, clearance);
    return !eye.inside && eye.clear;
  }

  // Ordered dithering of a fine hexagonal grid: the kept density follows the size field on the surface,
  // deterministically. Relaxation then evens the spacing out.
  void seed_free_points() {
    static constexpr int kBayer[8][8] = {{0, 32, 8, 40, 2, 34, 10, 42},  {48, 16, 56, 24, 50, 18, 58, 26},
                                         {12, 44, 4, 36, 14, 46, 6, 38}, {60, 28, 52, 20, 62, 30, 54, 22},
                                         {3, 35, 11, 43, 1, 33, 9, 41},  {51, 19, 59, 27, 49, 17, 57, 25},
                                         {15, 47, 7, 39, 13, 45, 5, 37}, {63, 31, 55, 23, 61, 29, 53, 21}};
    Vec2 low(INFINITY), high(-INFINITY);
    for (Vec2 p : polygons_[0]) {
      low = glm::min(low, p);
      high = glm::max(high, p);
    }
    const double grid = 0.6 * size_.finest();
    const double row_height = grid * std::sqrt(3.0) / 2.0;
    std::vector<Vec3> fixed_positions;
    for (Vec2 p : mesh_.domain) fixed_positions.push_back(head_point(p));
    for (int row = 0; low.y + row * row_height <= high.y; ++row) {
      for (int column = 0;; ++column) {
        Vec2 p(low.x + (row % 2 ? 0.5 * grid : 0.0) + column * grid, low.y + row * row_height);
        if (p.x > high.x) break;
        double size = size_(p);
        if (!admissible(p, 0.5 * size)) continue;
        Chart chart = chart_at(p);
        double area_scale = glm::length(glm::cross(chart.d_du, chart.d_dv));
        double keep = (grid / size) * (grid / size) * area_scale;
        if (keep <= (kBayer[row % 8][column % 8] + 0.5) / 64.0) continue;
        bool crowded = std::any_of(fixed_positions.begin(), fixed_positions.end(),
                                   [&](const Vec3& q) { return glm::length(q - chart.position) < 0.65 * size; });
        if (!crowded) mesh_.domain.push_back(p);
      }
    }
  }

  void relax() {
    Polyline& domain = mesh_.domain;
    std::vector<Vec3> positions;
    std::vector<double> sizes;
    for (Vec2 p : domain) {
      positions.push_back(head_point(p));
      sizes.push_back(size_(p));
    }
    for (int iteration = 0; iteration < kRelaxIterations; ++iteration) {
      std::vector<std::pair<int, int>> edges = unique_edges(triangulate(domain, mesh_.loops));
      double sum_length2 = 0.0, sum_size2 = 0.0;
      for (auto [a, b] : edges) {
        double size = 0.5 * (sizes[a] + sizes[b]);
        sum_length2 += glm::dot(positions[a] - positions[b], positions[a] - positions[b]);
        sum_size2 += size * size;
      }
      const double rest_scale = kBarScale * std::sqrt(sum_length2 / sum_size2);
      std::vector<Vec3> forces(domain.size(), Vec3(0.0));
      for (auto [a, b] : edges) {
        Vec3 bar = positions[a] - positions[b];
        double length = glm::length(bar);
        double rest = rest_scale * 0.5 * (sizes[a] + sizes[b]);
        if (length >= rest) continue;
        Vec3 push = (rest - length) / length * bar;
        forces[a] += push;
        forces[b] -= push;
      }
      for (size_t i = mesh_.fixed_count; i < domain.size(); ++i) {
        Vec3 step = kTimeStep * forces[i];
        double step_length = glm::length(step);
        if (step_length > 0.3 * sizes[i]) step *= 0.3 * sizes[i] / step_length;
        Chart chart = chart_at(domain[i]);
        double guu = glm::dot(chart.d_du, chart.d_du), guv = glm::dot(chart.d_du, chart.d_dv);
        double gvv = glm::dot(chart.d_dv, chart.d_dv);
        double su = glm::dot(chart.d_du, step), sv = glm::dot(chart.d_dv, step);
        double det = guu * gvv - guv * guv;
        Vec2 moved = domain[i] + Vec2(gvv * su - guv * sv, guu * sv - guv * su) / det;
        double size = size_(moved);
        if (!admissible(moved, 0.3 * size)) continue;
        domain[i] = moved;
        positions[i] = head_point(moved);
        sizes[i] = size;
      }
    }
  }

  double lip_gap_;
  SizeField size_;
  HalfMesh mesh_;
  std::vector<Polyline> polygons_;  // the loops as domain polygons
};

// ---------------------------------------------------------------------------------------------------------
// Mirroring the half into the whole shell, in a canonical order: vertices by decreasing V, then increasing U;
// triangles starting at their smallest vertex, sorted.

Mesh mirror_to_full(const HalfMesh& half, std::vector<Vec2>& full_domain) {
  std::vector<int> left(half.domain.size()), right(half.domain.size());
  full_domain.clear();
  for (size_t i = 0; i < half.domain.size(); ++i) {
    left[i] = static_cast<int>(full_domain.size());
    full_domain.push_back(half.domain[i]);
    right[i] = left[i];
    if (half.domain[i].x != 0.0) {
      right[i] = static_cast<int>(full_domain.size());
      full_domain.push_back({-half.domain[i].x, half.domain[i].y});
    }
  }
  std::vector<int> order(full_domain.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (full_domain[a].y != full_domain[b].y) return full_domain[a].y > full_domain[b].y;
    return full_domain[a].x < full_domain[b].x;
  });
  std::vector<int> rank(order.size());
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  Polyline sorted_domain;
  for (int index : order) sorted_domain.push_back(full_domain[index]);
  full_domain = sorted_domain;

  Mesh mesh;
  for (Vec2 p : full_domain) mesh.positions.push_back(head_point(p));
  auto add = [&](int a, int b, int c) {
    Triangle t{rank[a], rank[b], rank[c]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    mesh.triangles.push_back(t);
  };
  for (const Triangle& t : half.triangles) {
    add(left[t[0]], left[t[1]], left[t[2]]);
    add(right[t[0]], right[t[2]], right[t[1]]);  // mirroring reverses the orientation
  }
  std::sort(mesh.triangles.begin(), mesh.triangles.end());
  return mesh;
}

// The mouth's hole closed as lips that touch: a contact line of new vertices (appended) halfway
// between the upper and the lower lip's border, from corner to corner, and each border joined to it
// by a strip of triangles facing the way the lips do. The texture coordinates of a new vertex are
// halfway between the borders' too.
void close_mouth(Mesh& mesh, const glm::dvec3& mouth_centre) {
  std::vector<std::vector<int>> loops = boundary_loops(mesh);
  auto centre_of = [&](const std::vector<int>& loop) {
    glm::dvec3 sum(0.0);
    for (int v : loop) sum += mesh.positions[v];
    return sum / static_cast<double>(loop.size());
  };
  const std::vector<int>& hole = *std::min_element(loops.begin(), loops.end(), [&](const auto& a, const auto& b) {
    return glm::length(centre_of(a) - mouth_centre) < glm::length(centre_of(b) - mouth_centre);
  });
  std::vector<Vec2> uv_of(mesh.positions.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) uv_of[mesh.triangles[t][k]] = mesh.corner_uvs[3 * t + k];
  const std::vector<Vec3> normals = vertex_normals(mesh);

  // The two borders from the left corner (smallest x) to the right one.
  const int n = static_cast<int>(hole.size());
  auto x_of = [&](int k) { return mesh.positions[hole[((k % n) + n) % n]].x; };
  int left = 0, right = 0;
  for (int k = 0; k < n; ++k) {
    if (x_of(k) < x_of(left)) left = k;
    if (x_of(k) > x_of(right)) right = k;
  }
  std::vector<int> one, other;
  for (int k = left;; ++k) {
    one.push_back(hole[k % n]);
    if (k % n == right) break;
  }
  for (int k = left;; --k) {
    other.push_back(hole[((k % n) + n) % n]);
    if (((k % n) + n) % n == right) break;
  }
  // A border's point (and texture coordinates) at x, interpolated along it.
  auto along = [&](const std::vector<int>& border, double x, bool uv) {
    for (size_t k = 0; k + 1 < border.size(); ++k) {
      double x0 = mesh.positions[border[k]].x, x1 = mesh.positions[border[k + 1]].x;
      if (x < std::min(x0, x1) || x > std::max(x0, x1) || x0 == x1) continue;
      double t = (x - x0) / (x1 - x0);
      if (uv) return Vec3((1.0 - t) * uv_of[border[k]] + t * uv_of[border[k + 1]], 0.0);
      return (1.0 - t) * mesh.positions[border[k]] + t * mesh.positions[border[k + 1]];
    }
    return uv ? Vec3(uv_of[border.back()], 0.0) : mesh.positions[border.back()];
  };
  // The contact line: as many points as the longer border has inside, evenly in x.
  std::vector<int> line{one.front()};
  const size_t inner = std::max(one.size(), other.size()) - 2;
  const double x0 = mesh.positions[one.front()].x, x1 = mesh.positions[one.back()].x;
  std::vector<Vec2> new_uvs;
  for (size_t k = 1; k <= inner; ++k) {
    double x = x0 + (x1 - x0) * static_cast<double>(k) / static_cast<double>(inner + 1);
    line.push_back(static_cast<int>(mesh.positions.size()));
    mesh.positions.push_back(0.5 * (along(one, x, false) + along(other, x, false)));
    uv_of.push_back(Vec2(0.5 * (along(one, x, true) + along(other, x, true))));
  }
  line.push_back(one.back());

  // A strip between a border and the line, each triangle turned to face as the lips around it.
  auto add = [&](int a, int b, int c, const Vec3& facing) {
    if (a == b || b == c || a == c) return;
    Vec3 normal = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
    if (glm::dot(normal, facing) < 0.0) std::swap(b, c);
    mesh.triangles.push_back({a, b, c});
    for (int v : {a, b, c}) mesh.corner_uvs.push_back(uv_of[v]);
    mesh.triangle_polygon.push_back(mesh.polygon_count++);
  };
  auto strip = [&](const std::vector<int>& border) {
    size_t i = 0, j = 0;
    while (i + 1 < border.size() || j + 1 < line.size()) {
      Vec3 facing = normals[border[std::min(i, border.size() - 1)]];
      bool advance_border = j + 1 == line.size() ||
                            (i + 1 < border.size() && mesh.positions[border[i + 1]].x <= mesh.positions[line[j + 1]].x);
      if (advance_border) {
        add(border[i], border[i + 1], line[j], facing);
        ++i;
      } else {
        add(border[i], line[j + 1], line[j], facing);
        ++j;
      }
    }
  };
  strip(one);
  strip(other);
}

// The mouth interior behind the lips (HeadOptions::mouth_interior): a socket, rings shrinking into the head
// from a copy of the lips' border to a cap, facing its inside; a lower dental arch, a band of rectangular
// section behind the lower lip and one behind the upper, facing out. Texture coordinates inside the mouth's hole in
// texture space (the rim's are the border's), so that no face texel is covered twice.
void add_mouth_interior(Mesh& mesh, const glm::dvec3& mouth_centre, std::array<int, 2>& socket,
                        std::array<int, 2>& upper_teeth, std::array<int, 2>& lower_teeth) {
  std::vector<std::vector<int>> loops = boundary_loops(mesh);
  auto centre_of = [&](const std::vector<int>& loop) {
    glm::dvec3 sum(0.0);
    for (int v : loop) sum += mesh.positions[v];
    return sum / static_cast<double>(loop.size());
  };
  const std::vector<int> hole = *std::min_element(loops.begin(), loops.end(), [&](const auto& a, const auto& b) {
    return glm::length(centre_of(a) - mouth_centre) < glm::length(centre_of(b) - mouth_centre);
  });
  std::vector<Vec2> uv_of(mesh.positions.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) uv_of[mesh.triangles[t][k]] = mesh.corner_uvs[3 * t + k];
  const Vec3 c = centre_of(hole);
  Vec2 uv_centre(0.0);
  double half_width = 0.0;
  for (int v : hole) {
    uv_centre += uv_of[v] / static_cast<double>(hole.size());
    half_width = std::max(half_width, std::abs(mesh.positions[v].x - c.x));
  }
  auto add_vertex = [&](const Vec3& p, const Vec2& uv) {
    mesh.positions.push_back(p);
    uv_of.push_back(uv);
    return static_cast<int>(mesh.positions.size()) - 1;
  };
  // `inward`: the triangle faces the point on the axis through `axis` (along z) at its height; otherwise away.
  auto add_triangle = [&](int a, int b, int d, const Vec3& axis, bool inward) {
    Vec3 centre = (mesh.positions[a] + mesh.positions[b] + mesh.positions[d]) / 3.0;
    Vec3 normal = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[d] - mesh.positions[a]);
    Vec3 towards = Vec3(axis.x, axis.y, centre.z) - centre;
    if ((glm::dot(normal, towards) < 0.0) == inward) std::swap(b, d);
    mesh.triangles.push_back({a, b, d});
    for (int v : {a, b, d}) mesh.corner_uvs.push_back(uv_of[v]);
    mesh.triangle_polygon.push_back(mesh.polygon_count++);
  };

  // Each part a material of its own (Mesh::face_groups), as a modeller would name them; materials, not
  // objects, so that importers keep the head one mesh in its vertex order.
  auto name_part = [&](const char* name, int first_polygon) {
    FaceGroup group{FaceGroup::Kind::material, name, {}};
    for (int p = first_polygon; p < mesh.polygon_count; ++p) group.polygons.push_back(p);
    mesh.face_groups.push_back(std::move(group));
  };
  name_part("face", 0);

  // The socket: the rim (its own vertices on the border), six rings, a cap.
  const int socket_polygons = mesh.polygon_count;
  const int n = static_cast<int>(hole.size());
  socket[0] = static_cast<int>(mesh.positions.size());
  std::vector<int> previous;
  for (int v : hole) previous.push_back(add_vertex(mesh.positions[v], uv_of[v]));
  const double widths[] = {0.95, 0.9, 0.85, 0.75, 0.6, 0.4}, heights[] = {0.5, 1.0, 1.3, 1.3, 1.0, 0.6};
  for (int k = 0; k < 6; ++k) {
    const double t = (k + 1) / 6.0, depth = 3.2 * t;
    std::vector<int> ring;
    for (int v : hole) {
      const Vec3 d = mesh.positions[v] - c;
      const double u = std::clamp(d.x / half_width, -1.0, 1.0), side = d.y >= 0.0 ? 1.0 : -1.0;
      Vec3 p(c.x + widths[k] * d.x, c.y + d.y + side * heights[k] * std::sqrt(1.0 - u * u),
             mesh.positions[v].z - depth);
      ring.push_back(add_vertex(p, uv_centre + (1.0 - 0.9 * t) * (uv_of[v] - uv_centre)));
    }
    for (int i = 0; i < n; ++i) {
      int j = (i + 1) % n;
      add_triangle(previous[i], previous[j], ring[j], c, true);
      add_triangle(previous[i], ring[j], ring[i], c, true);
    }
    previous = ring;
  }
  const int cap = add_vertex(c + Vec3(0.0, 0.0, -3.6), uv_centre);
  for (int i = 0; i < n; ++i) add_triangle(previous[i], previous[(i + 1) % n], cap, c, true);
  socket[1] = cap;
  name_part("mouth_socket", socket_polygons);

  // A dental arch: stations along a horseshoe behind the lips between heights `top` and `bottom`, four
  // corners each, its faces turned out from the arch's centre line. Returns its vertex range.
  auto add_outward = [&](int a, int b, int d, const Vec3& middle) {
    Vec3 normal = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[d] - mesh.positions[a]);
    Vec3 centre = (mesh.positions[a] + mesh.positions[b] + mesh.positions[d]) / 3.0;
    if (glm::dot(normal, centre - middle) < 0.0) std::swap(b, d);
    mesh.triangles.push_back({a, b, d});
    for (int v : {a, b, d}) mesh.corner_uvs.push_back(uv_of[v]);
    mesh.triangle_polygon.push_back(mesh.polygon_count++);
  };
  auto middle_of = [&](const std::array<int, 4>& station) {
    Vec3 sum(0.0);
    for (int v : station) sum += mesh.positions[v];
    return sum / 4.0;
  };
  auto add_arch = [&](double top, double bottom) {
    const std::array<int, 2> range{static_cast<int>(mesh.positions.size()), 0};
    const Vec3 arch_centre(c.x, c.y, c.z - 2.2);
    const double radius = 1.8, reach = 70.0 * std::numbers::pi / 180.0;
    const int stations = 17;
    std::vector<std::array<int, 4>> corners;
    for (int s = 0; s < stations; ++s) {
      const double phi = -reach + 2.0 * reach * s / (stations - 1);
      const Vec2 out(std::sin(phi), std::cos(phi));
      std::array<int, 4> station{};
      const double radii[] = {radius, radius - 0.35, radius - 0.35, radius}, ys[] = {top, top, bottom, bottom};
      for (int k = 0; k < 4; ++k)
        station[k] = add_vertex(Vec3(arch_centre.x + radii[k] * out.x, ys[k], arch_centre.z + radii[k] * out.y),
                                uv_centre + 0.002 * Vec2(s / double(stations - 1) - 0.5, k / 3.0 - 0.5));
      corners.push_back(station);
    }
    for (int s = 0; s + 1 < stations; ++s) {
      const Vec3 middle = 0.5 * (middle_of(corners[s]) + middle_of(corners[s + 1]));
      for (int k = 0; k < 4; ++k) {
        int l = (k + 1) % 4;
        add_outward(corners[s][k], corners[s][l], corners[s + 1][l], middle);
        add_outward(corners[s][k], corners[s + 1][l], corners[s + 1][k], middle);
      }
    }
    for (int end : {0, stations - 1}) {  // the ends, facing along the arch
      const auto& station = corners[end];
      const Vec3 inside = middle_of(corners[end == 0 ? 1 : stations - 2]);
      add_outward(station[0], station[1], station[2], inside);
      add_outward(station[0], station[2], station[3], inside);
    }
    return std::array<int, 2>{range[0], static_cast<int>(mesh.positions.size()) - 1};
  };
  const int upper_polygons = mesh.polygon_count;
  upper_teeth = add_arch(c.y + 0.95, c.y + 0.25);
  name_part("upper_teeth", upper_polygons);
  const int lower_polygons = mesh.polygon_count;
  lower_teeth = add_arch(c.y - 0.35, c.y - 1.05);
  name_part("lower_teeth", lower_polygons);
}

}  // namespace

ProceduralHead make_procedural_head(const HeadOptions& options) {
  if (!(options.spacing_cm >= 0.15 && options.spacing_cm <= 1.2))
    throw std::invalid_argument("procedural head: spacing_cm must lie in [0.15, 1.2]");
  if (!(options.lip_gap_cm > 0.0 && options.lip_gap_cm <= 0.6))
    throw std::invalid_argument("procedural head: lip_gap_cm must lie in (0, 0.6]");

  const MarkerLayout layout = marker_layout(options.lip_gap_cm);
  const HalfMesher mesher(options, layout);
  Polyline domain;
  ProceduralHead head;
  head.mesh = mirror_to_full(mesher.mesh(), domain);

  // Texture coordinates: the domain scaled uniformly into the unit square and centred.
  Vec2 low(INFINITY), high(-INFINITY);
  for (Vec2 p : domain) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  double extent = std::max(high.x - low.x, high.y - low.y);
  Vec2 margin = 0.5 * (Vec2(extent) - (high - low));  // zero along the longer side, so it maps onto [0, 1]
  for (const Triangle& t : head.mesh.triangles)
    for (int v : t) head.mesh.corner_uvs.push_back((domain[v] - low + margin) / extent);
  for (size_t t = 0; t < head.mesh.triangles.size(); ++t) head.mesh.triangle_polygon.push_back(static_cast<int>(t));
  head.mesh.polygon_count = static_cast<int>(head.mesh.triangles.size());

  for (const MarkerSpec& marker : layout.midline) head.markers.push_back({marker.name, head_point(marker.domain)});
  for (const MarkerSpec& marker : layout.left) {
    head.markers.push_back({marker.name + "_L", head_point(marker.domain)});
    head.markers.push_back({marker.name + "_R", head_point({-marker.domain.x, marker.domain.y})});
  }
  head.boundaries = layout.boundaries;
  if (options.closed_mouth && options.mouth_interior)
    throw std::invalid_argument("procedural head: a closed mouth has no interior");
  if (options.closed_mouth) close_mouth(head.mesh, head_point({0.0, kMouthCentreV}));
  head.face_vertices = static_cast<int>(head.mesh.positions.size());
  if (options.mouth_interior)
    add_mouth_interior(head.mesh, head_point({0.0, kMouthCentreV}), head.socket, head.upper_teeth, head.lower_teeth);
  return head;
}

}  // namespace facewarp
