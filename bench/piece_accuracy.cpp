// How the mesh's pieces follow real expressions: a scene whose mesh has ground-truth expression meshes of
// the same topology (the ICT FaceKit), driven by marker positions taken from each expression, played once
// with the scene's pieces (geometry/piece_motions.h) and once without them (every piece outside the region
// rigid with the head). Per piece and expression, mean and maximum vertex error; pictures of the first
// expression named (jawOpen) from the front and of the mouth's interior from below, coloured by error.
// Then, for each rigid piece, how far its markers' motion is from the piece's own (the ground truth's
// best rigid motion of the piece), relative to the head: the angles they turn, and what the best rotation
// of the markers about the piece's true hinge (taken from the expression that turns it most) would give.
// Writes a Markdown report.
//
//   facewarp_piece_accuracy SCENE EXPRESSION_DIR OUT_DIR [EXPRESSION ...]
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <fmt/format.h>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "app/scene_pieces.h"
#include "geometry/file_io.h"
#include "geometry/head_stabilisation.h"
#include "geometry/mesh_io.h"
#include "geometry/rigid_transform.h"
#include "geometry/trc.h"

using namespace facewarp;

namespace {

struct Statistics {
  double mean = 0.0, max = 0.0;
};

std::vector<std::array<int, 3>> error_colours(const std::vector<double>& errors, const std::vector<char>& shown,
                                              double full_scale) {
  std::vector<std::array<int, 3>> colours(errors.size(), {-1, -1, -1});
  for (size_t v = 0; v < errors.size(); ++v)
    if (shown[v]) colours[v] = ramp_colour(std::min(1.0, errors[v] / full_scale));
  return colours;
}

struct Case {
  std::string name;
  Mesh target;
};

// The rotation by `radians` about the unit `axis` (Rodrigues).
glm::dmat3 rotation_about(const glm::dvec3& axis, double radians) {
  const glm::dmat3 k(0.0, axis.z, -axis.y, -axis.z, 0.0, axis.x, axis.y, -axis.x, 0.0);  // columns
  return glm::dmat3(1.0) + std::sin(radians) * k + (1.0 - std::cos(radians)) * (k * k);
}

RigidTransform compose(const RigidTransform& after, const RigidTransform& before) {
  return {after.rotation * before.rotation, after.rotation * before.translation + after.translation};
}

RigidTransform inverse(const RigidTransform& t) {
  const glm::dmat3 r = glm::transpose(t.rotation);
  return {r, -(r * t.translation)};
}

struct Hinge {
  glm::dvec3 axis{1.0, 0.0, 0.0}, pivot{0.0};
};

// The axis and a point on it of a rigid motion (the least-squares point for a screw motion).
Hinge hinge_of(const RigidTransform& t) {
  const glm::dmat3& r = t.rotation;
  glm::dvec3 axis(r[1][2] - r[2][1], r[2][0] - r[0][2], r[0][1] - r[1][0]);
  axis = glm::length(axis) > 0.0 ? glm::normalize(axis) : glm::dvec3(1.0, 0.0, 0.0);
  // (I - R) p = t - (t·a) a: I - R is singular along a, so solve it with a·p = 0 added (normal equations).
  const glm::dmat3 m = glm::dmat3(1.0) - r;
  const glm::dvec3 rhs = t.translation - glm::dot(t.translation, axis) * axis;
  const glm::dmat3 normal = glm::transpose(m) * m + glm::outerProduct(axis, axis);
  return {axis, glm::inverse(normal) * (glm::transpose(m) * rhs)};
}

// The rotation about the hinge that best carries `from` onto `to` (a fine search over ±60°).
RigidTransform best_hinge_turn(const Hinge& hinge, std::span<const glm::dvec3> from, std::span<const glm::dvec3> to) {
  auto turned = [&](double radians) {
    const glm::dmat3 r = rotation_about(hinge.axis, radians);
    return RigidTransform{r, hinge.pivot - r * hinge.pivot};
  };
  auto cost = [&](double radians) {
    const RigidTransform t = turned(radians);
    double sum = 0.0;
    for (size_t i = 0; i < from.size(); ++i) sum += glm::distance(t.apply(from[i]), to[i]);
    return sum;
  };
  double best = 0.0, lowest = cost(0.0);
  for (double degrees = -60.0; degrees <= 60.0; degrees += 0.05)
    if (double c = cost(degrees * std::numbers::pi / 180.0); c < lowest) {
      lowest = c;
      best = degrees * std::numbers::pi / 180.0;
    }
  return turned(best);
}

double mean_distance(const RigidTransform& t, const Mesh& from, const Mesh& to, const std::vector<int>& vertices) {
  double sum = 0.0;
  for (int v : vertices) sum += glm::distance(t.apply(from.positions[v]), to.positions[v]);
  return sum / static_cast<double>(std::max<size_t>(1, vertices.size()));
}

// For each piece rigid with a motion other than the head's: relative to the head, the angle its markers'
// rigid motion turns and the angle the piece itself turns in the ground truth, the error of the first,
// and of the best rotation of the markers about the piece's true hinge.
std::string rigid_piece_turns(const Scene& scene, std::span<const SurfacePoint> points, const Mesh& neutral,
                              const std::vector<Case>& cases,
                              const std::vector<std::pair<std::string, std::vector<int>>>& groups, double to_mm) {
  auto markers_of = [&](const std::string& motion) {
    std::vector<int> indices;
    for (const MotionSpec& m : scene.motions)
      if (m.name == motion)
        for (const auto& name : m.markers) indices.push_back(scene.marker_index(name));
    return indices;
  };
  const std::vector<int> head = markers_of("head");
  if (head.size() < 3) return {};
  std::string text;
  for (size_t g = 0; g < groups.size(); ++g) {
    const PieceSpec& piece = scene.pieces[g];
    if (piece.kind != PieceMotion::Kind::rigid || piece.motions.size() != 1 || piece.motions[0] == "head") continue;
    const std::vector<int> moving = markers_of(piece.motions[0]);
    const std::vector<int>& vertices = groups[g].second;
    std::vector<glm::dvec3> rest_piece, rest_moving;
    for (int v : vertices) rest_piece.push_back(neutral.positions[v]);
    for (int m : moving) rest_moving.push_back(evaluate(neutral, points[m]));
    struct Turn {
      RigidTransform head, markers, piece;  // markers and piece relative to the head
    };
    std::vector<Turn> turns;
    size_t most = 0;
    for (const Case& item : cases) {
      std::vector<glm::dvec3> at_head, rest_head, at_moving, at_piece;
      for (int m : head) {
        rest_head.push_back(evaluate(neutral, points[m]));
        at_head.push_back(evaluate(item.target, points[m]));
      }
      for (int m : moving) at_moving.push_back(evaluate(item.target, points[m]));
      for (int v : vertices) at_piece.push_back(item.target.positions[v]);
      const RigidTransform h = best_rigid_transform(rest_head, at_head);
      const RigidTransform back = inverse(h);
      turns.push_back({h, compose(back, best_rigid_transform(rest_moving, at_moving)),
                       compose(back, best_rigid_transform(rest_piece, at_piece))});
      if (rotation_degrees(turns.back().piece) > rotation_degrees(turns[most].piece)) most = turns.size() - 1;
    }
    const Hinge hinge = hinge_of(turns[most].piece);
    text += fmt::format(
        "\n## {}: its markers' motion against its own\n\nRelative to the head: the angle the {} markers' rigid "
        "motion turns, the angle the piece turns in the ground truth, and the piece's mean error (mm) moved by "
        "the markers' motion and by the best turn of the markers about the piece's true hinge (its axis and "
        "pivot under {}, where it turns most).\n\n| expression | markers turn | piece turns | markers' "
        "motion | about the hinge: turn | error |\n|---|---|---|---|---|---|\n",
        piece.name, piece.motions[0], cases[most].name);
    for (size_t c = 0; c < cases.size(); ++c) {
      const Turn& t = turns[c];
      std::vector<glm::dvec3> at_moving;
      const RigidTransform back = inverse(t.head);
      for (int m : moving) at_moving.push_back(back.apply(evaluate(cases[c].target, points[m])));
      const RigidTransform about_hinge = best_hinge_turn(hinge, rest_moving, at_moving);
      text += fmt::format("| {} | {:.1f}° | {:.1f}° | {:.2f} | {:.1f}° | {:.2f} |\n", cases[c].name,
                          rotation_degrees(t.markers), rotation_degrees(t.piece),
                          to_mm * mean_distance(compose(t.head, t.markers), neutral, cases[c].target, vertices),
                          rotation_degrees(about_hinge),
                          to_mm * mean_distance(compose(t.head, about_hinge), neutral, cases[c].target, vertices));
    }
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    fmt::print(stderr, "usage: facewarp_piece_accuracy SCENE EXPRESSION_DIR OUT_DIR [EXPRESSION ...]\n");
    return 2;
  }
  const std::filesystem::path out = argv[3];
  std::filesystem::create_directories(out);
  auto pipeline = run_pipeline(argv[1], Stage::binding);
  if (!pipeline) {
    fmt::print(stderr, "error: {}\n", pipeline.error().message);
    return 1;
  }
  const Scene& scene = pipeline->scene;
  if (scene.pieces.empty()) {
    fmt::print(stderr, "error: {} names no pieces\n", argv[1]);
    return 1;
  }
  const Mesh& neutral = pipeline->mesh;
  const double to_mm = *unit_scale(scene.units, "mm");  // the scene's units are checked when it is read
  const auto& points = pipeline->topology.markers.points;

  std::vector<std::string> names;
  for (int k = 4; k < argc; ++k) names.push_back(argv[k]);
  if (names.empty())
    names = {"jawOpen",        "jawLeft",          "mouthClose",     "mouthFunnel",  "mouthPucker", "mouthSmile_L",
             "mouthStretch_L", "mouthLowerDown_L", "mouthRollLower", "mouthFrown_L", "eyeBlink_L",  "browDown_L"};
  std::vector<Case> cases;
  for (const auto& name : names) {
    std::filesystem::path file = std::filesystem::path(argv[2]) / (name + ".obj.gz");
    if (!std::filesystem::exists(file)) file = std::filesystem::path(argv[2]) / (name + ".obj");
    auto mesh = load_mesh(file);
    if (!mesh || mesh->positions.size() != neutral.positions.size()) {
      fmt::print(stderr, "skipping {}: {}\n", file.string(), mesh ? "different vertex count" : mesh.error().message);
      continue;
    }
    cases.push_back({name, std::move(*mesh)});
  }
  if (cases.empty()) return 1;

  // With the scene's pieces, and without them; neither with the scene's example shapes (which hold these
  // expressions: facewarp_example_accuracy judges them, each left out).
  Scene bare = scene;
  bare.pieces.clear();
  DeformerSpec spec = scene.deformer;
  spec.examples = false;
  auto with = make_scene_deformer(*pipeline, spec);
  auto without = make_deformer(scene.deformer,
                               {bare, neutral, pipeline->topology, &*pipeline->surface, &pipeline->binding->binding});
  if (!with || !without) {
    fmt::print(stderr, "error: {}\n", (!with ? with : without).error().message);
    return 1;
  }
  std::vector<std::pair<std::string, std::vector<int>>> groups;
  std::vector<char> interior(neutral.positions.size(), 0);
  for (const PieceSpec& piece : scene.pieces) {
    auto vertices = piece_vertices(piece, neutral);
    if (!vertices) {
      fmt::print(stderr, "error: {}\n", vertices.error().message);
      return 1;
    }
    for (int v : *vertices) interior[v] = 1;
    groups.push_back({piece.name, std::move(*vertices)});
  }

  std::string table = "| expression |", rule = "|---|";
  for (const auto& group : groups) {
    table += fmt::format(" {} before | after |", group.first);
    rule += "---|---|";
  }
  table += "\n" + rule + "\n";
  std::map<std::string, std::vector<Statistics>> before_after;
  for (size_t c = 0; c < cases.size(); ++c) {
    const Case& item = cases[c];
    std::vector<glm::dvec3> markers;
    for (const auto& p : points) markers.push_back(evaluate(item.target, p));
    std::vector<std::vector<double>> errors;
    for (auto* deformer : {without->get(), with->get()}) {
      deformer->deform(markers);
      std::vector<double> e(neutral.positions.size());
      for (size_t v = 0; v < e.size(); ++v)
        e[v] = to_mm * glm::distance(deformer->positions()[v], item.target.positions[v]);
      errors.push_back(std::move(e));
      if (c == 0) {  // pictures of the first expression
        Mesh deformed = neutral;
        deformed.positions = deformer->positions();
        const std::string tag = deformer == with->get() ? "after" : "before";
        std::vector<char> all(neutral.positions.size(), 1);
        MeshView front;
        front.width = 900;
        front.title = fmt::format("{}: {} pieces (error, 0 to 10 mm)", item.name, tag == "after" ? "with" : "without");
        front.legend = {{"0 mm", ramp_colour(0.0)}, {"5 mm", ramp_colour(0.5)}, {">= 10 mm", ramp_colour(1.0)}};
        auto saved = save_mesh_picture(out / fmt::format("{}_front_{}.png", item.name, tag), deformed,
                                       error_colours(errors.back(), all, 10.0), front);
        MeshView below = front;
        below.right = {1, 0, 0};
        below.up = {0, 0, 1};
        below.forward = {0, -1, 0};
        below.title = fmt::format("{}: the mouth's interior from below, {} pieces", item.name,
                                  tag == "after" ? "with" : "without");
        if (saved)
          saved = save_mesh_picture(out / fmt::format("{}_below_{}.png", item.name, tag), deformed,
                                    error_colours(errors.back(), interior, 10.0), below);
        if (!saved) fmt::print(stderr, "warning: {}\n", saved.error().message);
      }
    }
    table += "| " + item.name + " |";
    for (const auto& group : groups) {
      for (int k = 0; k < 2; ++k) {
        Statistics s;
        for (int v : group.second) {
          s.mean += errors[k][v];
          s.max = std::max(s.max, errors[k][v]);
        }
        s.mean /= static_cast<double>(std::max<size_t>(1, group.second.size()));
        table += fmt::format(" {:.2f} / {:.1f} |", s.mean, s.max);
      }
    }
    table += "\n";
  }
  std::string report = fmt::format(
      "# Pieces on {}\n\nMean / max vertex error (mm) per piece, the {} deformer without the scene's pieces "
      "(everything outside the region rigid with the head) and with them.\n\n{}",
      argv[1], to_string(scene.deformer.kind), table);
  for (const auto& line : describe_deformer(**with, *pipeline)) report += "\n    " + line;
  report += "\n" + rigid_piece_turns(scene, points, neutral, cases, groups, to_mm);
  auto written = write_file_atomically(out / "pieces.md", report);
  if (!written) {
    fmt::print(stderr, "error: {}\n", written.error().message);
    return 1;
  }
  fmt::print("{}", report);
  return 0;
}
