// How the mesh's pieces follow real expressions: a scene whose mesh has ground-truth expression meshes of
// the same topology (the ICT FaceKit), driven by marker positions taken from each expression, played once
// with the scene's pieces (geometry/piece_motions.h) and once without them (every piece outside the region
// rigid with the head). Per piece and expression, mean and maximum vertex error; pictures of the first
// expression named (jawOpen) from the front and of the mouth's interior from below, coloured by error.
// Writes a Markdown report.
//
//   facewarp_piece_accuracy SCENE EXPRESSION_DIR OUT_DIR [EXPRESSION ...]
#include <algorithm>
#include <map>

#include <fmt/format.h>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "app/scene_pieces.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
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
  struct Case {
    std::string name;
    Mesh target;
  };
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
                               {bare, neutral, pipeline->topology, *pipeline->surface, pipeline->binding->binding});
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
  report += "\n";
  auto written = write_file_atomically(out / "pieces.md", report);
  if (!written) {
    fmt::print(stderr, "error: {}\n", written.error().message);
    return 1;
  }
  fmt::print("{}", report);
  return 0;
}
