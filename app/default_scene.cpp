#include "app/default_scene.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "geometry/mesh_io.h"

namespace facewarp {
namespace {

// sin² bump over [start, end] seconds, 0 outside.
double bump(double t, double start, double end) {
  if (t <= start || t >= end) return 0.0;
  double s = std::sin(M_PI * (t - start) / (end - start));
  return s * s;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

glm::dvec3 rotate_x(const glm::dvec3& p, const glm::dvec3& centre, double angle) {
  glm::dvec3 d = p - centre;
  return centre +
         glm::dvec3(d.x, std::cos(angle) * d.y - std::sin(angle) * d.z, std::sin(angle) * d.y + std::cos(angle) * d.z);
}

glm::dvec3 rotate_y(const glm::dvec3& p, const glm::dvec3& centre, double angle) {
  glm::dvec3 d = p - centre;
  return centre +
         glm::dvec3(std::cos(angle) * d.x + std::sin(angle) * d.z, d.y, -std::sin(angle) * d.x + std::cos(angle) * d.z);
}

}  // namespace

MarkerTake default_performance(const ProceduralHead& head) {
  std::map<std::string, glm::dvec3> rest;
  for (const auto& marker : head.markers) rest[marker.name] = marker.position;
  auto side = [](const std::string& name) { return name.ends_with("_L") ? 1.0 : name.ends_with("_R") ? -1.0 : 0.0; };
  auto starts = [](const std::string& name, const char* prefix) { return name.rfind(prefix, 0) == 0; };
  const glm::dvec3 hinge(0.0, rest.at("mask_ear_low_L").y, rest.at("mask_ear_low_L").z);
  const double mouth_y = rest.at("lip_corner_L").y;
  const glm::dvec3 head_centre(0.0, 0.0, hinge.z - 2.0);

  MarkerTake take;
  take.rate = 30.0;
  take.units = "cm";
  for (const auto& marker : head.markers) take.names.push_back(marker.name);
  const int frames = 144;
  for (int f = 0; f < frames; ++f) {
    double t = f / take.rate;
    double jaw = bump(t, 0.2, 1.4), smile = bump(t, 1.2, 2.6), brow = bump(t, 2.4, 3.8), blink = bump(t, 3.9, 4.3);
    std::vector<glm::dvec3> positions;
    for (const auto& marker : head.markers) {
      const std::string& name = marker.name;
      glm::dvec3 p = marker.position;
      // Jaw: the lower face turns about the hinge, fully below the mouth, not at all above it.
      double below = name == "lip_lower" || starts(name, "lip_lower_") ? 1.0 : smoothstep((mouth_y - p.y) / 1.5);
      if (starts(name, "lip_corner")) below = 0.5;
      p = rotate_x(p, hinge, 0.22 * jaw * below);
      // Smile: mouth corners up, out and back; the lips and cheeks follow part of the way.
      double pull = starts(name, "lip_corner")                                 ? 1.0
                    : starts(name, "lip_upper_") || starts(name, "lip_lower_") ? 0.5
                    : starts(name, "cheek_") || starts(name, "nasolabial")     ? 0.45
                    : starts(name, "cheek_low") || starts(name, "chin_side")   ? 0.25
                                                                               : 0.0;
      p += smile * pull * glm::dvec3(0.45 * side(name), 0.55, -0.3);
      // Brows: raised, the forehead half as much, the upper lids a little.
      double raise = starts(name, "brow")           ? 1.0
                     : starts(name, "forehead_")    ? 0.45
                     : starts(name, "eyelid_upper") ? 0.15
                                                    : 0.0;
      p.y += 0.7 * brow * raise;
      // Blink: each upper lid marker closes onto its lower partner.
      if (starts(name, "eyelid_upper")) {
        std::string lower = "eyelid_lower" + name.substr(std::string("eyelid_upper").size());
        p += 0.9 * blink * (rest.at(lower) - marker.position);
      }
      // A slow head turn and nod over the whole take.
      p = rotate_y(p, head_centre, 0.05 * std::sin(2.0 * M_PI * t / 4.8));
      p = rotate_x(p, head_centre, 0.03 * std::sin(2.0 * M_PI * t / 2.4));
      positions.push_back(p);
    }
    take.frames.push_back(positions);
  }
  return take;
}

Scene default_scene(const ProceduralHead& head, bool mirrored) {
  Scene scene;
  scene.units = "cm";
  scene.mesh = "default_head.obj";
  for (const auto& marker : head.markers) scene.markers.push_back({marker.name, -1, marker.position});
  for (const auto& boundary : head.boundaries) {
    BoundaryKind kind = boundary.kind == "mask"    ? BoundaryKind::mask
                        : boundary.kind == "mouth" ? BoundaryKind::mouth
                        : boundary.kind == "eye"   ? BoundaryKind::eye
                                                   : BoundaryKind::midline;
    scene.boundaries.push_back({boundary.name, kind, boundary.markers});
  }
  scene.mirror = mirrored;
  if (head.socket[0] >= 0) {
    // The face is the region; the mouth interior moves by the pieces: the socket from the lips, its far
    // side between the jaw and the head, the upper teeth with the head, the lower with the jaw. The
    // head's motion: the mask's markers above the mouth, which no expression moves; the jaw's: the
    // markers well below the mouth (more than 1.5 cm), off the lips, the cheeks and the chin's sides (the
    // smile pulls those).
    scene.region = {{0, head.face_vertices - 1}};
    double mouth_y = 0.0;
    for (const auto& marker : head.markers)
      if (marker.name == "lip_corner_L") mouth_y = marker.position.y;
    MotionSpec stable{"head", {}}, jaw{"jaw", {}};
    for (const auto& marker : head.markers) {
      const std::string& name = marker.name;
      bool moving_skin = name.starts_with("lip") || name.starts_with("cheek") || name.starts_with("nasolabial") ||
                         name.starts_with("chin_side");
      if (name.starts_with("mask_") && marker.position.y > mouth_y + 1.5) stable.markers.push_back(name);
      if (!moving_skin && marker.position.y < mouth_y - 1.5) jaw.markers.push_back(name);
    }
    scene.motions = {stable, jaw};
    PieceSpec socket, upper, teeth;
    socket.name = "mouth socket";
    socket.groups = {"mouth_socket"};  // the head's materials (geometry/procedural_head.cpp)
    socket.kind = PieceMotion::Kind::deformer;
    socket.motions = {"jaw", "head"};
    upper.name = "upper teeth";
    upper.groups = {"upper_teeth"};
    upper.motions = {"head"};
    teeth.name = "lower teeth";
    teeth.groups = {"lower_teeth"};
    teeth.kind = PieceMotion::Kind::rigid;
    teeth.motions = {"jaw"};
    scene.pieces = {socket, upper, teeth};
  }
  scene.animation = "default_take.trc";
  scene.projection = ProjectionChoice::automatic;
  scene.topology_mode = TopologyMode::conforming;
  return scene;
}

Expected<bool> write_default_scenes(const std::filesystem::path& folder) {
  HeadOptions options;
  options.mouth_interior = true;
  ProceduralHead head = make_procedural_head(options);
  std::error_code ignored;
  std::filesystem::create_directories(folder, ignored);
  if (auto saved = save_obj(folder / "default_head.obj", head.mesh); !saved) return saved;
  if (auto saved = save_trc(folder / "default_take.trc", default_performance(head)); !saved) return saved;
  if (auto saved = save_scene(default_scene(head, false), folder / "default.json"); !saved) return saved;
  return save_scene(default_scene(head, true), folder / "default_mirrored.json");
}

}  // namespace facewarp
