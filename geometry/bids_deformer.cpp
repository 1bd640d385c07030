#include "geometry/bids_deformer.h"

#include <glm/geometric.hpp>

#include "geometry/strain.h"

namespace facewarp {

BidsDeformer::BidsDeformer(const ControlSurface& surface, Binding binding, const Mesh& rest, EdgeOffsets offsets, int threads)
    : rest_surface_(surface),
      surface_(surface),
      binding_(std::move(binding)),
      offsets_(std::move(offsets)),
      rest_positions_(rest.positions),
      rest_normals_(vertex_normals(rest)),
      positions_(rest.positions),
      normals_(rest_normals_),
      parallel_(threads) {}

void BidsDeformer::deform(std::span<const glm::dvec3> markers) {
  surface_.update(markers, offsets_);
  rigid_ = best_rigid_transform(binding_.rest_markers, markers);
  // The loop body captures only `this`, so that std::function keeps it without allocating.
  parallel_.run(positions_.size(), [this](size_t begin, size_t end) {
    const auto& patches = surface_.micro_patches();
    const RigidTransform& rigid = rigid_;
    for (size_t i = begin; i < end; ++i) {
      const VertexBinding& b = binding_.vertices[i];
      if (b.status == BindStatus::rigid) {
        positions_[i] = rigid.apply(rest_positions_[i]);
        normals_[i] = rigid.rotation * rest_normals_[i];
        continue;
      }
      FootFrame f = foot_frame(patches[b.patch], b.u, b.v);
      glm::dvec3 p = f.position + b.offset.x * f.tangent + b.offset.y * f.bitangent + b.offset.z * f.normal;
      glm::dvec3 n = b.normal.x * f.tangent + b.normal.y * f.bitangent + b.normal.z * f.normal;
      if (b.weight < 1.0) {
        glm::dvec3 rigid_position = rigid.apply(rest_positions_[i]);
        glm::dvec3 rigid_normal = rigid.rotation * rest_normals_[i];
        p = rigid_position + b.weight * (p - rigid_position);
        n = glm::normalize(rigid_normal + b.weight * (n - rigid_normal));
      }
      positions_[i] = p;
      normals_[i] = n;
    }
  });
}

void BidsDeformer::texture_frames(std::span<const std::array<glm::dvec3, 2>> derivatives,
                                  const StrainOptions& options, std::vector<TextureStrain>& strains,
                                  std::vector<std::array<glm::dvec3, 2>>& axes) {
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
