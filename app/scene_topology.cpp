#include "app/scene_topology.h"

#include <fmt/format.h>
#include <glm/geometric.hpp>

namespace facewarp {
namespace {

Projection fit_scene_projection(const Scene& scene, const MarkerSet& markers, SceneTopology& result) {
  ProjectionFitInput input{markers.positions, markers.normals, markers.mirror_pairs};
  if (scene.projection == ProjectionChoice::automatic) {
    auto fitted = fit_auto_projection(input);
    if (!fitted) throw DataError(fitted.error().message);
    for (const auto& [type, candidate] : fitted->candidates)
      result.projection_report.push_back(
          candidate ? candidate->describe()
                    : fmt::format("{} projection: {}", to_string(type), candidate.error().message));
    result.projection_report.push_back(
        fmt::format("auto: chose {} (least distortion)", to_string(fitted->chosen.type)));
    return fitted->chosen;
  }
  ProjectionType type = scene.projection == ProjectionChoice::cylindrical   ? ProjectionType::cylindrical
                        : scene.projection == ProjectionChoice::ellipsoidal ? ProjectionType::ellipsoidal
                                                                            : ProjectionType::planar;
  auto fitted = fit_projection(type, input);
  if (!fitted) throw DataError(fitted.error().message);
  result.projection_report.push_back(fitted->describe());
  return *fitted;
}

SceneTopology build_or_throw(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh) {
  SceneTopology result;
  auto placed = place_markers(scene, mesh, bvh);
  if (!placed) throw DataError(placed.error().message);
  result.markers = std::move(*placed);
  result.warnings = result.markers.warnings;
  result.projection = fit_scene_projection(scene, result.markers, result);

  TopologyInput input;
  for (const auto& p : result.markers.positions) input.points.push_back(result.projection.project(p));
  input.names = result.markers.names;
  input.mode = scene.topology_mode;
  for (const auto& spec : scene.boundaries) {
    TopologyBoundary boundary{spec.name, spec.kind, {}};
    for (const auto& name : spec.markers) boundary.markers.push_back(scene.marker_index(name));
    input.boundaries.push_back(boundary);
  }
  if (scene.mirror) {
    input.mirror = true;
    input.partner.assign(input.points.size(), -1);
    input.mirror_left.assign(input.points.size(), false);
    for (const auto& spec : scene.boundaries)
      if (spec.kind == BoundaryKind::midline)
        for (const auto& name : spec.markers) input.partner[scene.marker_index(name)] = scene.marker_index(name);
    for (auto [l, r] : result.markers.mirror_pairs) {
      input.partner[l] = r;
      input.partner[r] = l;
      input.mirror_left[l] = true;
    }
  }
  auto topology = build_control_topology(input);
  if (!topology) throw DataError(topology.error().message);
  result.topology = std::move(*topology);
  for (auto& warning : result.topology.warnings) result.warnings.push_back(warning);

  result.positions = result.markers.positions;
  for (const auto& s : result.topology.steiner)
    result.positions.push_back((1.0 - s.t) * result.positions[s.a] + s.t * result.positions[s.b]);

  // The domain is set up so that counter-clockwise triangles face outwards; compare with the mesh.
  int against = 0;
  for (const auto& t : result.topology.triangles) {
    glm::dvec3 n =
        glm::cross(result.positions[t[1]] - result.positions[t[0]], result.positions[t[2]] - result.positions[t[0]]);
    glm::dvec3 surface(0.0);
    for (int v : t)
      if (v < static_cast<int>(result.markers.size())) surface += result.markers.normals[v];
    if (glm::dot(n, surface) < 0.0) ++against;
  }
  if (against > 0)
    result.warnings.push_back(
        fmt::format("{} of {} control triangles face against the mesh normals (folds in the "
                    "projection, or a mesh with inward normals)",
                    against, result.topology.triangles.size()));
  return result;
}

}  // namespace

Expected<SceneTopology> build_scene_topology(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh) {
  auto result = catch_data_errors([&] { return build_or_throw(scene, mesh, bvh); });
  if (!result) return Error{scene.path.string() + ": " + result.error().message};
  return result;
}

std::string control_obj_text(const SceneTopology& topology) {
  std::string text =
      fmt::format("# facewarp control polyhedron: {} markers, {} inserted points, {} triangles\n",
                  topology.topology.marker_count, topology.topology.steiner.size(), topology.topology.triangles.size());
  for (const auto& p : topology.positions) text += fmt::format("v {:.9g} {:.9g} {:.9g}\n", p.x, p.y, p.z);
  for (const auto& t : topology.topology.triangles) text += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  return text;
}

}  // namespace facewarp
