#include "app/scene_surface.h"

#include <algorithm>

#include <fmt/format.h>

namespace facewarp {

Expected<SceneSurface> build_scene_surface(const Scene& scene, const SceneTopology& topology) {
  ControlMesh mesh = make_control_mesh(topology.topology);
  EdgeOffsets offsets;
  if (!scene.edge_offsets.empty()) {
    offsets.resize(mesh.edges.size());
    for (const auto& spec : scene.edge_offsets) {
      int from = scene.marker_index(spec.from), to = scene.marker_index(spec.to);
      auto found =
          std::find(mesh.edges.begin(), mesh.edges.end(), std::array<int, 2>{std::min(from, to), std::max(from, to)});
      if (found == mesh.edges.end())
        return Error{fmt::format("{}: edge offset {}–{}: the control topology has no such edge", scene.path.string(),
                                 spec.from, spec.to)};
      offsets[found - mesh.edges.begin()][from < to ? 0 : 1] = {spec.along, spec.across};
    }
  }
  SceneSurface result{ControlSurface(std::move(mesh)), std::move(offsets), {}};
  result.surface.update(topology.markers.positions, result.offsets);
  result.defect = measure_g1_defect(result.surface);
  return result;
}

Mesh tessellate(const ControlSurface& surface, int subdivisions, std::vector<glm::dvec3>* normals) {
  Mesh mesh;
  const int n = subdivisions;
  const auto& patches = surface.micro_patches();
  for (const auto& patch : patches) {
    int base = static_cast<int>(mesh.positions.size());
    auto index = [&](int i, int j) { return base + j * (n + 1) - j * (j - 1) / 2 + i; };  // i + j ≤ n
    std::vector<glm::dvec2> uv;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i + j <= n; ++i) {
        double u = double(i) / n, v = double(j) / n;
        PatchSample sample = evaluate(patch, u, v);
        mesh.positions.push_back(sample.position);
        if (normals) normals->push_back(sample.normal);
        uv.push_back({u, v});
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i + j < n; ++i) {
        std::array<std::array<int, 3>, 2> triangles = {
            {{index(i, j), index(i + 1, j), index(i, j + 1)}, {index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)}}};
        for (int k = 0; k < (i + j + 1 < n ? 2 : 1); ++k) {
          mesh.triangles.push_back(triangles[k]);
          mesh.triangle_polygon.push_back(mesh.polygon_count++);
          for (int corner : triangles[k]) mesh.corner_uvs.push_back(uv[corner - base]);
        }
      }
  }
  return mesh;
}

std::string tessellation_obj_text(const ControlSurface& surface, int subdivisions) {
  std::vector<glm::dvec3> normals;
  Mesh mesh = tessellate(surface, subdivisions, &normals);
  std::string text = fmt::format("# facewarp control surface: {} micro-patches, {} subdivisions\n",
                                 surface.micro_patches().size(), subdivisions);
  for (size_t k = 0; k < mesh.positions.size(); ++k) {
    const auto &p = mesh.positions[k], &n = normals[k];
    text += fmt::format("v {:.9g} {:.9g} {:.9g}\nvn {:.6f} {:.6f} {:.6f}\n", p.x, p.y, p.z, n.x, n.y, n.z);
  }
  for (const auto& t : mesh.triangles)
    text += fmt::format("f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  return text;
}

}  // namespace facewarp
