// Accuracy of the deformers on real data: a face with ground-truth expression meshes of the same
// topology (the ICT FaceKit), driven by marker positions taken from each expression. Per expression,
// vertex errors and vertex-normal angles against the expression mesh over the bound region, for BIDS,
// the flat control polyhedron, RBF and the thin shell (at several stretch/bend ratios), and two
// experiments beyond the linear shell (blended local rotations, a rotation-aware refinement); the lips on
// their own; error pictures. Writes a Markdown report.
//
//   facewarp_accuracy SCENE EXPRESSION_DIR OUT_DIR
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <Eigen/SparseLU>
#include <fmt/format.h>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "geometry/bids_deformer.h"
#include "geometry/cotangent_laplacian.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/mesh_setup.h"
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

// What the two experiments below share: the shell they start from, and positions with normals from the
// deformed mesh (area-weighted); no texture frames.
class ExperimentalShell : public MeshDeformer {
 public:
  ExperimentalShell(std::unique_ptr<MeshDeformer> shell, const Mesh& rest) : shell_(std::move(shell)), mesh_(rest) {}
  DeformerKind kind() const override { return DeformerKind::shell; }
  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  void texture_frames(std::span<const std::array<glm::dvec3, 2>>, const StrainOptions&, std::vector<TextureStrain>&,
                      std::vector<std::array<glm::dvec3, 2>>&) override {}
  int threads() const override { return 1; }

 protected:
  const ShellDeformer& shell() const { return static_cast<const ShellDeformer&>(shell_->base()); }
  // positions_ from per-vertex weight rows (the shell's, after its deform): a vertex without a row keeps
  // the shell's position, the others x' = rigid(start(v) + Σ_j w_j term(k_j, v)), k_j the row's markers.
  template <class Start, class Term>
  void blend(const ShellWeights& w, Start start, Term term) {
    const ShellDeformer& s = shell();
    positions_.resize(mesh_.positions.size());
    for (size_t v = 0; v < mesh_.positions.size(); ++v) {
      if (w.offsets[v] == w.offsets[v + 1]) {
        positions_[v] = s.positions()[v];
        continue;
      }
      glm::dvec3 x = start(v);
      for (int j = w.offsets[v]; j < w.offsets[v + 1]; ++j) x += w.weights[j] * term(w.markers[j], v);
      positions_[v] = s.frame().rigid.apply(x);
    }
  }
  // The normals of the mesh at positions_.
  void finish() {
    Mesh deformed = mesh_;
    deformed.positions = positions_;
    normals_ = vertex_normals(deformed);
  }
  std::unique_ptr<MeshDeformer> shell_;
  const Mesh& mesh_;
  std::vector<glm::dvec3> positions_, normals_;
};

// An experiment beside the linear shell: the same weights blending each marker's local rigid motion
// instead of its displacement, x' = Σ_k w_k (R_k (x − m_k) + m'_k) in the head's frame, R_k the best
// rotation of marker k's ring in the control mesh (which keeps the lips apart). With every R_k = I it is
// the linear shell. Normals from the deformed mesh (area-weighted), positions as the measure.
class RotatingShell final : public ExperimentalShell {
 public:
  RotatingShell(std::unique_ptr<MeshDeformer> shell, const Mesh& rest, const ControlMesh& control)
      : ExperimentalShell(std::move(shell), rest) {
    const ShellDeformer& s = this->shell();
    rings_.resize(s.rest_markers().size());
    for (const auto& [a, b] : control.edges)
      if (a < control.marker_count && b < control.marker_count) {
        rings_[a].push_back(b);
        rings_[b].push_back(a);
      }
  }
  void deform(std::span<const glm::dvec3> markers) override {
    shell_->deform(markers);  // the rigid fit and the displacements
    const ShellDeformer& s = shell();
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
    blend(
        s.weights(), [](size_t) { return glm::dvec3(0.0); },
        [&](int k, size_t v) {
          return rotation[k] * (mesh_.positions[v] - rest[k]) + rest[k] + frame.displacements[k];
        });
    finish();
  }

 private:
  std::vector<std::vector<int>> rings_;
};

// An experiment beside the linear shell: anisotropic bending and stretching. The weights are solved on
// the rest mesh stretched by a factor along one of the scene's axes (the energy's cotangent weights and
// areas measured in that metric, so that bending along the axis costs more, or less, than across it),
// then blend the same markers' displacements in the head's frame as the linear shell's do. With factor 1
// it is the linear shell. Normals from the deformed mesh.
class AnisotropicShell final : public ExperimentalShell {
 public:
  AnisotropicShell(std::unique_ptr<MeshDeformer> shell, const Mesh& rest, ShellDeformer stretched)
      : ExperimentalShell(std::move(shell), rest), stretched_(std::move(stretched)) {}
  void deform(std::span<const glm::dvec3> markers) override {
    shell_->deform(markers);  // the rigid fit and the displacements
    const ShellFrame& frame = shell().frame();
    blend(
        stretched_.weights(), [&](size_t v) { return mesh_.positions[v]; },
        [&](int k, size_t) { return frame.displacements[k]; });
    finish();
  }

 private:
  ShellDeformer stretched_;
};

// An experiment beside the linear shell: a rotation-aware refinement (as-rigid-as-possible style). The
// linear shell minimises |L x' − L x|²_M⁻¹ + α Σ w_ij |(x'_i − x'_j) − (x_i − x_j)|² (x' in the head's
// frame, every marker exact); here each vertex's rest Laplacian and rest edges are turned by its own
// rotation R_i, |L x' − R L x|²_M⁻¹ + α Σ w_ij |(x'_i − x'_j) − ½(R_i + R_j)(x_i − x_j)|², alternating the
// rotations (fitted to the one-ring, cotangent-weighted) and the linear solve, from the linear shell. With
// every R_i = I it is the linear shell with all its weights. Normals from the deformed mesh.
class RefinedShell final : public ExperimentalShell {
 public:
  RefinedShell(std::unique_ptr<MeshDeformer> shell, const Mesh& rest, std::span<const SurfacePoint> markers,
               double stretch, int steps)
      : ExperimentalShell(std::move(shell), rest), steps_(steps) {
    const ShellDeformer& s = this->shell();
    const auto& offsets = s.weights().offsets;
    auto solved = [&](int v) { return offsets[v + 1] > offsets[v]; };
    weld_ = weld_uv_seams(rest).welded_of;
    local_.assign(rest.positions.size(), -1);
    std::vector<int> local_of_welded(rest.positions.size(), -1);
    std::vector<int> triangle_local(rest.triangles.size(), -1);
    for (size_t t = 0; t < rest.triangles.size(); ++t) {
      const auto& c = rest.triangles[t];
      if (!solved(c[0]) || !solved(c[1]) || !solved(c[2])) continue;
      std::array<int, 3> w{};
      for (int k = 0; k < 3; ++k) {
        int& l = local_of_welded[weld_[c[k]]];
        if (l < 0) {
          l = static_cast<int>(rest_.size());
          rest_.push_back(rest.positions[c[k]]);
        }
        w[k] = l;
      }
      if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
      if (glm::length(glm::cross(rest_[w[1]] - rest_[w[0]], rest_[w[2]] - rest_[w[0]])) <= 0.0) continue;
      triangle_local[t] = static_cast<int>(triangles_.size());
      triangles_.push_back(w);
    }
    for (size_t v = 0; v < rest.positions.size(); ++v) local_[v] = local_of_welded[weld_[v]];
    const int n = static_cast<int>(rest_.size());
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
    double edge_sum = 0.0;
    for (const auto& t : triangles_) {
      add_cotangent_triangle({rest_[t[0]], rest_[t[1]], rest_[t[2]]}, t, entries, mass);
      for (int k = 0; k < 3; ++k) edge_sum += glm::distance(rest_[t[k]], rest_[t[(k + 1) % 3]]);
    }
    const double h = edge_sum / (3.0 * static_cast<double>(triangles_.size()));
    alpha_ = stretch / (h * h);
    laplacian_.resize(n, n);
    laplacian_.setFromTriplets(entries.begin(), entries.end());
    inverse_mass_ = mass.cwiseInverse();
    const Eigen::SparseMatrix<double> energy = bending_energy(laplacian_, mass, alpha_);
    // The markers on the region, exact: [A Cᵀ; C 0].
    std::vector<Eigen::Triplet<double>> kkt;
    for (int k = 0; k < energy.outerSize(); ++k)
      for (Eigen::SparseMatrix<double>::InnerIterator it(energy, k); it; ++it)
        kkt.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), it.value());
    for (size_t m = 0; m < markers.size(); ++m) {
      const int t = triangle_local[markers[m].triangle];
      if (t < 0) continue;
      const int row = n + static_cast<int>(constrained_.size());
      for (int k = 0; k < 3; ++k) {
        kkt.emplace_back(row, triangles_[t][k], markers[m].barycentric[k]);
        kkt.emplace_back(triangles_[t][k], row, markers[m].barycentric[k]);
      }
      constrained_.push_back(static_cast<int>(m));
    }
    const int size = n + static_cast<int>(constrained_.size());
    Eigen::SparseMatrix<double> system(size, size);
    system.setFromTriplets(kkt.begin(), kkt.end());
    solver_.compute(system);
    rest_laplacian_.resize(n, 3);
    for (int i = 0; i < n; ++i) rest_laplacian_.row(i) << rest_[i].x, rest_[i].y, rest_[i].z;
    rest_laplacian_ = (laplacian_ * rest_laplacian_).eval();
  }
  void deform(std::span<const glm::dvec3> markers) override {
    shell_->deform(markers);
    positions_ = shell_->positions();
    const ShellDeformer& s = shell();
    const RigidTransform& rigid = s.frame().rigid;
    const glm::dmat3 back = glm::transpose(rigid.rotation);
    const int n = static_cast<int>(rest_.size());
    std::vector<glm::dvec3> x(n);  // the current positions in the head's frame
    for (size_t v = 0; v < mesh_.positions.size(); ++v)
      if (local_[v] >= 0) x[local_[v]] = back * (s.positions()[v] - rigid.translation);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + static_cast<Eigen::Index>(constrained_.size()), 3);
    for (size_t k = 0; k < constrained_.size(); ++k) {
      const glm::dvec3 m = back * (markers[constrained_[k]] - rigid.translation);
      rhs.row(n + static_cast<Eigen::Index>(k)) << m.x, m.y, m.z;
    }
    std::vector<glm::dmat3> rotation(n);
    for (int step = 0; step < steps_; ++step) {
      // Local: each vertex's rotation from its one-ring (cotangent weights, negative ones left out).
      std::vector<Eigen::Matrix3d> covariance(n, Eigen::Matrix3d::Zero());
      for (int j = 0; j < laplacian_.outerSize(); ++j)
        for (Eigen::SparseMatrix<double>::InnerIterator it(laplacian_, j); it; ++it) {
          const int i = static_cast<int>(it.row());
          if (i == j || -it.value() <= 0.0) continue;
          const glm::dvec3 e = rest_[i] - rest_[j], f = x[i] - x[j];
          covariance[i] += -it.value() * Eigen::Vector3d(f.x, f.y, f.z) * Eigen::Vector3d(e.x, e.y, e.z).transpose();
        }
      for (int i = 0; i < n; ++i) {
        Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance[i], Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
        if (r.determinant() < 0.0) {
          Eigen::Matrix3d u = svd.matrixU();
          u.col(2) *= -1.0;
          r = u * svd.matrixV().transpose();
        }
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) rotation[i][b][a] = r(a, b);  // glm is column-major
      }
      // Global: A x' = L M⁻¹ (R δ) + α Σ_j w_ij ½(R_i + R_j)(x_i − x_j), the markers exact.
      Eigen::MatrixXd turned(n, 3), edges = Eigen::MatrixXd::Zero(n, 3);
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d(rest_laplacian_(i, 0), rest_laplacian_(i, 1), rest_laplacian_(i, 2));
        const glm::dvec3 r = rotation[i] * d * inverse_mass_[i];
        turned.row(i) << r.x, r.y, r.z;
      }
      for (int j = 0; j < laplacian_.outerSize(); ++j)
        for (Eigen::SparseMatrix<double>::InnerIterator it(laplacian_, j); it; ++it) {
          const int i = static_cast<int>(it.row());
          if (i == j) continue;
          const glm::dvec3 e = 0.5 * (rotation[i] + rotation[j]) * (rest_[i] - rest_[j]) * -it.value();
          edges.row(i) += Eigen::RowVector3d(e.x, e.y, e.z);
        }
      rhs.topRows(n) = laplacian_ * turned + alpha_ * edges;
      const Eigen::MatrixXd solution = solver_.solve(rhs);
      for (int i = 0; i < n; ++i) x[i] = {solution(i, 0), solution(i, 1), solution(i, 2)};
    }
    for (size_t v = 0; v < mesh_.positions.size(); ++v)
      if (local_[v] >= 0) positions_[v] = rigid.apply(x[local_[v]]);
    finish();
  }

 private:
  int steps_;
  std::vector<int> weld_, local_, constrained_;
  std::vector<glm::dvec3> rest_;
  std::vector<std::array<int, 3>> triangles_;
  double alpha_ = 0.0;
  Eigen::SparseMatrix<double> laplacian_;
  Eigen::VectorXd inverse_mass_;
  Eigen::MatrixXd rest_laplacian_;
  Eigen::SparseLU<Eigen::SparseMatrix<double>> solver_;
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
  for (auto [axis, factor] : {std::pair{1, 0.5}, std::pair{1, 2.0}, std::pair{0, 0.5}, std::pair{0, 2.0}}) {
    auto made = make_scene_deformer(*pipeline, DeformerSpec{DeformerKind::shell, 0.1, 16});
    if (!made) return 1;
    Mesh stretched = neutral;
    for (auto& p : stretched.positions) p[axis] *= factor;
    ShellOptions options;
    options.stretch = 0.1;
    options.weights_per_vertex = 16;
    const std::vector<bool> region =
        pipeline->scene.region.empty() ? std::vector<bool>{} : region_mask(pipeline->scene, neutral.positions.size());
    auto weights = make_shell_deformer(stretched, markers.points, markers.names, region, options);
    if (!weights) {
      fmt::print(stderr, "error: {}\n", weights.error().message);
      return 1;
    }
    deformers.push_back({fmt::format("shell, {} x{:g}", axis == 0 ? "across" : "vertical", factor),
                         std::make_unique<AnisotropicShell>(std::move(*made), neutral, std::move(*weights))});
  }
  for (int steps : {1, 4}) {
    auto made = make_scene_deformer(*pipeline, DeformerSpec{DeformerKind::shell, 0.1, 16});
    if (!made) return 1;
    deformers.push_back({fmt::format("shell, refined x{}", steps),
                         std::make_unique<RefinedShell>(std::move(*made), neutral, markers.points, 0.1, steps)});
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
