#include "geometry/bids_deformer.h"

#include <glm/geometric.hpp>

#include "geometry/strain.h"

namespace facewarp {

BidsDeformer::BidsDeformer(const ControlSurface& surface, Binding binding, const Mesh& rest, EdgeOffsets offsets,
                           int threads)
    : rest_surface_(surface),
      surface_(surface),
      binding_(std::move(binding)),
      offsets_(std::move(offsets)),
      rest_positions_(rest.positions),
      rest_normals_(vertex_normals(rest)),
      positions_(rest.positions),
      normals_(rest_normals_),
      placed_(placed_vertices(rest.positions.size(), {})),
      parallel_(threads) {}

void BidsDeformer::skip_vertices(const std::vector<bool>& skipped) {
  placed_ = placed_vertices(positions_.size(), skipped);
}

void BidsDeformer::deform(std::span<const glm::dvec3> markers) {
  surface_.update(markers, offsets_);
  rigid_ = best_rigid_transform(binding_.rest_markers, markers);
  // The loop body captures only `this`, so that std::function keeps it without allocating.
  parallel_.run(placed_.size(), [this](size_t begin, size_t end) {
    const auto& patches = surface_.micro_patches();
    const RigidTransform& rigid = rigid_;
    for (size_t k = begin; k < end; ++k) {
      const int i = placed_[k];
      PlacedVertex placed =
          place_bound_vertex(binding_.vertices[i], patches, rigid, rest_positions_[i], rest_normals_[i]);
      positions_[i] = placed.position;
      normals_[i] = placed.normal;
    }
  });
}

void BidsDeformer::texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives, const StrainOptions& options,
                                  std::vector<TextureStrain>& strains, std::vector<std::array<glm::dvec3, 2>>& axes) {
  const auto& rest_patches = rest_surface_.micro_patches();
  if (directions_.size() != derivatives.size()) {
    directions_.assign(derivatives.size(), TextureDirections{});
    for (size_t i = 0; i < derivatives.size() && i < binding_.vertices.size(); ++i) {
      const VertexBinding& b = binding_.vertices[i];
      if (b.patch >= 0)
        directions_[i] = texture_directions(rest_patches[b.patch], b.u, b.v, derivatives[i][0], derivatives[i][1]);
    }
  }
  vertex_strains(rest_surface_, surface_, binding_, directions_, options, strains);
  axes.resize(derivatives.size());
  const auto& patches = surface_.micro_patches();
  for (size_t i = 0; i < derivatives.size(); ++i) {
    const VertexBinding& b = binding_.vertices[i];
    if (b.patch >= 0 && glm::length(directions_[i].s) > 0.0)
      axes[i] = texture_axes(patches[b.patch], b.u, b.v, directions_[i]);
    else
      axes[i] = derivatives[i];
  }
}

}  // namespace facewarp
