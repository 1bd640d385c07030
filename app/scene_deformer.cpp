#include "app/scene_deformer.h"

#include <algorithm>
#include <future>
#include <limits>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "app/scene_animation.h"
#include "app/scene_binding.h"
#include "app/scene_examples.h"
#include "app/scene_pieces.h"
#include "geometry/bids_deformer.h"
#include "geometry/bvh.h"
#include "geometry/mesh_setup.h"
#include "geometry/parallel.h"
#include "geometry/rbf_deformer.h"
#include "geometry/shell_deformer.h"

namespace facewarp {
namespace {

// The RBF deformer behind the common interface: positions, then the map's Jacobians, from which the
// normals and the texture frames follow.
class RbfMeshDeformer final : public MeshDeformer {
 public:
  RbfMeshDeformer(RbfDeformer rbf, const Mesh& rest)
      : rbf_(std::move(rbf)),
        rest_normals_(vertex_normals(rest)),
        positions_(rest.positions),
        normals_(rest_normals_),
        gradients_(rest.positions.size(), glm::dmat3(1.0)) {}

  DeformerKind kind() const override { return DeformerKind::rbf; }
  void deform(std::span<const glm::dvec3> markers) override {
    rbf_.deform(markers, positions_);
    rbf_.deform_gradients(gradients_);
    for (size_t i = 0; i < positions_.size(); ++i) normals_[i] = deformed_normal(gradients_[i], rest_normals_[i]);
  }
  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  void texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                      std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) override {
    strains.resize(derivatives.size());
    axes.resize(derivatives.size());
    for (size_t i = 0; i < derivatives.size() && i < gradients_.size(); ++i)
      gradient_texture_frame(gradients_[i], glm::dmat3(1.0), rest_normals_[i], derivatives[i], options, strains[i],
                             axes[i]);
  }
  int threads() const override { return threads_; }
  void set_threads(int threads) { threads_ = threads; }

 private:
  RbfDeformer rbf_;
  std::vector<glm::dvec3> rest_normals_, positions_, normals_;
  std::vector<glm::dmat3> gradients_;
  int threads_ = 1;
};

// A deformer with the scene's pieces moved by their motions after it, and its result corrected by the
// scene's example shapes after that.
class LayeredDeformer final : public MeshDeformer {
 public:
  LayeredDeformer(std::unique_ptr<MeshDeformer> inner, PieceMotions pieces, const Mesh& rest)
      : inner_(std::move(inner)),
        pieces_(std::move(pieces)),
        own_pool_(inner_->parallel() ? nullptr : std::make_unique<ParallelFor>(std::max(1, inner_->threads()))),
        pool_(own_pool_ ? own_pool_.get() : inner_->parallel()),
        rest_normals_(vertex_normals(rest)),
        positions_(inner_->positions()),
        normals_(inner_->normals()) {
    // The pieces place their vertices themselves: the deformer leaves them out, and only its own
    // vertices (runs of them) are copied each frame.
    const std::vector<int>& row_of = pieces_.row_of();
    std::vector<bool> skipped(positions_.size(), false);
    for (size_t i = 0; i < positions_.size(); ++i) {
      skipped[i] = i < row_of.size() && row_of[i] >= 0;
      if (skipped[i]) continue;
      if (!own_runs_.empty() && own_runs_.back().second == i)
        ++own_runs_.back().second;
      else
        own_runs_.emplace_back(i, i + 1);
    }
    inner_->skip_vertices(skipped);
  }

  DeformerKind kind() const override { return inner_->kind(); }
  void deform(std::span<const glm::dvec3> markers) override {
    inner_->deform(markers);
    const auto &positions = inner_->positions(), &normals = inner_->normals();
    for (const auto& [begin, end] : own_runs_) {
      std::copy(positions.begin() + begin, positions.begin() + end, positions_.begin() + begin);
      std::copy(normals.begin() + begin, normals.begin() + end, normals_.begin() + begin);
    }
    if (!pieces_.empty()) {
      pieces_.motion_frame(markers, frame_);
      pieces_.apply(frame_, positions_, normals_, pool_);
    }
    if (!examples_.empty()) {
      examples_.coefficients(markers, example_frame_);
      examples_.apply(example_frame_, positions_, normals_, pool_);
    }
  }
  const std::vector<glm::dvec3>& positions() const override { return positions_; }
  const std::vector<glm::dvec3>& normals() const override { return normals_; }
  // The deformer's, and for the moved vertices their frame turned by their motion, without strain (the
  // examples' corrections leave them as they are).
  void texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                      std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) override {
    inner_->texture_frames(derivatives, options, strains, axes);
    for (const PieceVertex& row : pieces_.rows()) {
      if (row.vertex >= static_cast<int>(derivatives.size())) continue;
      glm::dmat3 map = pieces_.vertex_rotation(frame_, row);
      gradient_texture_frame(map, map, rest_normals_[row.vertex], derivatives[row.vertex], options, strains[row.vertex],
                             axes[row.vertex]);
    }
  }
  int threads() const override { return inner_->threads(); }
  const MeshDeformer& base() const override { return inner_->base(); }
  const PieceMotions& pieces() const { return pieces_; }
  const ExampleShapes& examples() const { return examples_; }
  const ExampleFrame& example_frame() const { return example_frame_; }
  void set_examples(ExampleShapes examples) { examples_ = std::move(examples); }

 private:
  std::unique_ptr<MeshDeformer> inner_;
  PieceMotions pieces_;
  PieceFrame frame_;
  // For the pieces and the examples: the deformer's threads, or as many of their own.
  std::unique_ptr<ParallelFor> own_pool_;
  ParallelFor* pool_;
  ExampleShapes examples_;
  ExampleFrame example_frame_;
  std::vector<glm::dvec3> rest_normals_, positions_, normals_;
  std::vector<std::pair<size_t, size_t>> own_runs_;  // [begin, end) of the vertices the deformer places
};

}  // namespace

std::string deformer_names(const char* separator) {
  std::string names;
  for (size_t k = 0; k < deformer_kinds.size(); ++k) {
    if (k > 0) names += separator ? separator : k + 1 == deformer_kinds.size() ? " or " : ", ";
    names += to_string(deformer_kinds[k]);
  }
  return names;
}

std::optional<DeformerKind> parse_deformer_kind(std::string_view name) {
  for (DeformerKind kind : deformer_kinds)
    if (name == to_string(kind)) return kind;
  return std::nullopt;
}

namespace {

// The markers' places on the deformer's mesh (placed anew by closest point on another mesh than theirs),
// for the shell, the one deformer that needs them; empty for the others.
std::vector<SurfacePoint> marker_points_on_mesh(const DeformerSpec& spec, const DeformerSource& source) {
  if (spec.kind != DeformerKind::shell) return {};
  std::vector<SurfacePoint> points = source.topology.markers.points;
  if (source.markers_on != nullptr && source.markers_on != &source.mesh) {
    TriangleBvh bvh(source.mesh);
    for (auto& p : points) p = bvh.closest_point(evaluate(*source.markers_on, p)).point;
  }
  return points;
}

// The region's deformer from the markers' places on the mesh and the region it covers (both made once by
// the caller, which may need the region for the pieces too).
Expected<std::unique_ptr<MeshDeformer>> make_region_deformer_on(const DeformerSpec& spec, const DeformerSource& source,
                                                                int threads, std::span<const SurfacePoint> points,
                                                                const RegionFade& region) {
  const Scene& scene = source.scene;
  const std::string where = scene.path.empty() ? std::string("scene") : scene.path.string();
  switch (spec.kind) {
    case DeformerKind::bids:
      if (!source.surface || !source.binding)
        return Error{where + ": BIDS needs the scene's control surface and binding"};
      return std::unique_ptr<MeshDeformer>(std::make_unique<BidsDeformer>(
          source.surface->surface, *source.binding, source.mesh, source.surface->offsets, threads));
    case DeformerKind::shell: {
      ShellOptions options;
      options.stretch = spec.stretch;
      options.weights_per_vertex = spec.weights_per_vertex;
      options.threads = threads;
      options.keep = region.keep;
      // Scene markers the take does not carry would constrain the shell with retargeting's guesses: the
      // field through the carried ones completes them instead.
      options.ignored = markers_the_take_completes(scene);
      if (options.ignored.size() != points.size()) options.ignored.clear();
      auto made = make_shell_deformer(source.mesh, points, source.topology.markers.names, region.covered, options);
      if (!made) return Error{where + ": " + made.error().message};
      return std::unique_ptr<MeshDeformer>(std::make_unique<ShellDeformer>(std::move(*made)));
    }
    case DeformerKind::rbf: {
      RbfOptions options;
      options.threads = threads;
      auto made = make_rbf_deformer(source.topology.markers.positions, source.mesh.positions, options);
      if (!made) return Error{where + ": rbf deformer: " + made.error().message};
      auto deformer = std::make_unique<RbfMeshDeformer>(std::move(*made), source.mesh);
      deformer->set_threads(threads > 0 ? threads
                                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
      return std::unique_ptr<MeshDeformer>(std::move(deformer));
    }
  }
  return Error{"unknown deformer"};
}

}  // namespace

RegionFade deformed_region(const DeformerSpec& spec, const Scene& scene, const Mesh& mesh,
                           std::span<const SurfacePoint> markers) {
  if (scene.region.empty()) return {};
  std::vector<bool> region = region_mask(scene, mesh.positions.size());
  if (spec.kind != DeformerKind::shell || !(spec.fade > 0.0) || markers.empty()) return {std::move(region), {}, 0};
  glm::dvec3 low(std::numeric_limits<double>::infinity()), high(-std::numeric_limits<double>::infinity());
  for (const auto& p : markers) {
    const glm::dvec3 q = evaluate(mesh, p);
    low = glm::min(low, q);
    high = glm::max(high, q);
  }
  // The mouth and eye loops: the band through them is as deep as they are small.
  std::vector<std::vector<glm::dvec3>> openings;
  for (const BoundarySpec& boundary : scene.boundaries) {
    if (boundary.kind != BoundaryKind::mouth && boundary.kind != BoundaryKind::eye) continue;
    std::vector<glm::dvec3>& loop = openings.emplace_back();
    for (const auto& name : boundary.markers)
      if (const int m = scene.marker_index(name); m >= 0 && m < static_cast<int>(markers.size()))
        loop.push_back(evaluate(mesh, markers[static_cast<size_t>(m)]));
  }
  return fade_beyond_region(mesh, region, markers, spec.fade * glm::distance(low, high), openings);
}

Expected<PieceMotions> make_scene_piece_motions(const Scene& scene, const Mesh& mesh,
                                                std::span<const glm::dvec3> rest_markers,
                                                const std::vector<bool>* deformed) {
  if (scene.pieces.empty()) return PieceMotions{};
  const std::string where = scene.path.empty() ? std::string("scene") : scene.path.string();
  std::vector<MarkerSetMotion> motions = {{"head", {}}};
  for (const MotionSpec& spec : scene.motions) {
    MarkerSetMotion motion{spec.name, {}};
    for (const auto& name : spec.markers) {
      int m = scene.marker_index(name);
      if (m < 0) return Error{fmt::format("{}: motion '{}' names unknown marker '{}'", where, spec.name, name)};
      motion.markers.push_back(m);
    }
    if (spec.name == "head")
      motions[0] = std::move(motion);
    else
      motions.push_back(std::move(motion));
  }
  auto motion_index = [&](const std::string& name) {
    for (size_t m = 0; m < motions.size(); ++m)
      if (motions[m].name == name) return static_cast<int>(m);
    return -1;
  };
  const int n = static_cast<int>(mesh.positions.size());
  std::vector<MeshPieceMotion> pieces;
  const std::vector<VertexGroup> groups = vertex_groups(mesh);
  for (const PieceSpec& spec : scene.pieces) {
    MeshPieceMotion piece{spec.name, {}, {}};
    auto vertices = piece_vertices(spec, mesh.positions.size(), groups);
    if (!vertices) return Error{where + ": " + vertices.error().message};
    piece.vertices = std::move(*vertices);
    piece.motion.kind = spec.kind;
    for (size_t k = 0; k < 2; ++k) {
      int m = motion_index(spec.motions[std::min(k, spec.motions.size() - 1)]);
      if (m < 0)
        return Error{fmt::format("{}: piece '{}' names unknown motion '{}'", where, spec.name, spec.motions[k])};
      (k == 0 ? piece.motion.motion : piece.motion.other) = m;
    }
    piece.motion.transition = spec.transition;
    piece.motion.falloff = spec.falloff;
    pieces.push_back(std::move(piece));
  }
  const std::vector<bool> region =
      deformed && !deformed->empty() ? *deformed : region_mask(scene, mesh.positions.size());
  if (!motions[0].markers.empty()) {  // the scene's own head: also for what is outside the region and no piece
    std::vector<char> named(mesh.positions.size(), 0);
    for (const auto& piece : pieces)
      for (int v : piece.vertices) named[v] = 1;
    MeshPieceMotion rest{"the rest of the head", {}, {}};
    for (int v = 0; v < n; ++v)
      if (!region[v] && !named[v]) rest.vertices.push_back(v);
    if (!rest.vertices.empty()) pieces.insert(pieces.begin(), std::move(rest));
  }
  auto made = make_piece_motions(mesh, rest_markers, std::move(motions), pieces,
                                 scene.region.empty() ? std::vector<bool>{} : region);
  if (!made) return Error{where + ": " + made.error().message};
  return made;
}

const PieceMotions* piece_motions(const MeshDeformer& deformer) {
  const auto* layered = dynamic_cast<const LayeredDeformer*>(&deformer);
  return layered && !layered->pieces().empty() ? &layered->pieces() : nullptr;
}

const ExampleShapes* example_shapes(const MeshDeformer& deformer) {
  const auto* layered = dynamic_cast<const LayeredDeformer*>(&deformer);
  return layered && !layered->examples().empty() ? &layered->examples() : nullptr;
}

const ExampleFrame* example_frame(const MeshDeformer& deformer) {
  const auto* layered = dynamic_cast<const LayeredDeformer*>(&deformer);
  return layered && !layered->examples().empty() ? &layered->example_frame() : nullptr;
}

Expected<std::unique_ptr<MeshDeformer>> make_deformer(const DeformerSpec& spec, const DeformerSource& source,
                                                      int threads) {
  const bool own_markers = source.markers_on == nullptr || source.markers_on == &source.mesh;
  const bool examples = spec.examples && own_markers && source.examples && !source.examples->positions.empty();
  if (source.scene.pieces.empty() && !examples) return make_region_deformer(spec, source, threads);
  // The pieces' motions do not depend on the region's deformer: made beside it, on a thread of their own.
  std::vector<glm::dvec3> rest_markers;
  for (const auto& p : source.topology.markers.points)
    rest_markers.push_back(evaluate(*(source.markers_on ? source.markers_on : &source.mesh), p));
  const std::vector<SurfacePoint> points = marker_points_on_mesh(spec, source);
  const RegionFade region = deformed_region(spec, source.scene, source.mesh, points);
  auto pieces_made = std::async(std::launch::async, [&] {
    return make_scene_piece_motions(source.scene, source.mesh, rest_markers, &region.covered);
  });
  auto deformer = make_region_deformer_on(spec, source, threads, points, region);
  auto pieces = pieces_made.get();
  if (!deformer) return deformer;
  if (!pieces) return pieces.error();
  auto layered = std::make_unique<LayeredDeformer>(std::move(*deformer), std::move(*pieces), source.mesh);
  if (examples) {
    auto shapes = make_scene_example_shapes(source.scene, source.mesh, *source.examples, source.topology.markers.points,
                                            *layered);
    if (!shapes) return shapes.error();
    layered->set_examples(std::move(*shapes));
  }
  return std::unique_ptr<MeshDeformer>(std::move(layered));
}

Expected<std::unique_ptr<MeshDeformer>> make_region_deformer(const DeformerSpec& spec, const DeformerSource& source,
                                                             int threads) {
  const std::vector<SurfacePoint> points = marker_points_on_mesh(spec, source);
  return make_region_deformer_on(spec, source, threads, points,
                                 deformed_region(spec, source.scene, source.mesh, points));
}

Expected<std::unique_ptr<MeshDeformer>> make_scene_deformer(const ScenePipeline& pipeline, const DeformerSpec& spec,
                                                            int threads) {
  if (spec.kind == DeformerKind::bids && (!pipeline.surface || !pipeline.binding))
    return Error{"the scene's binding is not built"};
  return make_deformer(
      spec,
      {pipeline.scene, pipeline.mesh, pipeline.topology, pipeline.surface ? &*pipeline.surface : nullptr,
       pipeline.binding ? &pipeline.binding->binding : nullptr, nullptr, pipeline.examples.get()},
      threads);
}

std::vector<std::string> describe_deformer(const MeshDeformer& deformer, const ScenePipeline& pipeline) {
  std::vector<std::string> lines;
  const Mesh& mesh = pipeline.mesh;
  // Per vertex: whether it follows the deformer (not the markers' rigid motion).
  std::vector<bool> follows(mesh.positions.size(), true);
  if (deformer.kind() == DeformerKind::shell) {
    const auto* shell = static_cast<const ShellDeformer*>(&deformer.base());
    const ShellReport& report = shell->report();
    const auto& offsets = shell->weights().offsets;
    for (size_t i = 0; i < follows.size(); ++i) follows[i] = offsets[i + 1] > offsets[i];
    lines.push_back(
        fmt::format("shell: {} vertices follow the shell, {:.1f} weights per vertex on average, set up in "
                    "{:.0f} ms",
                    report.solved_vertices, report.mean_weights_per_vertex, report.precompute_ms));
    if (!report.markers_off_region.empty()) {
      std::vector<std::string> names;
      for (int m : report.markers_off_region) names.push_back(pipeline.topology.markers.names[m]);
      lines.push_back(fmt::format("shell: markers off the region (used for the head's rigid motion only): {}",
                                  fmt::join(names, ", ")));
    }
    if (!report.ignored_markers.empty()) {
      std::vector<std::string> names;
      for (int m : report.ignored_markers) names.push_back(pipeline.topology.markers.names[m]);
      lines.push_back(fmt::format("shell: {} markers the take does not carry follow the shell through the others: {}",
                                  names.size(), fmt::join(names, ", ")));
    }
    if (report.faded_vertices > 0)
      lines.push_back(
          fmt::format("shell: the field fades to the head's rigid motion over {} vertices beyond the region",
                      report.faded_vertices));
    for (const auto& piece : report.markerless_pieces)
      lines.push_back(
          fmt::format("warning: shell: a piece of the region ({} vertices, around vertex {}) has no marker and moves "
                      "rigidly; add a marker on it or leave it out of the region",
                      piece.vertices, piece.around));
  } else if (deformer.kind() == DeformerKind::bids && pipeline.binding) {
    for (size_t i = 0; i < follows.size(); ++i)
      follows[i] = pipeline.binding->binding.vertices[i].status != BindStatus::rigid;
  }
  const PieceMotions* moved = piece_motions(deformer);
  if (moved) {
    for (const auto& piece : moved->report().pieces)
      lines.push_back(fmt::format("piece '{}' ({} vertices): {}", piece.name, piece.vertices, piece.how));
    lines.push_back(fmt::format("pieces: motions set up in {:.0f} ms", moved->report().setup_ms));
  }
  if (const ExampleShapes* examples = example_shapes(deformer)) {
    const ExampleShapeReport& r = examples->report();
    lines.push_back(fmt::format(
        "examples: {} shapes correct {} vertices ({} of them by one map per piece, in {} pieces); ridge "
        "{:g}{}, gate [{:g}, {:g}]{}{}; set up in {:.0f} ms",
        examples->names().size(), r.vertices, r.affine_vertices, r.affine_pieces, r.ridge,
        r.ridge_chosen ? " (leave-one-out)" : "", r.gate[0], r.gate[1], r.gate_chosen ? " (leave-one-out)" : "",
        r.inside_vertices > 0 ? fmt::format(", inside the pieces ({} vertices) [{:g}, {:g}]", r.inside_vertices,
                                            r.inside_gate[0], r.inside_gate[1])
                              : std::string(),
        r.setup_ms));
    for (const auto& name : r.still) {
      std::string file;
      if (pipeline.examples)
        for (size_t j = 0; j < pipeline.examples->names.size(); ++j)
          if (pipeline.examples->names[j] == name) file = " (" + pipeline.examples->files[j].string() + ")";
      lines.push_back(fmt::format(
          "warning: example '{}'{}: its markers do not move from the neutral's, so it tells nothing; left out", name,
          file));
    }
  }
  int piece_index = 0;
  for (const MeshPiece& piece : mesh_pieces(mesh, weld_uv_seams(mesh))) {
    ++piece_index;
    size_t moving = 0, by_piece = 0;
    for (int v : piece.vertices) {
      if (moved && moved->row_of()[v] >= 0)
        ++by_piece;
      else
        moving += follows[v];
    }
    const size_t rigid = piece.vertices.size() - moving - by_piece;
    std::vector<std::string> parts;
    const std::string deformer_name = to_string(deformer.kind());
    if (moving == piece.vertices.size())
      parts.push_back(fmt::format("follows the {} deformer", deformer_name));
    else if (moving > 0)
      parts.push_back(fmt::format("{} vertices follow the {} deformer", moving, deformer_name));
    if (by_piece == piece.vertices.size())
      parts.push_back("moves as the scene's pieces say");
    else if (by_piece > 0)
      parts.push_back(fmt::format("{} vertices move as the scene's pieces say", by_piece));
    if (rigid == piece.vertices.size())
      parts.push_back("rigid with the head");
    else if (rigid > 0)
      parts.push_back(fmt::format("{} are rigid with the head", rigid));
    lines.push_back(fmt::format("piece {} ({} vertices, from vertex {}): {}", piece_index, piece.vertices.size(),
                                piece.vertices.front(), fmt::join(parts, ", ")));
  }
  return lines;
}

}  // namespace facewarp
