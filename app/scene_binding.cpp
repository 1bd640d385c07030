#include "app/scene_binding.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/mesh_picture.h"
#include "geometry/mesh_io.h"
#include "geometry/mesh_setup.h"

namespace facewarp {

std::vector<bool> region_mask(const Scene& scene, size_t vertex_count) {
  std::vector<bool> mask(vertex_count, scene.region.empty());
  for (const auto& [first, last] : scene.region)
    for (int v = first; v <= last && v < static_cast<int>(vertex_count); ++v) mask[v] = true;
  return mask;
}

std::optional<Error> region_error(const Scene& scene, size_t vertex_count) {
  for (const auto& [first, last] : scene.region)
    if (first < 0 || last >= static_cast<int>(vertex_count))
      return Error{fmt::format("{}: region: vertex {} is out of range (the mesh has {} vertices)",
                               scene.path.empty() ? std::string("scene") : scene.path.string(),
                               first < 0 ? first : last, vertex_count)};
  return std::nullopt;
}

std::array<glm::dvec2, 2> opening_chord(const Scene& scene, const SceneTopology& topology,
                                        const BoundarySpec& opening) {
  glm::dvec2 left = topology.topology.domain_points[scene.marker_index(opening.markers[0])], right = left;
  for (const auto& name : opening.markers) {
    glm::dvec2 p = topology.topology.domain_points[scene.marker_index(name)];
    if (p.x < left.x) left = p;
    if (p.x > right.x) right = p;
  }
  return {left, right};
}

std::vector<int> vertices_inside_mask(const Scene& scene, const Mesh& mesh, const SceneTopology& topology) {
  const BoundarySpec* mask = nullptr;
  for (const auto& b : scene.boundaries)
    if (b.kind == BoundaryKind::mask) mask = &b;
  if (!mask) return {};
  const Projection& projection = topology.projection;
  std::vector<glm::dvec2> polygon;
  for (const auto& name : mask->markers)
    polygon.push_back(projection.project(topology.markers.positions[scene.marker_index(name)]));
  // Only the mesh's pieces that the mask's markers lie on: a mouth's socket or teeth behind the lips, a
  // separate piece, are not the face even where they show through the opening.
  std::vector<int> piece_of(mesh.positions.size(), -1);
  const std::vector<MeshPiece> pieces = mesh_pieces(mesh, weld_uv_seams(mesh));
  for (size_t k = 0; k < pieces.size(); ++k)
    for (int v : pieces[k].vertices) piece_of[v] = static_cast<int>(k);
  std::vector<char> on_mask(pieces.size(), 0);
  for (const auto& name : mask->markers) {
    const SurfacePoint& point = topology.markers.points[scene.marker_index(name)];
    if (point.triangle >= 0 && point.triangle < static_cast<int>(mesh.triangles.size()))
      for (int v : mesh.triangles[point.triangle])
        if (piece_of[v] >= 0) on_mask[piece_of[v]] = 1;
  }
  std::vector<glm::dvec3> normals = vertex_normals(mesh);
  std::vector<int> inside;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    glm::dvec3 outward = mesh.positions[v] - projection.centre;
    if (piece_of[v] >= 0 && on_mask[piece_of[v]] && inside_polygon(polygon, projection.project(mesh.positions[v])) &&
        glm::dot(normals[v], projection.forward) > -0.5 &&
        glm::dot(outward, projection.forward) > -0.25 * glm::length(outward))
      inside.push_back(static_cast<int>(v));
  }
  return inside;
}

BindInput scene_bind_input(const Scene& scene, const Mesh& mesh, const SceneTopology& topology) {
  BindInput input;
  input.marker_points = topology.markers.points;
  input.on_opening.assign(topology.topology.vertex_count(), false);
  for (size_t k = 0; k < scene.boundaries.size(); ++k)
    if (is_opening(scene.boundaries[k].kind))
      for (int v : topology.topology.boundary_vertices[k]) input.on_opening[v] = true;
  if (!scene.region.empty()) input.region = region_mask(scene, mesh.positions.size());
  std::vector<std::vector<glm::dvec2>> loops;  // the openings' loops in the domain
  std::vector<const BoundarySpec*> loop_boundary;
  const auto& domain = topology.topology.domain_points;
  input.loop_side.assign(topology.topology.vertex_count(), 0);
  for (size_t k = 0; k < scene.boundaries.size(); ++k) {
    if (!is_opening(scene.boundaries[k].kind) || k >= topology.topology.boundary_vertices.size()) continue;
    const std::vector<int>& loop = topology.topology.boundary_vertices[k];
    if (loop.size() < 3) continue;
    // Its two sides, split at its leftmost and rightmost vertices.
    size_t left = 0, right = 0;
    for (size_t i = 0; i < loop.size(); ++i) {
      if (domain[loop[i]].x < domain[loop[left]].x) left = i;
      if (domain[loop[i]].x > domain[loop[right]].x) right = i;
    }
    const int first_side = 2 * static_cast<int>(loops.size()) + 1;
    for (size_t i = (left + 1) % loop.size(); i != right; i = (i + 1) % loop.size())
      input.loop_side[loop[i]] = first_side;
    for (size_t i = (right + 1) % loop.size(); i != left; i = (i + 1) % loop.size())
      input.loop_side[loop[i]] = first_side + 1;
    std::vector<glm::dvec2> polygon;
    for (int v : loop) polygon.push_back(domain[v]);
    loops.push_back(std::move(polygon));
    loop_boundary.push_back(&scene.boundaries[k]);
  }
  if (loops.empty()) return input;
  input.domain_positions.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) input.domain_positions.push_back(topology.projection.project(p));
  input.inside_opening.assign(mesh.positions.size(), false);
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    for (const auto& polygon : loops)
      if (inside_polygon(polygon, input.domain_positions[v])) input.inside_opening[v] = true;
  // The openings' chords keep the region growing from crossing between the lips or lids where the
  // mesh joins them. Where the region has a hole of its own inside the loop (its border runs there),
  // the mesh keeps them apart itself, and a chord would only cut a lip whose inner side curls past it.
  // The region's border edges (one triangle; UV seams welded), by their welded ends; the weld is handed
  // on to the binding.
  input.weld = weld_uv_seams(mesh);
  const WeldMap& weld = *input.weld;
  std::vector<uint64_t> edges;
  for (const auto& t : mesh.triangles) {
    if (!input.region.empty() && (!input.region[t[0]] || !input.region[t[1]] || !input.region[t[2]])) continue;
    for (int i = 0; i < 3; ++i) {
      auto [a, b] = std::minmax(weld.welded_of[t[i]], weld.welded_of[t[(i + 1) % 3]]);
      edges.push_back(uint64_t(a) << 32 | uint32_t(b));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<int> border_edges(loops.size(), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) {
      const glm::dvec2 &a = input.domain_positions[weld.first_of[edges[i] >> 32]],
                       &b = input.domain_positions[weld.first_of[edges[i] & 0xffffffffu]];
      for (size_t k = 0; k < loops.size(); ++k)
        border_edges[k] += inside_polygon(loops[k], a) && inside_polygon(loops[k], b);
    }
    i = j;
  }
  for (size_t k = 0; k < loops.size(); ++k)
    if (border_edges[k] < 3) input.barriers.push_back(opening_chord(scene, topology, *loop_boundary[k]));
  return input;
}

Expected<SceneBinding> build_scene_binding(const Scene& scene, const Mesh& mesh, const SceneTopology& topology,
                                           const SceneSurface& surface, const BindOptions& options,
                                           const Binding* previous, const ControlSurface* previous_surface) {
  for (const auto& [first, last] : scene.region)
    if (last >= static_cast<int>(mesh.positions.size()))
      return Error{fmt::format("{}: region [{}, {}] goes beyond the mesh's {} vertices", scene.path.string(), first,
                               last, mesh.positions.size())};
  BindInput input = scene_bind_input(scene, mesh, topology);
  input.previous = previous;
  input.previous_surface = previous_surface;
  auto start = std::chrono::steady_clock::now();
  SceneBinding result{bind(mesh, surface.surface, input, options), 0.0};
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string binding_report_json(const SceneBinding& scene_binding, const Mesh& mesh,
                                const std::vector<int>& beyond_medial_surface) {
  const Binding& binding = scene_binding.binding;
  nlohmann::json singular = nlohmann::json::array(), outside = nlohmann::json::array();
  double max_height = 0.0, sum_height = 0.0;
  int heights = 0;
  for (size_t v = 0; v < binding.vertices.size(); ++v) {
    const auto& b = binding.vertices[v];
    if (b.status == BindStatus::singular) singular.push_back(v);
    if (b.status == BindStatus::outside) outside.push_back(v);
    if (b.status == BindStatus::bound || b.status == BindStatus::singular) {
      max_height = std::max(max_height, std::abs(b.offset.z));
      sum_height += std::abs(b.offset.z);
      ++heights;
    }
  }
  nlohmann::json report = {{"vertices", mesh.positions.size()},
                           {"bind_seconds", scene_binding.seconds},
                           {"counts",
                            {{"bound", binding.counts[0]},
                             {"outside", binding.counts[1]},
                             {"singular", binding.counts[2]},
                             {"rigid", binding.counts[3]}}},
                           {"height", {{"max", max_height}, {"mean", heights ? sum_height / heights : 0.0}}},
                           {"singular_vertices", singular},
                           {"outside_vertices", outside},
                           {"folded_triangles", binding.folded_triangles},
                           {"beyond_medial_surface", beyond_medial_surface}};
  // "format" and "version" first, then the figures.
  nlohmann::ordered_json document = {{"format", "facewarp-bind-report"}, {"version", 1}};
  for (const auto& [key, value] : report.items()) document[key] = value;
  return document.dump(2) + "\n";
}

namespace {

double largest_height(const Binding& binding) {
  double max_height = 1e-12;
  for (const auto& b : binding.vertices)
    if (b.status == BindStatus::bound) max_height = std::max(max_height, std::abs(b.offset.z));
  return max_height;
}

std::array<int, 3> status_colour(const VertexBinding& b, double max_height) {
  switch (b.status) {
    case BindStatus::outside:
      return {230, 40, 230};
    case BindStatus::singular:
      return {240, 20, 20};
    case BindStatus::rigid:
      return {150, 150, 150};
    case BindStatus::bound:
      break;
  }
  double t = std::sqrt(std::abs(b.offset.z) / max_height);
  return {static_cast<int>(20 + 230 * t), static_cast<int>(30 + 200 * t), static_cast<int>(140 * (1 - t))};
}

}  // namespace

std::vector<std::array<int, 3>> binding_colours(const Binding& binding) {
  double max_height = largest_height(binding);
  std::vector<std::array<int, 3>> colours;
  colours.reserve(binding.vertices.size());
  for (const auto& b : binding.vertices) colours.push_back(status_colour(b, max_height));
  return colours;
}

std::vector<std::pair<std::string, std::array<int, 3>>> binding_legend(const Binding& binding) {
  const double max_height = largest_height(binding);
  return {{"bound, |h| = 0", status_colour({.offset = {0, 0, 0}, .status = BindStatus::bound}, 1.0)},
          {fmt::format("bound, |h| = {:.3g}", max_height),
           status_colour({.offset = {0, 0, max_height}, .status = BindStatus::bound}, max_height)},
          {"outside the coverage", status_colour({.status = BindStatus::outside}, 1.0)},
          {"singular", status_colour({.status = BindStatus::singular}, 1.0)},
          {"rigid", status_colour({.status = BindStatus::rigid}, 1.0)}};
}

Expected<bool> save_binding_picture(const std::filesystem::path& path, const Binding& binding, const Mesh& mesh,
                                    const SceneTopology& topology) {
  std::vector<std::array<int, 3>> colours = binding_colours(binding);
  MeshView view{topology.projection.right,
                topology.projection.up,
                topology.projection.forward,
                1024,
                fmt::format("binding: {} bound, {} outside, {} singular, {} rigid", binding.counts[0],
                            binding.counts[1], binding.counts[2], binding.counts[3]),
                binding_legend(binding)};
  return save_mesh_picture(path, mesh, colours, view);
}

std::string binding_colored_ply(const Binding& binding, const Mesh& mesh) {
  const double max_height = largest_height(binding);
  std::vector<std::array<uint8_t, 3>> colours;
  std::vector<double> height, status;
  for (const auto& b : binding.vertices) {
    const auto [r, g, bl] = status_colour(b, max_height);
    colours.push_back({static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(bl)});
    height.push_back(b.offset.z);
    status.push_back(static_cast<double>(static_cast<int>(b.status)));
  }
  std::vector<std::vector<int>> faces;
  for (const auto& t : mesh.triangles) faces.push_back({t[0], t[1], t[2]});
  return ply_bytes({.positions = mesh.positions,
                    .colours = colours,
                    .values = {{"height", height}, {"status", status}},
                    .faces = faces,
                    .comment = "facewarp binding: colour = status, |h| for bound vertices"});
}

}  // namespace facewarp

namespace facewarp {

std::string medial_surface_ply(const MedialSurface& medial) {
  std::vector<glm::dvec3> poles;
  std::vector<std::array<uint8_t, 3>> colours;
  std::vector<double> radii;
  for (size_t k = 0; k < medial.samples.size(); ++k)
    for (bool above : {true, false}) {
      const double radius = above ? medial.radius_above[k] : medial.radius_below[k];
      if (!std::isfinite(radius)) continue;
      poles.push_back(above ? medial.pole_above[k] : medial.pole_below[k]);
      colours.push_back(above ? std::array<uint8_t, 3>{240, 140, 20} : std::array<uint8_t, 3>{40, 90, 230});
      radii.push_back(radius);
    }
  PlyContent ply;
  ply.positions = poles;
  ply.colours = colours;
  ply.values = {{"radius", radii}};
  ply.comment = "facewarp medial-surface approximation (Voronoi poles)";
  return ply_bytes(ply);
}

}  // namespace facewarp
