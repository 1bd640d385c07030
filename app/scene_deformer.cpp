#include "app/scene_deformer.h"

#include <algorithm>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "app/scene_binding.h"
#include "geometry/bids_deformer.h"
#include "geometry/bvh.h"
#include "geometry/mesh_setup.h"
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

}  // namespace

std::optional<DeformerKind> parse_deformer_kind(std::string_view name) {
  for (DeformerKind kind : {DeformerKind::bids, DeformerKind::shell, DeformerKind::rbf})
    if (name == to_string(kind)) return kind;
  return std::nullopt;
}

Expected<std::unique_ptr<MeshDeformer>> make_deformer(const DeformerSpec& spec, const DeformerSource& source,
                                                      int threads) {
  const Scene& scene = source.scene;
  const std::string where = scene.path.empty() ? std::string("scene") : scene.path.string();
  switch (spec.kind) {
    case DeformerKind::bids:
      return std::unique_ptr<MeshDeformer>(std::make_unique<BidsDeformer>(
          source.surface.surface, source.binding, source.mesh, source.surface.offsets, threads));
    case DeformerKind::shell: {
      std::vector<SurfacePoint> points = source.topology.markers.points;
      if (source.markers_on != nullptr && source.markers_on != &source.mesh) {
        TriangleBvh bvh(source.mesh);
        for (auto& p : points) p = bvh.closest_point(evaluate(*source.markers_on, p)).point;
      }
      ShellOptions options;
      options.stretch = spec.stretch;
      options.weights_per_vertex = spec.weights_per_vertex;
      options.threads = threads;
      auto made = make_shell_deformer(
          source.mesh, points, source.topology.markers.names,
          scene.region.empty() ? std::vector<bool>{} : region_mask(scene, source.mesh.positions.size()), options);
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

Expected<std::unique_ptr<MeshDeformer>> make_scene_deformer(const ScenePipeline& pipeline, const DeformerSpec& spec,
                                                            int threads) {
  if (!pipeline.surface || !pipeline.binding) return Error{"the scene's binding is not built"};
  return make_deformer(
      spec, {pipeline.scene, pipeline.mesh, pipeline.topology, *pipeline.surface, pipeline.binding->binding}, threads);
}

std::vector<std::string> describe_deformer(const MeshDeformer& deformer, const ScenePipeline& pipeline) {
  std::vector<std::string> lines;
  const Mesh& mesh = pipeline.mesh;
  // Per vertex: whether it follows the deformer (not the markers' rigid motion).
  std::vector<bool> follows(mesh.positions.size(), true);
  if (deformer.kind() == DeformerKind::shell) {
    const auto* shell = static_cast<const ShellDeformer*>(&deformer);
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
    for (const auto& piece : report.markerless_pieces)
      lines.push_back(
          fmt::format("warning: shell: a piece of the region ({} vertices, around vertex {}) has no marker and moves "
                      "rigidly; add a marker on it or leave it out of the region",
                      piece.vertices, piece.around));
  } else if (deformer.kind() == DeformerKind::bids && pipeline.binding) {
    for (size_t i = 0; i < follows.size(); ++i)
      follows[i] = pipeline.binding->binding.vertices[i].status != BindStatus::rigid;
  }
  int piece_index = 0;
  for (const MeshPiece& piece : mesh_pieces(mesh, weld_uv_seams(mesh))) {
    ++piece_index;
    size_t moving = 0;
    for (int v : piece.vertices) moving += follows[v];
    std::string how = moving == piece.vertices.size()
                          ? fmt::format("follows the {} deformer", to_string(deformer.kind()))
                      : moving == 0 ? std::string("rigid with the head")
                                    : fmt::format(
                                          "{} vertices follow the {} deformer, the others are "
                                          "rigid with the head",
                                          moving, to_string(deformer.kind()));
    lines.push_back(fmt::format("piece {} ({} vertices, from vertex {}): {}", piece_index, piece.vertices.size(),
                                piece.vertices.front(), how));
  }
  return lines;
}

}  // namespace facewarp
