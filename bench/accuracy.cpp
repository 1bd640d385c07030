// Accuracy of the deformers on real data: a face with ground-truth expression meshes of the same
// topology (the ICT FaceKit), driven by marker positions taken from each expression. Per expression,
// vertex errors against the expression mesh over the bound region, for BIDS, the flat control
// polyhedron and RBF; the lips on their own; error pictures. Writes a Markdown report.
//
//   facewarp_accuracy SCENE EXPRESSION_DIR OUT_DIR
#include <algorithm>
#include <cstdio>
#include <map>

#include <fmt/format.h>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "geometry/deformer.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/rbf_deformer.h"

using namespace facewarp;

namespace {

struct Statistics {
  double mean = 0, p95 = 0, max = 0;
};

Statistics statistics(std::vector<double> errors) {
  Statistics s;
  if (errors.empty()) return s;
  std::sort(errors.begin(), errors.end());
  for (double e : errors) s.mean += e;
  s.mean /= static_cast<double>(errors.size());
  s.p95 = errors[static_cast<size_t>(0.95 * static_cast<double>(errors.size() - 1))];
  s.max = errors.back();
  return s;
}

struct Case {
  std::string name;
  Mesh target;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    fmt::print(stderr, "usage: facewarp_accuracy SCENE EXPRESSION_DIR OUT_DIR\n");
    return 2;
  }
  std::filesystem::path out = argv[3];
  std::filesystem::create_directories(out);
  auto pipeline = run_pipeline(argv[1], Stage::binding);
  if (!pipeline) {
    fmt::print(stderr, "error: {}\n", pipeline.error().message);
    return 1;
  }
  const Mesh& neutral = pipeline->mesh;
  const double to_mm = pipeline->scene.units == "cm" ? 10.0 : pipeline->scene.units == "m" ? 1000.0 : 1.0;
  const auto& markers = pipeline->topology.markers;

  // Vertices that are scored: those that follow the control surface fully (bound, and beyond an
  // opening's border); not those fading to rigid motion beyond the mask, where no method has markers
  // to follow. The lips: inside the mouth loop in the domain, split
  // by its corner-to-corner chord.
  std::vector<int> scored, upper_lip, lower_lip;
  std::vector<glm::dvec2> mouth;
  glm::dvec2 left(0.0), right(0.0);
  for (const auto& boundary : pipeline->scene.boundaries)
    if (boundary.kind == BoundaryKind::mouth) {
      for (const auto& name : boundary.markers)
        mouth.push_back(pipeline->topology.topology.domain_points[pipeline->scene.marker_index(name)]);
      auto chord = opening_chord(pipeline->scene, pipeline->topology, boundary);
      left = chord[0];
      right = chord[1];
    }
  const auto& binding = pipeline->binding->binding;
  for (size_t v = 0; v < neutral.positions.size(); ++v) {
    if (binding.vertices[v].status == BindStatus::rigid || binding.vertices[v].weight < 1.0) continue;
    scored.push_back(static_cast<int>(v));
    glm::dvec2 d = pipeline->topology.projection.project(neutral.positions[v]);
    if (!mouth.empty() && inside_polygon(mouth, d)) {
      double side = (right.x - left.x) * (d.y - left.y) - (right.y - left.y) * (d.x - left.x);
      (side > 0 ? upper_lip : lower_lip).push_back(static_cast<int>(v));
    }
  }

  // Expressions, and combinations with jawOpen (deltas added to the neutral).
  std::vector<Case> cases;
  std::map<std::string, Mesh> loaded;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(argv[2]))
    if (entry.path().string().ends_with(".obj.gz") || entry.path().extension() == ".obj") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    auto mesh = load_mesh(file);
    if (!mesh || mesh->positions.size() != neutral.positions.size()) {
      fmt::print(stderr, "skipping {}: {}\n", file.string(), mesh ? "different vertex count" : mesh.error().message);
      continue;
    }
    std::string name = file.filename().string();
    name = name.substr(0, name.find('.'));
    loaded[name] = *mesh;
    cases.push_back({name, std::move(*mesh)});
  }
  for (const char* other : {"mouthSmile_L", "mouthStretch_L", "mouthClose", "mouthFunnel"}) {
    if (!loaded.count("jawOpen") || !loaded.count(other)) continue;
    Case combined{fmt::format("jawOpen+{}", other), neutral};
    for (size_t v = 0; v < neutral.positions.size(); ++v)
      combined.target.positions[v] +=
          (loaded["jawOpen"].positions[v] - neutral.positions[v]) + (loaded[other].positions[v] - neutral.positions[v]);
    cases.push_back(std::move(combined));
  }
  fmt::print(stderr, "{} cases, {} scored vertices ({} upper lip, {} lower lip)\n", cases.size(), scored.size(),
             upper_lip.size(), lower_lip.size());

  // The three deformers, each with its own binding where it has one.
  Deformer bids(pipeline->surface->surface, binding, neutral, pipeline->surface->offsets);
  ControlSurface flat_surface(pipeline->surface->surface.mesh(), SurfaceKind::flat);
  flat_surface.update(markers.positions);
  Binding flat_binding = bind(neutral, flat_surface, scene_bind_input(pipeline->scene, neutral, pipeline->topology));
  Deformer flat(flat_surface, flat_binding, neutral);
  auto rbf = make_rbf_deformer(markers.positions, neutral.positions);
  if (!rbf) {
    fmt::print(stderr, "error: {}\n", rbf.error().message);
    return 1;
  }
  std::vector<glm::dvec3> rbf_positions(neutral.positions.size());

  std::string table =
      "| expression | BIDS mean | BIDS p95 | BIDS max | flat mean | flat p95 | flat max | RBF mean | RBF p95 | RBF max "
      "|\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  std::string lips =
      "| expression | lip | BIDS mean | BIDS max | flat mean | flat max | RBF mean | RBF max |\n"
      "|---|---|---|---|---|---|---|---|\n";
  int bids_best = 0;
  for (const auto& c : cases) {
    std::vector<glm::dvec3> driven;
    for (const auto& p : markers.points) driven.push_back(evaluate(c.target, p));
    bids.deform(driven);
    flat.deform(driven);
    rbf->deform(driven, rbf_positions);
    auto errors = [&](const std::vector<glm::dvec3>& positions, const std::vector<int>& vertices) {
      std::vector<double> e;
      for (int v : vertices) e.push_back(to_mm * glm::length(positions[v] - c.target.positions[v]));
      return e;
    };
    Statistics b = statistics(errors(bids.positions(), scored)), f = statistics(errors(flat.positions(), scored)),
               r = statistics(errors(rbf_positions, scored));
    bids_best += b.mean <= std::min(f.mean, r.mean);
    table += fmt::format("| {} | {:.3f} | {:.3f} | {:.2f} | {:.3f} | {:.3f} | {:.2f} | {:.3f} | {:.3f} | {:.2f} |\n",
                         c.name, b.mean, b.p95, b.max, f.mean, f.p95, f.max, r.mean, r.p95, r.max);
    if (c.name.rfind("jawOpen", 0) == 0 || c.name.rfind("mouth", 0) == 0) {
      for (const auto& [lip, vertices] : {std::pair{"upper", &upper_lip}, std::pair{"lower", &lower_lip}}) {
        Statistics lb = statistics(errors(bids.positions(), *vertices)),
                   lf = statistics(errors(flat.positions(), *vertices)),
                   lr = statistics(errors(rbf_positions, *vertices));
        lips += fmt::format("| {} | {} | {:.3f} | {:.2f} | {:.3f} | {:.2f} | {:.3f} | {:.2f} |\n", c.name, lip, lb.mean,
                            lb.max, lf.mean, lf.max, lr.mean, lr.max);
      }
    }
    // Error pictures for the mouth cases, which show the differences best.
    if (c.name == "jawOpen" || c.name == "jawOpen+mouthSmile_L" || c.name == "mouthSmile_L") {
      const double range = 3.0;  // mm at the top of the colour ramp
      for (const auto& [label, positions] :
           {std::pair{"bids", &bids.positions()}, std::pair{"flat", &flat.positions()},
            std::pair{"rbf", static_cast<const std::vector<glm::dvec3>*>(&rbf_positions)}}) {
        Mesh shown = c.target;
        std::vector<std::array<int, 3>> colours(neutral.positions.size(), {-1, -1, -1});
        for (int v : scored)
          colours[v] = ramp_colour(to_mm * glm::length((*positions)[v] - c.target.positions[v]) / range);
        MeshView view{pipeline->topology.projection.right,
                      pipeline->topology.projection.up,
                      pipeline->topology.projection.forward,
                      700,
                      fmt::format("{} - {}: vertex error", c.name, label),
                      {{"0 mm", ramp_colour(0)}, {"1.5 mm", ramp_colour(0.5)}, {"3 mm or more", ramp_colour(1)}}};
        auto saved = save_mesh_picture(out / fmt::format("error_{}_{}.png", c.name, label), shown, colours, view);
        if (!saved) fmt::print(stderr, "{}\n", saved.error().message);
      }
    }
    fmt::print(stderr, "{}: BIDS {:.3f} mm, flat {:.3f} mm, RBF {:.3f} mm (mean)\n", c.name, b.mean, f.mean, r.mean);
  }
  std::string report = fmt::format(
      "Scene `{}`: {} markers, {} macro-triangles; {} scored vertices (those inside the mask that follow S fully), {} "
      "upper-lip and {} "
      "lower-lip vertices. Errors in mm against the expression meshes. BIDS has the lowest mean error in {} of {} "
      "cases.\n\n{}\n### Lips\n\n{}",
      argv[1], markers.size(), pipeline->surface->surface.mesh().triangles.size(), scored.size(), upper_lip.size(),
      lower_lip.size(), bids_best, cases.size(), table, lips);
  auto saved = write_file_atomically(out / "accuracy.md", report);
  if (!saved) {
    fmt::print(stderr, "{}\n", saved.error().message);
    return 1;
  }
  fmt::print("{}", report);
  return 0;
}
