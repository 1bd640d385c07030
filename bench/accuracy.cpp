// Accuracy of the deformers on real data: a face with ground-truth expression meshes of the same
// topology (the ICT FaceKit), driven by marker positions taken from each expression. Per expression,
// vertex errors and vertex-normal angles against the expression mesh over the bound region, for BIDS,
// the flat control polyhedron, RBF and the thin shell (at several stretch/bend ratios); the lips on their
// own; error pictures. Writes a Markdown report.
//
//   facewarp_accuracy SCENE EXPRESSION_DIR OUT_DIR
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <fmt/format.h>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_deformer.h"
#include "geometry/bids_deformer.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/rbf_deformer.h"
#include "geometry/shell_deformer.h"
#include "geometry/trc.h"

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

// An experiment beside the linear shell: the same weights blending each marker's local rigid motion
// instead of its displacement, x' = Σ_k w_k (R_k (x − m_k) + m'_k) in the head's frame, R_k the best
// rotation of marker k's ring in the control mesh (which keeps the lips apart). With every R_k = I it is
// the linear shell. Normals from the deformed mesh (area-weighted), positions as the measure.
class RotatingShell final : public MeshDeformer {
 public:
  RotatingShell(std::unique_ptr<MeshDeformer> shell, const Mesh& rest, const ControlMesh& control)
      : shell_(std::move(shell)), mesh_(rest) {
    const auto& s = static_cast<const ShellDeformer&>(shell_->base());
    rings_.resize(s.rest_markers().size());
    for (const auto& [a, b] : control.edges)
      if (a < control.marker_count && b < control.marker_count) {
        rings_[a].push_back(b);
        rings_[b].push_back(a);
      }
  }
  DeformerKind kind() const override { return DeformerKind::shell; }
  void deform(std::span<const glm::dvec3> markers) override {
    shell_->deform(markers);  // the rigid fit and the displacements
    const auto& s = static_cast<const ShellDeformer&>(shell_->base());
    const ShellFrame& frame = s.frame();
    const auto& rest = s.rest_markers();
    std::vector<glm::dmat3> rotation(rest.size(), glm::dmat3(1.0));
    for (size_t k = 0; k < rest.size(); ++k) {
      if (rings_[k].size() < 2) continue;
      std::vector<glm::dvec3> from{rest[k]}, to{rest[k] + frame.displacements[k]};
      for (int j : rings_[k]) {
        from.push_back(rest[j]);
        to.push_back(rest[j] + frame.displacements[j]);
      }
      rotation[k] = best_rigid_transform(from, to).rotation;
    }
    const ShellWeights& w = s.weights();
    positions_.resize(mesh_.positions.size());
    for (size_t v = 0; v < mesh_.positions.size(); ++v) {
      if (w.offsets[v] == w.offsets[v + 1]) {
        positions_[v] = s.positions()[v];
        continue;
      }
      glm::dvec3 x(0.0);
      for (int j = w.offsets[v]; j < w.offsets[v + 1]; ++j) {
        const int k = w.markers[j];
        x += w.weights[j] * (rotation[k] * (mesh_.positions[v] - rest[k]) + rest[k] + frame.displacements[k]);
      }
      positions_[v] = frame.rigid.apply(x);
    }
    Mesh deformed = mesh_;
    deformed.positions = positions_;
    normals_ = vertex_normals(deformed);
  }
  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  void texture_frames(std::span<const std::array<glm::dvec3, 2>>, const StrainOptions&, std::vector<TextureStrain>&,
                      std::vector<std::array<glm::dvec3, 2>>&) override {}
  int threads() const override { return 1; }

 private:
  std::unique_ptr<MeshDeformer> shell_;
  const Mesh& mesh_;
  std::vector<std::vector<int>> rings_;
  std::vector<glm::dvec3> positions_, normals_;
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
  const double to_mm = *unit_scale(pipeline->scene.units, "mm");  // the scene's units are checked when it is read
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

  // The deformers, each with its own binding where it has one: BIDS, the flat control polyhedron, RBF, and
  // the thin shell with several stretch/bend ratios (the scene's own parameters otherwise).
  struct Entry {
    std::string name;
    std::unique_ptr<MeshDeformer> deformer;
  };
  std::vector<Entry> deformers;
  deformers.push_back({"BIDS", std::make_unique<BidsDeformer>(pipeline->surface->surface, binding, neutral,
                                                              pipeline->surface->offsets)});
  ControlSurface flat_surface(pipeline->surface->surface.mesh(), SurfaceKind::flat);
  flat_surface.update(markers.positions);
  Binding flat_binding = bind(neutral, flat_surface, scene_bind_input(pipeline->scene, neutral, pipeline->topology));
  deformers.push_back({"flat", std::make_unique<BidsDeformer>(flat_surface, flat_binding, neutral)});
  for (auto [name, spec] : {std::pair{"RBF", DeformerSpec{DeformerKind::rbf}},
                            std::pair{"shell", DeformerSpec{DeformerKind::shell, 0.1, 16}},
                            std::pair{"shell a=0.01", DeformerSpec{DeformerKind::shell, 0.01, 16}},
                            std::pair{"shell a=1", DeformerSpec{DeformerKind::shell, 1.0, 16}},
                            std::pair{"shell a=10", DeformerSpec{DeformerKind::shell, 10.0, 16}}}) {
    auto made = make_scene_deformer(*pipeline, spec);
    if (!made) {
      fmt::print(stderr, "error: {}\n", made.error().message);
      return 1;
    }
    deformers.push_back({name, std::move(*made)});
  }
  {
    auto made = make_scene_deformer(*pipeline, DeformerSpec{DeformerKind::shell, 0.1, 16});
    if (!made) return 1;
    deformers.push_back({"shell, local rotations", std::make_unique<RotatingShell>(std::move(*made), neutral,
                                                                                   pipeline->surface->surface.mesh())});
  }

  std::string table = "| expression |", rule = "|---|", lips = "| expression | lip |", lips_rule = "|---|---|";
  std::string normals_table = "| expression |";
  for (const auto& d : deformers) {
    table += fmt::format(" {0} mean | {0} max |", d.name);
    rule += "---|---|";
    lips += fmt::format(" {0} mean | {0} max |", d.name);
    lips_rule += "---|---|";
    normals_table += fmt::format(" {} |", d.name);
  }
  table += "\n" + rule + "\n";
  lips += "\n" + lips_rule + "\n";
  normals_table += "\n" + rule.substr(0, 5 + 4 * deformers.size()) + "\n";
  std::vector<int> best(deformers.size(), 0);
  std::vector<double> mean_sum(deformers.size(), 0.0), normal_sum(deformers.size(), 0.0);
  for (const auto& c : cases) {
    std::vector<glm::dvec3> driven;
    for (const auto& p : markers.points) driven.push_back(evaluate(c.target, p));
    const std::vector<glm::dvec3> target_normals = vertex_normals(c.target);
    auto errors = [&](const std::vector<glm::dvec3>& positions, const std::vector<int>& vertices) {
      std::vector<double> e;
      for (int v : vertices) e.push_back(to_mm * glm::length(positions[v] - c.target.positions[v]));
      return e;
    };
    std::string row = "| " + c.name + " |", normal_row = "| " + c.name + " |", summary;
    std::vector<double> means;
    for (size_t k = 0; k < deformers.size(); ++k) {
      MeshDeformer& deformer = *deformers[k].deformer;
      deformer.deform(driven);
      Statistics e = statistics(errors(deformer.positions(), scored));
      double angle = 0.0;
      for (int v : scored)
        angle += std::acos(std::clamp(glm::dot(deformer.normals()[v], target_normals[v]), -1.0, 1.0));
      angle = angle / static_cast<double>(scored.size()) * 180.0 / M_PI;
      means.push_back(e.mean);
      mean_sum[k] += e.mean;
      normal_sum[k] += angle;
      row += fmt::format(" {:.3f} | {:.2f} |", e.mean, e.max);
      normal_row += fmt::format(" {:.3f} |", angle);
      summary += fmt::format("{} {:.3f} mm, ", deformers[k].name, e.mean);
      // Error pictures for the mouth cases, which show the differences best.
      if (c.name == "jawOpen" || c.name == "jawOpen+mouthSmile_L" || c.name == "mouthSmile_L") {
        const double range = 3.0;  // mm at the top of the colour ramp
        std::vector<std::array<int, 3>> colours(neutral.positions.size(), {-1, -1, -1});
        for (int v : scored)
          colours[v] = ramp_colour(to_mm * glm::length(deformer.positions()[v] - c.target.positions[v]) / range);
        MeshView view{pipeline->topology.projection.right,
                      pipeline->topology.projection.up,
                      pipeline->topology.projection.forward,
                      700,
                      fmt::format("{} - {}: vertex error", c.name, deformers[k].name),
                      {{"0 mm", ramp_colour(0)}, {"1.5 mm", ramp_colour(0.5)}, {"3 mm or more", ramp_colour(1)}}};
        std::string label = deformers[k].name;
        std::replace(label.begin(), label.end(), ' ', '_');
        std::replace(label.begin(), label.end(), '=', '_');
        std::transform(label.begin(), label.end(), label.begin(), [](unsigned char ch) { return std::tolower(ch); });
        auto saved = save_mesh_picture(out / fmt::format("error_{}_{}.png", c.name, label), c.target, colours, view);
        if (!saved) fmt::print(stderr, "{}\n", saved.error().message);
      }
    }
    // The lips, per deformer (deformed again: each deformer keeps only its last frame).
    if (c.name.rfind("jawOpen", 0) == 0 || c.name.rfind("mouth", 0) == 0) {
      for (const auto& [lip, vertices] : {std::pair{"upper", &upper_lip}, std::pair{"lower", &lower_lip}}) {
        std::string lip_row = fmt::format("| {} | {} |", c.name, lip);
        for (auto& d : deformers) {
          d.deformer->deform(driven);
          Statistics l = statistics(errors(d.deformer->positions(), *vertices));
          lip_row += fmt::format(" {:.3f} | {:.2f} |", l.mean, l.max);
        }
        lips += lip_row + "\n";
      }
    }
    size_t winner = static_cast<size_t>(std::min_element(means.begin(), means.end()) - means.begin());
    ++best[winner];
    table += row + "\n";
    normals_table += normal_row + "\n";
    fmt::print(stderr, "{}: {}\n", c.name, summary);
  }
  std::string totals = "| deformer | mean of the means (mm) | mean normal error (°) | best in |\n|---|---|---|---|\n";
  for (size_t k = 0; k < deformers.size(); ++k)
    totals += fmt::format("| {} | {:.3f} | {:.3f} | {} of {} |\n", deformers[k].name,
                          mean_sum[k] / static_cast<double>(cases.size()),
                          normal_sum[k] / static_cast<double>(cases.size()), best[k], cases.size());
  std::string report = fmt::format(
      "Scene `{}`: {} markers, {} macro-triangles; {} scored vertices (those inside the mask that follow S fully), {} "
      "upper-lip and {} lower-lip vertices. Errors in mm against the expression meshes; normal errors are the mean "
      "angle between each deformer's vertex normals and the expression mesh's.\n\n{}\n### Positions\n\n{}\n"
      "### Vertex normals (mean angle, degrees)\n\n{}\n### Lips\n\n{}",
      argv[1], markers.size(), pipeline->surface->surface.mesh().triangles.size(), scored.size(), upper_lip.size(),
      lower_lip.size(), totals, table, normals_table, lips);
  auto saved = write_file_atomically(out / "accuracy.md", report);
  if (!saved) {
    fmt::print(stderr, "{}\n", saved.error().message);
    return 1;
  }
  fmt::print("{}", report);
  return 0;
}
