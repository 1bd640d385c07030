// How much example shapes help on expressions they did not hold: a scene whose mesh has expression meshes
// of the same topology (the ICT FaceKit). Each expression in turn is left out, the example shapes built
// from the others (their ridge and gate chosen by leave-one-out among those), and the left-out expression
// rebuilt from its markers: the deformer alone, with the gated examples and with the gate always open.
// Then mixtures of two expressions (the sum of their changes), with every expression an example. Mean and
// maximum vertex error (mm) on the skin (the scene's region) and inside (the scene's pieces), mean
// normal angle on the skin; pictures of the worst mixtures and left-out expressions. Writes Markdown.
//
//   facewarp_example_accuracy SCENE EXPRESSION_DIR OUT_DIR
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "app/scene_examples.h"
#include "app/scene_pieces.h"
#include "geometry/file_io.h"
#include "geometry/mesh_setup.h"
#include "geometry/trc.h"

using namespace facewarp;

namespace {

struct Score {
  double skin = 0.0, skin_max = 0.0, inside = 0.0, all = 0.0, normal = 0.0;  // mm, mm, mm, mm, degrees
};

struct Judge {
  const Mesh& neutral;
  std::vector<int> skin, inside;
  WeldMap weld;
  double to_mm = 10.0;

  Score score(const std::vector<glm::dvec3>& positions, const std::vector<glm::dvec3>& normals, const Mesh& target,
              std::vector<double>* errors = nullptr) const {
    Score s;
    const std::vector<glm::dvec3> target_normals = vertex_normals(target, weld);
    if (errors) errors->assign(positions.size(), 0.0);
    for (int v : skin) {
      const double e = to_mm * glm::distance(positions[v], target.positions[v]);
      s.skin += e;
      s.skin_max = std::max(s.skin_max, e);
      s.normal += glm::degrees(std::acos(std::clamp(glm::dot(normals[v], target_normals[v]), -1.0, 1.0)));
      if (errors) (*errors)[v] = e;
    }
    for (int v : inside) {
      const double e = to_mm * glm::distance(positions[v], target.positions[v]);
      s.inside += e;
      if (errors) (*errors)[v] = e;
    }
    for (size_t v = 0; v < positions.size(); ++v) s.all += to_mm * glm::distance(positions[v], target.positions[v]);
    s.all /= static_cast<double>(std::max<size_t>(1, positions.size()));
    s.skin /= static_cast<double>(std::max<size_t>(1, skin.size()));
    s.normal /= static_cast<double>(std::max<size_t>(1, skin.size()));
    s.inside /= static_cast<double>(std::max<size_t>(1, inside.size()));
    return s;
  }
};

ExampleMeshes without(const ExampleMeshes& all, size_t left_out) {
  ExampleMeshes some;
  for (size_t j = 0; j < all.names.size(); ++j)
    if (j != left_out) {
      some.names.push_back(all.names[j]);
      some.files.push_back(all.files[j]);
      some.positions.push_back(all.positions[j]);
    }
  return some;
}

void picture(const std::filesystem::path& file, const Mesh& neutral, const std::vector<glm::dvec3>& positions,
             const std::vector<double>& errors, const std::string& title) {
  Mesh deformed = neutral;
  deformed.positions = positions;
  std::vector<std::array<int, 3>> colours(errors.size());
  for (size_t v = 0; v < errors.size(); ++v) colours[v] = ramp_colour(std::min(1.0, errors[v] / 3.0));
  MeshView view;
  view.width = 700;
  view.title = title;
  view.legend = {{"0 mm", ramp_colour(0.0)}, {"1.5 mm", ramp_colour(0.5)}, {">= 3 mm", ramp_colour(1.0)}};
  if (auto saved = save_mesh_picture(file, deformed, colours, view); !saved)
    fmt::print(stderr, "warning: {}\n", saved.error().message);
}

std::string cell(const Score& s) {
  return fmt::format("{:.3f} / {:.2f} | {:.3f} | {:.3f} | {:.2f}", s.skin, s.skin_max, s.inside, s.all, s.normal);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    fmt::print(stderr, "usage: facewarp_example_accuracy SCENE EXPRESSION_DIR OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path out = argv[3];
  std::filesystem::create_directories(out);
  auto pipeline = run_pipeline(argv[1], Stage::binding);
  if (!pipeline) {
    fmt::print(stderr, "error: {}\n", pipeline.error().message);
    return 1;
  }
  Scene scene = pipeline->scene;
  scene.examples.meshes = {std::filesystem::absolute(argv[2]).string()};
  auto all = load_example_meshes(scene, pipeline->mesh, [](int done, int of) {
    fmt::print(stderr, "\rreading expressions {}/{}", done, of);
    if (done == of) fmt::print(stderr, "\n");
  });
  if (!all) {
    fmt::print(stderr, "error: {}\n", all.error().message);
    return 1;
  }
  const Mesh& neutral = pipeline->mesh;
  Judge judge{neutral,
              {},
              {},
              weld_uv_seams(neutral),
              *unit_scale(scene.units, "mm")};  // the scene's units are checked when it is read
  const std::vector<bool> region = region_mask(scene, neutral.positions.size());
  std::vector<char> in_piece(neutral.positions.size(), 0);
  for (const PieceSpec& piece : scene.pieces)
    if (auto vertices = piece_vertices(piece, neutral))
      for (int v : *vertices) in_piece[v] = 1;
  for (size_t v = 0; v < neutral.positions.size(); ++v) {
    if (in_piece[v])
      judge.inside.push_back(static_cast<int>(v));
    else if (region[v])
      judge.skin.push_back(static_cast<int>(v));
  }
  DeformerSpec spec = scene.deformer;
  spec.examples = false;
  auto alone = make_scene_deformer(*pipeline, spec);
  if (!alone) {
    fmt::print(stderr, "error: {}\n", alone.error().message);
    return 1;
  }
  const auto& points = pipeline->topology.markers.points;
  auto markers_of = [&](const Mesh& shape) {
    std::vector<glm::dvec3> markers;
    for (const auto& p : points) markers.push_back(evaluate(shape, p));
    return markers;
  };
  Scene open_gate = scene;
  open_gate.examples.gate = std::array<double, 2>{0.0, 0.0};
  // The three results for one target from example shapes `gated` and `open`.
  struct Three {
    Score alone, gated, open;
    double explained = 0.0, gate = 0.0, inside_gate = 0.0;
    std::vector<glm::dvec3> positions[2];
    std::vector<double> errors[2];
  };
  auto judge_three = [&](const Mesh& target, const ExampleShapes& gated, const ExampleShapes& open) {
    Three t;
    const auto markers = markers_of(target);
    (*alone)->deform(markers);
    t.positions[0] = (*alone)->positions();
    t.alone = judge.score((*alone)->positions(), (*alone)->normals(), target, &t.errors[0]);
    for (const ExampleShapes* shapes : {&gated, &open}) {
      std::vector<glm::dvec3> positions = (*alone)->positions(), normals = (*alone)->normals();
      ExampleFrame frame;
      shapes->coefficients(markers, frame);
      shapes->apply(frame, positions, normals, nullptr);
      if (shapes == &gated) {
        t.gated = judge.score(positions, normals, target, &t.errors[1]);
        t.positions[1] = positions;
        t.explained = frame.explained;
        t.gate = frame.gate;
        t.inside_gate = frame.inside_gate;
      } else {
        t.open = judge.score(positions, normals, target);
      }
    }
    return t;
  };
  // The pieces that move with the jaw (those whose motion names it): per pose that moves the jaw, each
  // one's mean error alone and with the examples.
  struct JawPiece {
    std::string name;
    std::vector<int> vertices;
  };
  std::vector<JawPiece> jaw_pieces;
  for (const PieceSpec& piece : scene.pieces)
    if (std::find(piece.motions.begin(), piece.motions.end(), "jaw") != piece.motions.end()) {
      JawPiece p{piece.name, {}};
      if (auto vertices = piece_vertices(piece, neutral)) p.vertices = std::move(*vertices);
      jaw_pieces.push_back(std::move(p));
    }
  const std::vector<std::string> jaw_poses = {"jawOpen", "jawLeft", "mouthClose"};
  auto moves_jaw = [&](const std::string& name) {
    return std::find(jaw_poses.begin(), jaw_poses.end(), name) != jaw_poses.end();
  };
  std::string piece_table = "| pose |";
  for (const JawPiece& p : jaw_pieces) piece_table += fmt::format(" {}: alone | gated |", p.name);
  piece_table += "\n|---|";
  for (size_t k = 0; k < jaw_pieces.size(); ++k) piece_table += "---|---|";
  piece_table += "\n";
  auto piece_row = [&](const std::string& pose, const Three& t, const Mesh& shape) {
    std::string row = "| " + pose + " |";
    for (const JawPiece& p : jaw_pieces) {
      double e[2] = {0.0, 0.0};
      for (int k = 0; k < 2; ++k)
        for (int v : p.vertices) e[k] += judge.to_mm * glm::distance(t.positions[k][v], shape.positions[v]);
      const double count = static_cast<double>(std::max<size_t>(1, p.vertices.size()));
      row += fmt::format(" {:.2f} | {:.2f} |", e[0] / count, e[1] / count);
    }
    piece_table += row + "\n";
  };
  Mesh target = neutral;
  const std::string header =
      "| expression | alone: skin mean / max | inside | normal ° | gated: skin mean / max | inside | normal ° | "
      "gate, inside (explained) | gate open: skin mean / max | inside | normal ° "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|\n";

  // Leave one example out.
  std::string left_out_table = header;
  double sum[3] = {0, 0, 0};
  // The worst left-out expression gated, against the deformer alone: on the skin, inside, over all vertices.
  std::array<double, 3> worst_ratio = {0.0, 0.0, 0.0};
  std::array<std::string, 3> worst_name;
  const auto start = std::chrono::steady_clock::now();
  for (size_t j = 0; j < all->names.size(); ++j) {
    fmt::print(stderr, "\rleaving out {}/{}", j + 1, all->names.size());
    const ExampleMeshes others = without(*all, j);
    auto gated = make_scene_example_shapes(scene, neutral, others, points, **alone);
    auto open = make_scene_example_shapes(open_gate, neutral, others, points, **alone);
    if (!gated || !open) {
      fmt::print(stderr, "\nerror: {}\n", (!gated ? gated : open).error().message);
      return 1;
    }
    target.positions = all->positions[j];
    Three t = judge_three(target, *gated, *open);
    left_out_table += fmt::format("| {} | {} | {} | {:.2f}, {:.2f} ({:.2f}) | {} |\n", all->names[j], cell(t.alone),
                                  cell(t.gated), t.gate, t.inside_gate, t.explained, cell(t.open));
    sum[0] += t.alone.skin;
    sum[1] += t.gated.skin;
    sum[2] += t.open.skin;
    if (moves_jaw(all->names[j])) piece_row(all->names[j] + " (left out)", t, target);
    const std::array<double, 3> alone_of = {t.alone.skin, t.alone.inside, t.alone.all},
                                gated_of = {t.gated.skin, t.gated.inside, t.gated.all};
    for (int k = 0; k < 3; ++k)
      if (alone_of[k] > 0.0 && gated_of[k] / alone_of[k] > worst_ratio[k]) {
        worst_ratio[k] = gated_of[k] / alone_of[k];
        worst_name[k] = all->names[j];
      }
    if (all->names[j] == "jawOpen" || all->names[j] == "mouthSmile_L") {
      picture(out / fmt::format("left_out_{}_alone.png", all->names[j]), neutral, t.positions[0], t.errors[0],
              fmt::format("{} left out: the deformer alone", all->names[j]));
      picture(out / fmt::format("left_out_{}_examples.png", all->names[j]), neutral, t.positions[1], t.errors[1],
              fmt::format("{} left out: with the other examples (gate {:.2f}, inside {:.2f})", all->names[j], t.gate,
                          t.inside_gate));
    }
  }
  fmt::print(stderr, "\n");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double n = static_cast<double>(all->names.size());

  // Mixtures of two, every expression an example.
  auto gated = make_scene_example_shapes(scene, neutral, *all, points, **alone);
  auto open = make_scene_example_shapes(open_gate, neutral, *all, points, **alone);
  if (!gated || !open) {
    fmt::print(stderr, "error: {}\n", (!gated ? gated : open).error().message);
    return 1;
  }
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"jawOpen", "mouthSmile_L"},      {"browInnerUp_L", "eyeBlink_L"},   {"mouthFunnel", "cheekPuff_L"},
      {"jawLeft", "mouthPucker"},       {"browDown_L", "mouthFrown_L"},    {"eyeSquint_L", "mouthStretch_L"},
      {"cheekRaiser_L", "jawOpen"},     {"noseSneer_L", "mouthUpperUp_L"}, {"mouthClose", "mouthDimple_L"},
      {"browOuterUp_L", "mouthPress_L"}};
  std::string mixed_table = header;
  double mixed_sum[3] = {0, 0, 0};
  int mixed = 0;
  for (const auto& [a, b] : pairs) {
    auto ia = std::find(all->names.begin(), all->names.end(), a),
         ib = std::find(all->names.begin(), all->names.end(), b);
    if (ia == all->names.end() || ib == all->names.end()) continue;
    const auto& pa = all->positions[ia - all->names.begin()];
    const auto& pb = all->positions[ib - all->names.begin()];
    for (size_t v = 0; v < target.positions.size(); ++v) target.positions[v] = pa[v] + pb[v] - neutral.positions[v];
    Three t = judge_three(target, *gated, *open);
    if (moves_jaw(a) || moves_jaw(b)) piece_row(a + " + " + b, t, target);
    mixed_table += fmt::format("| {} + {} | {} | {} | {:.2f}, {:.2f} ({:.2f}) | {} |\n", a, b, cell(t.alone),
                               cell(t.gated), t.gate, t.inside_gate, t.explained, cell(t.open));
    mixed_sum[0] += t.alone.skin;
    mixed_sum[1] += t.gated.skin;
    mixed_sum[2] += t.open.skin;
    ++mixed;
    if (mixed == 1) {
      picture(out / "mixed_alone.png", neutral, t.positions[0], t.errors[0],
              fmt::format("{} + {}: the deformer alone", a, b));
      picture(out / "mixed_examples.png", neutral, t.positions[1], t.errors[1],
              fmt::format("{} + {}: with the examples", a, b));
    }
  }
  // Each example from its own markers, every expression an example: how far the ridge's shrinkage
  // leaves it (the mean over the head of the worst example, and the worst vertex of any).
  double own_mean = 0.0, own_max = 0.0;
  std::string own_mean_name, own_max_name;
  for (size_t j = 0; j < all->names.size(); ++j) {
    const auto& kept = gated->names();  // not those whose markers do not move
    if (std::find(kept.begin(), kept.end(), all->names[j]) == kept.end()) continue;
    target.positions = all->positions[j];
    const Three t = judge_three(target, *gated, *open);
    double largest = 0.0;
    for (size_t v = 0; v < target.positions.size(); ++v)
      largest = std::max(largest, judge.to_mm * glm::distance(t.positions[1][v], target.positions[v]));
    if (t.gated.all > own_mean) {
      own_mean = t.gated.all;
      own_mean_name = all->names[j];
    }
    if (largest > own_max) {
      own_max = largest;
      own_max_name = all->names[j];
    }
  }
  const ExampleShapeReport& r = gated->report();
  std::string report = fmt::format(
      "# Example shapes on {}\n\n{} deformer; {} expressions from {}. Errors in mm (skin: the scene's region "
      "outside its pieces, {} vertices; inside: its pieces, {} vertices; all: every vertex); normal: mean angle on "
      "the skin.\n\n"
      "## Each expression left out (rebuilt from its markers with the other {})\n\n{}\n"
      "Mean skin error: alone {:.3f}, gated {:.3f} ({:+.1f} %), gate open {:.3f} ({:+.1f} %); the worst left-out "
      "expression gated, on the skin: {} ({:+.1f} %), inside: {} ({:+.1f} %), over all vertices: {} ({:+.1f} %). "
      "{:.0f} s for the {} rebuilds.\n\n"
      "## Mixtures of two expressions (every expression an example)\n\n{}\n"
      "Mean skin error: alone {:.3f}, gated {:.3f} ({:+.1f} %), gate open {:.3f} ({:+.1f} %).\n\n"
      "All {} examples: ridge {:g}, gate [{:g}, {:g}] and inside [{:g}, {:g}] by leave-one-out; {} vertices "
      "corrected, {} of them inside; set up in {:.0f} ms. Each example from its own markers: {:.3f} mm mean over "
      "the head at worst ({}), {:.2f} mm at the worst vertex ({}).\n\n"
      "## The pieces that move with the jaw, under the poses that move it (mean mm)\n\n{}",
      argv[1], to_string(spec.kind), all->names.size(), argv[2], judge.skin.size(), judge.inside.size(),
      all->names.size() - 1, left_out_table, sum[0] / n, sum[1] / n, 100.0 * (sum[1] / sum[0] - 1.0), sum[2] / n,
      100.0 * (sum[2] / sum[0] - 1.0), worst_name[0], 100.0 * (worst_ratio[0] - 1.0), worst_name[1],
      100.0 * (worst_ratio[1] - 1.0), worst_name[2], 100.0 * (worst_ratio[2] - 1.0), seconds, all->names.size(),
      mixed_table, mixed_sum[0] / std::max(1, mixed), mixed_sum[1] / std::max(1, mixed),
      100.0 * (mixed_sum[1] / mixed_sum[0] - 1.0), mixed_sum[2] / std::max(1, mixed),
      100.0 * (mixed_sum[2] / mixed_sum[0] - 1.0), all->names.size(), r.ridge, r.gate[0], r.gate[1], r.inside_gate[0],
      r.inside_gate[1], r.vertices, r.inside_vertices, r.setup_ms, own_mean, own_mean_name, own_max, own_max_name,
      piece_table);
  if (auto written = write_file_atomically(out / "examples.md", report); !written) {
    fmt::print(stderr, "error: {}\n", written.error().message);
    return 1;
  }
  fmt::print("{}", report);
  return 0;
}
