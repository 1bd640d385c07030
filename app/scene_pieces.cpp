#include "app/scene_pieces.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <glm/geometric.hpp>

#include "app/scene_binding.h"
#include "geometry/mesh_setup.h"

namespace facewarp {
namespace {

// Sorted vertex indices as [first, last] ranges.
std::vector<std::array<int, 2>> as_ranges(std::vector<int> vertices) {
  std::sort(vertices.begin(), vertices.end());
  std::vector<std::array<int, 2>> ranges;
  for (int v : vertices) {
    if (!ranges.empty() && ranges.back()[1] + 1 == v)
      ranges.back()[1] = v;
    else
      ranges.push_back({v, v});
  }
  return ranges;
}

}  // namespace

Expected<std::vector<int>> piece_vertices(const PieceSpec& piece, size_t vertex_count,
                                          std::span<const VertexGroup> groups) {
  const int n = static_cast<int>(vertex_count);
  std::vector<int> vertices;
  for (const auto& range : piece.vertices) {
    if (range[1] >= n)
      return Error{fmt::format("piece '{}': vertices [{}, {}] reach past the mesh's {} vertices", piece.name, range[0],
                               range[1], n)};
    for (int v = range[0]; v <= range[1]; ++v) vertices.push_back(v);
  }
  for (const auto& group : piece.groups) {
    auto in_group = std::find_if(groups.begin(), groups.end(), [&](const VertexGroup& g) { return g.name == group; });
    if (in_group == groups.end()) {
      std::vector<std::string> names;
      for (const VertexGroup& g : groups) names.push_back(g.name);
      return Error{names.empty()
                       ? fmt::format("piece '{}' names group '{}', but the mesh file names no groups (OBJ o, g or "
                                     "usemtl lines)",
                                     piece.name, group)
                       : fmt::format("piece '{}' names group '{}', which the mesh file does not have (it has: {})",
                                     piece.name, group, fmt::join(names, ", "))};
    }
    vertices.insert(vertices.end(), in_group->vertices.begin(), in_group->vertices.end());
  }
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  return vertices;
}

Expected<std::vector<int>> piece_vertices(const PieceSpec& piece, const Mesh& mesh) {
  return piece_vertices(piece, mesh.positions.size(), vertex_groups(mesh));
}

PieceSuggestion suggest_pieces(const Scene& scene, const Mesh& mesh, const SceneTopology& topology) {
  PieceSuggestion suggestion;
  const glm::dvec3 up = glm::dvec3(scene.axes.up);
  const auto& positions = topology.markers.positions;
  const int marker_count = static_cast<int>(positions.size());
  auto height = [&](const glm::dvec3& p) { return glm::dot(p, up); };

  // The openings' loops: centres, and the mouth's lowest and the eyes' lowest marker.
  struct Loop {
    std::string name;
    BoundaryKind kind;
    glm::dvec3 centre{0.0};
    double width = 0.0;  // the largest distance between two of its markers
  };
  std::vector<Loop> loops;
  std::vector<char> on_eye(marker_count, 0);
  double mouth_low = INFINITY, eye_low = INFINITY, mouth_height = 0.0;
  for (const BoundarySpec& boundary : scene.boundaries) {
    if (boundary.kind != BoundaryKind::mouth && boundary.kind != BoundaryKind::eye) continue;
    Loop loop{boundary.name, boundary.kind};
    int count = 0;
    for (const auto& name : boundary.markers) {
      int m = scene.marker_index(name);
      if (m < 0 || m >= marker_count) continue;
      loop.centre += positions[m];
      ++count;
      if (boundary.kind == BoundaryKind::mouth) mouth_low = std::min(mouth_low, height(positions[m]));
      if (boundary.kind == BoundaryKind::eye) {
        eye_low = std::min(eye_low, height(positions[m]));
        on_eye[m] = 1;
      }
    }
    if (count == 0) continue;
    loop.centre /= count;
    for (const auto& a : boundary.markers)
      for (const auto& b : boundary.markers) {
        int i = scene.marker_index(a), j = scene.marker_index(b);
        if (i >= 0 && j >= 0 && i < marker_count && j < marker_count)
          loop.width = std::max(loop.width, glm::distance(positions[i], positions[j]));
      }
    if (boundary.kind == BoundaryKind::mouth) mouth_height = height(loop.centre);
    loops.push_back(loop);
  }
  const bool has_mouth = std::isfinite(mouth_low);
  MotionSpec jaw{"jaw", {}}, head{"head", {}};
  // The head's: above the eyes and away from them (the lids and brows move on their own).
  auto away_from_eyes = [&](const glm::dvec3& p) {
    for (const Loop& loop : loops)
      if (loop.kind == BoundaryKind::eye && glm::distance(p, loop.centre) < 1.2 * loop.width) return false;
    return true;
  };
  for (int m = 0; m < marker_count; ++m) {
    if (has_mouth && height(positions[m]) < mouth_low) jaw.markers.push_back(scene.markers[m].name);
    if (std::isfinite(eye_low) && height(positions[m]) > eye_low && !on_eye[m] && away_from_eyes(positions[m]))
      head.markers.push_back(scene.markers[m].name);
  }
  const bool with_jaw = jaw.markers.size() >= 3, own_head = head.markers.size() >= 3;
  if (own_head) {
    suggestion.motions.push_back(head);
    suggestion.reasons.push_back(fmt::format(
        "motion 'head': the {} markers above the eyes and away from the lids and brows, which the jaw does not move",
        head.markers.size()));
  }
  if (with_jaw) {
    suggestion.motions.push_back(jaw);
    suggestion.reasons.push_back(fmt::format("motion 'jaw': the {} markers below the mouth loop", jaw.markers.size()));
  }

  // The skin: the region's pieces that carry a marker.
  const int n = static_cast<int>(mesh.positions.size());
  const std::vector<bool> region = region_mask(scene, mesh.positions.size());
  const std::vector<MeshPiece> pieces = mesh_pieces(mesh, weld_uv_seams(mesh));
  std::vector<int> piece_of(n, -1);
  for (size_t p = 0; p < pieces.size(); ++p)
    for (int v : pieces[p].vertices) piece_of[v] = static_cast<int>(p);
  std::vector<char> skin_piece(pieces.size(), 0);
  for (const auto& point : topology.markers.points)
    if (point.triangle >= 0 && point.triangle < static_cast<int>(mesh.triangles.size())) {
      int v = mesh.triangles[point.triangle][0];
      if (region[v] && piece_of[v] >= 0) skin_piece[piece_of[v]] = 1;
    }
  // Welded places the skin's region covers, for pieces that touch it without sharing vertices.
  const WeldMap weld = weld_coincident_vertices(mesh);
  std::vector<char> skin_place(weld.welded_count(), 0);
  for (int v = 0; v < n; ++v)
    if (region[v] && piece_of[v] >= 0 && skin_piece[piece_of[v]]) skin_place[weld.welded_of[v]] = 1;

  // The mesh file's named groups (objects, groups, materials): each vertex is suggested under the name of
  // the smallest group it is in (a tooth's material before its head's object), so that the suggestion
  // reads as the modeller named the parts, a piece of the mesh spanning two groups split between them.
  const std::vector<VertexGroup> file_groups = vertex_groups(mesh);
  std::vector<int> file_group_of(mesh.positions.size(), -1);
  if (file_groups.size() <= 256)
    for (size_t g = 0; g < file_groups.size(); ++g)
      for (int v : file_groups[g].vertices) {
        int& of = file_group_of[v];
        if (of < 0 || file_groups[g].vertices.size() < file_groups[of].vertices.size()) of = static_cast<int>(g);
      }

  struct Group {
    std::string name;
    PieceMotion::Kind kind;
    std::vector<std::string> motions;
    int file_group = -1;
    std::vector<int> vertices;
    int pieces = 0;
  };
  const std::array<Group, 4> kinds = {
      Group{"joined to the skin", PieceMotion::Kind::deformer, {"head"}, -1, {}, 0},
      Group{"with the head", PieceMotion::Kind::rigid, {"head"}, -1, {}, 0},
      Group{"with the jaw", PieceMotion::Kind::rigid, {"jaw"}, -1, {}, 0},
      Group{"between the jaw and the head", PieceMotion::Kind::blend, {"jaw", "head"}, -1, {}, 0}};
  std::vector<Group> groups;
  auto add = [&](size_t kind, const std::vector<int>& vertices) {
    std::map<int, std::vector<int>> by_file_group;
    for (int v : vertices) by_file_group[file_group_of[v]].push_back(v);
    for (const auto& [file_group, part] : by_file_group) {
      auto found = std::find_if(groups.begin(), groups.end(), [&](const Group& group) {
        return group.kind == kinds[kind].kind && group.motions == kinds[kind].motions && group.file_group == file_group;
      });
      if (found == groups.end()) {
        groups.push_back(kinds[kind]);
        groups.back().file_group = file_group;
        found = groups.end() - 1;
      }
      found->vertices.insert(found->vertices.end(), part.begin(), part.end());
      ++found->pieces;
    }
  };
  for (size_t p = 0; p < pieces.size(); ++p) {
    const MeshPiece& piece = pieces[p];
    std::vector<int> outside;
    for (int v : piece.vertices)
      if (!skin_piece[p] || !region[v]) outside.push_back(v);
    if (outside.empty()) continue;
    if (skin_piece[p]) {  // the skin beyond the region: joined to it along the region's border
      add(0, outside);
      continue;
    }
    if (std::any_of(piece.vertices.begin(), piece.vertices.end(),
                    [&](int v) { return skin_place[weld.welded_of[v]]; })) {
      add(0, outside);
      continue;
    }
    // Where it is: the nearest opening to its centre.
    const glm::dvec3 centre = 0.5 * (piece.lo + piece.hi);
    const Loop* nearest = nullptr;
    for (const Loop& loop : loops)
      if (!nearest || glm::distance(centre, loop.centre) < glm::distance(centre, nearest->centre)) nearest = &loop;
    int group = 1;
    if (nearest && nearest->kind == BoundaryKind::mouth && with_jaw) {
      double lo = INFINITY, hi = -INFINITY;
      for (int v : piece.vertices) {
        lo = std::min(lo, height(mesh.positions[v]));
        hi = std::max(hi, height(mesh.positions[v]));
      }
      const double span = std::max(hi - lo, 1e-12);
      if (mouth_height - lo > 0.35 * span && hi - mouth_height > 0.35 * span)
        group = 3;
      else
        group = 0.5 * (lo + hi) < mouth_height ? 2 : 1;
    }
    add(static_cast<size_t>(group), piece.vertices);
  }
  // In the order of the motions (the skin, the head, the jaw, the blend), each motion's unnamed part first.
  std::stable_sort(groups.begin(), groups.end(), [&](const Group& a, const Group& b) {
    auto rank = [&](const Group& g) {
      for (size_t k = 0; k < kinds.size(); ++k)
        if (g.kind == kinds[k].kind && g.motions == kinds[k].motions) return static_cast<int>(k);
      return 4;
    };
    return std::pair(rank(a), a.file_group) < std::pair(rank(b), b.file_group);
  });
  for (Group& group : groups) {
    if (group.file_group < 0) continue;
    const std::string& file_group = file_groups[group.file_group].name;
    const bool shared = std::count_if(groups.begin(), groups.end(),
                                      [&](const Group& g) { return g.file_group == group.file_group; }) > 1;
    group.name = shared ? fmt::format("{} ({})", file_group, group.name) : file_group;
  }
  for (size_t g = 0; g < groups.size(); ++g)  // a file's group may be called as another piece is
    for (int k = 2; std::any_of(groups.begin(), groups.begin() + static_cast<long>(g),
                                [&](const Group& other) { return other.name == groups[g].name; });
         ++k)
      groups[g].name = fmt::format("{} {}", groups[g].name, k);
  for (const Group& group : groups) {
    PieceSpec spec;
    spec.name = group.name;
    std::vector<int> vertices = group.vertices;
    std::sort(vertices.begin(), vertices.end());
    if (group.file_group >= 0 && vertices == file_groups[group.file_group].vertices)
      spec.groups = {file_groups[group.file_group].name};  // the whole group: by its name
    else
      spec.vertices = as_ranges(group.vertices);
    spec.kind = group.kind;
    spec.motions = group.motions;
    suggestion.pieces.push_back(spec);
    const char* why = group.kind == PieceMotion::Kind::deformer ? "they meet the skin: they follow the deformer"
                      : group.kind == PieceMotion::Kind::blend  ? "they span the mouth: a blend of the jaw and the head"
                      : group.motions[0] == "jaw"               ? "below the mouth: rigid with the jaw"
                                                                : "rigid with the head";
    suggestion.reasons.push_back(fmt::format("piece '{}': {} piece{} of the mesh ({} vertices); {}", group.name,
                                             group.pieces, group.pieces == 1 ? "" : "s", group.vertices.size(), why));
  }
  return suggestion;
}

}  // namespace facewarp
