// Unit guess, welding, pieces and boundary loops of an imported mesh.

#include "geometry/mesh_setup.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "geometry/disjoint_sets.h"

namespace facewarp {

const char* to_string(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::mm:
      return "mm";
    case LengthUnit::cm:
      return "cm";
    case LengthUnit::m:
      return "m";
    case LengthUnit::inch:
      return "in";
  }
  return "?";
}

std::optional<LengthUnit> parse_length_unit(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (lower == "mm") return LengthUnit::mm;
  if (lower == "cm") return LengthUnit::cm;
  if (lower == "m") return LengthUnit::m;
  if (lower == "in" || lower == "inch") return LengthUnit::inch;
  return std::nullopt;
}

double centimetres_per_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::mm:
      return 0.1;
    case LengthUnit::cm:
      return 1.0;
    case LengthUnit::m:
      return 100.0;
    case LengthUnit::inch:
      return 2.54;
  }
  return 1.0;
}

UnitsGuess guess_units(const Mesh& mesh) {
  constexpr double kHeadHeightCm = 25.0;
  UnitsGuess guess;
  if (!mesh.positions.empty()) {
    glm::dvec3 lo = mesh.positions[0], hi = mesh.positions[0];
    for (const glm::dvec3& p : mesh.positions) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    glm::dvec3 extent = hi - lo;
    guess.height = std::max({extent.x, extent.y, extent.z});
  }
  if (!(guess.height > 0.0) || !std::isfinite(guess.height)) {
    guess.explanation = fmt::format("the mesh has no extent, so its units cannot be told; assuming cm");
    guess.plausible = false;
    return guess;
  }
  double best = INFINITY;
  for (LengthUnit unit : {LengthUnit::mm, LengthUnit::cm, LengthUnit::m, LengthUnit::inch}) {
    double distance = std::abs(std::log(guess.height * centimetres_per_unit(unit) / kHeadHeightCm));
    if (distance < best) {
      best = distance;
      guess.unit = unit;
    }
  }
  guess.height_cm = guess.height * centimetres_per_unit(guess.unit);
  guess.plausible = guess.height_cm >= 12.0 && guess.height_cm <= 60.0;
  guess.explanation =
      guess.plausible
          ? fmt::format("the head is {:.4g} units tall: {:.1f} cm if the units are {} (a head is 20-30 cm tall)",
                        guess.height, guess.height_cm, to_string(guess.unit))
          : fmt::format(
                "the head is {:.4g} units tall: {:.1f} cm if the units are {}, and no unit makes it a "
                "head's size (20-30 cm, a bust up to 60): give its height, or place the template and its "
                "landmarks will set the scale",
                guess.height, guess.height_cm, to_string(guess.unit));
  return guess;
}

namespace {

using Cell = std::array<std::int64_t, 3>;

struct CellHash {
  size_t operator()(const Cell& cell) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::int64_t c : cell) h = (h ^ static_cast<std::uint64_t>(c)) * 1099511628211ull;
    return static_cast<size_t>(h);
  }
};

std::int64_t exact_key(double x) {
  return std::bit_cast<std::int64_t>(x == 0.0 ? 0.0 : x);  // -0 and +0 are one position
}

}  // namespace

WeldMap weld_coincident_vertices(const Mesh& mesh, double tolerance_fraction) {
  const double tolerance = tolerance_fraction * mesh.bounding_diagonal();
  const bool exact = !(tolerance > 0.0) || !std::isfinite(tolerance);
  WeldMap weld;
  weld.welded_of.resize(mesh.positions.size());
  // Welded vertices by the cell of their first position, chained through `next`. A cell is 16 tolerances
  // wide, so a match lies in the position's own cell or, when the position is within the tolerance of a
  // cell face, across that face: on average about 1.2 cells are probed.
  const double width = 16.0 * tolerance;
  std::unordered_map<Cell, int, CellHash> head;
  head.reserve(mesh.positions.size());
  std::vector<int> next;
  next.reserve(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const glm::dvec3& p = mesh.positions[v];
    int found = -1;
    Cell cell;
    if (exact) {
      cell = {exact_key(p.x), exact_key(p.y), exact_key(p.z)};
      if (auto it = head.find(cell); it != head.end()) found = it->second;
    } else {
      std::array<int, 3> low, high;  // neighbour offsets to probe per axis
      for (int k = 0; k < 3; ++k) {
        const double scaled = p[k] / width, floor = std::floor(scaled);
        cell[k] = static_cast<std::int64_t>(floor);
        const double within = (scaled - floor) * width;
        low[k] = within < tolerance ? -1 : 0;
        high[k] = within > width - tolerance ? 1 : 0;
      }
      for (int dx = low[0]; dx <= high[0] && found < 0; ++dx)
        for (int dy = low[1]; dy <= high[1] && found < 0; ++dy)
          for (int dz = low[2]; dz <= high[2] && found < 0; ++dz) {
            auto it = head.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
            if (it == head.end()) continue;
            for (int w = it->second; w >= 0; w = next[w])
              if (glm::length(mesh.positions[weld.first_of[w]] - p) < tolerance) {
                found = w;
                break;
              }
          }
    }
    if (found < 0) {
      found = weld.welded_count();
      weld.first_of.push_back(static_cast<int>(v));
      auto [it, inserted] = head.try_emplace(cell, found);
      next.push_back(inserted ? -1 : it->second);
      it->second = found;
    }
    weld.welded_of[v] = found;
  }
  return weld;
}

namespace {

// A welding from a union-find forest over file vertices whose roots are the lowest vertex of each set.
WeldMap weld_from_sets(std::vector<int>& parent) {
  WeldMap weld;
  weld.welded_of.resize(parent.size());
  std::vector<int> welded_of_root(parent.size(), -1);
  for (size_t v = 0; v < parent.size(); ++v) {
    int root = find_root(parent, static_cast<int>(v));
    if (welded_of_root[root] < 0) {
      welded_of_root[root] = weld.welded_count();
      weld.first_of.push_back(static_cast<int>(v));
    }
    weld.welded_of[v] = welded_of_root[root];
  }
  return weld;
}

}  // namespace

WeldMap weld_uv_seams(const Mesh& mesh, double tolerance_fraction) {
  std::vector<int> parent(mesh.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  if (!mesh.has_uvs()) return weld_from_sets(parent);
  const WeldMap coincident = weld_coincident_vertices(mesh, tolerance_fraction);
  // Boundary edges of the file's topology (edges of one triangle): every edge use bucketed by its lower
  // vertex, a use whose upper vertex is alone in its bucket is a boundary edge.
  struct EdgeUse {
    int upper = -1, triangle = -1, corner = -1;
  };
  const size_t n = mesh.positions.size();
  std::vector<int> start(n + 1, 0);
  for (const auto& tri : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++start[std::min(tri[i], tri[(i + 1) % 3]) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<EdgeUse> edge_uses(static_cast<size_t>(start[n]));
  {
    std::vector<int> next(start.begin(), start.end() - 1);
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      for (int i = 0; i < 3; ++i) {
        auto [a, b] = std::minmax(mesh.triangles[t][i], mesh.triangles[t][(i + 1) % 3]);
        edge_uses[next[a]++] = {b, static_cast<int>(t), i};
      }
  }
  std::unordered_map<std::uint64_t, std::vector<const EdgeUse*>> boundary_by_place;
  for (size_t a = 0; a < n; ++a)
    for (int u = start[a]; u < start[a + 1]; ++u) {
      const int b = edge_uses[u].upper;
      int count = 0;
      for (int w = start[a]; w < start[a + 1]; ++w) count += edge_uses[w].upper == b;
      if (count != 1) continue;
      const EdgeUse& use = edge_uses[u];
      const auto& tri = mesh.triangles[use.triangle];
      int p = coincident.welded_of[tri[use.corner]], q = coincident.welded_of[tri[(use.corner + 1) % 3]];
      if (p != q) boundary_by_place[edge_key(p, q)].push_back(&use);
    }
  for (const auto& [place, uses] : boundary_by_place) {
    if (uses.size() != 2) continue;  // a border, or a non-manifold place: nothing to weld
    const EdgeUse& e = *uses[0];
    const EdgeUse& f = *uses[1];
    const int ea = mesh.triangles[e.triangle][e.corner], eb = mesh.triangles[e.triangle][(e.corner + 1) % 3];
    const int fa = mesh.triangles[f.triangle][f.corner], fb = mesh.triangles[f.triangle][(f.corner + 1) % 3];
    if (coincident.welded_of[ea] != coincident.welded_of[fb]) continue;  // the same way round: not a seam
    const glm::dvec2 uv_ea = mesh.corner_uvs[3 * e.triangle + e.corner];
    const glm::dvec2 uv_eb = mesh.corner_uvs[3 * e.triangle + (e.corner + 1) % 3];
    const glm::dvec2 uv_fa = mesh.corner_uvs[3 * f.triangle + f.corner];
    const glm::dvec2 uv_fb = mesh.corner_uvs[3 * f.triangle + (f.corner + 1) % 3];
    if (uv_ea == uv_fb && uv_eb == uv_fa) continue;  // a slit
    join(parent, ea, fb);
    join(parent, eb, fa);
  }
  return weld_from_sets(parent);
}

Mesh welded_mesh(const Mesh& mesh, const WeldMap& weld) {
  Mesh welded;
  welded.positions.reserve(weld.first_of.size());
  for (int v : weld.first_of) welded.positions.push_back(mesh.positions[v]);
  std::vector<int> polygon_index(static_cast<size_t>(std::max(mesh.polygon_count, 0)), -1);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    std::array<int, 3> tri;
    for (int i = 0; i < 3; ++i) tri[i] = weld.welded_of[mesh.triangles[t][i]];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) continue;
    welded.triangles.push_back(tri);
    if (mesh.has_uvs())
      for (int i = 0; i < 3; ++i) welded.corner_uvs.push_back(mesh.corner_uvs[3 * t + i]);
    if (t < mesh.triangle_polygon.size()) {
      int polygon = mesh.triangle_polygon[t];
      if (polygon >= static_cast<int>(polygon_index.size())) polygon_index.resize(polygon + 1, -1);
      if (polygon_index[polygon] < 0) polygon_index[polygon] = welded.polygon_count++;
      welded.triangle_polygon.push_back(polygon_index[polygon]);
    }
  }
  if (mesh.triangle_polygon.empty()) welded.polygon_count = static_cast<int>(welded.triangles.size());
  if (mesh.triangle_polygon.empty() && !mesh.triangles.empty())
    for (size_t t = 0; t < welded.triangles.size(); ++t) welded.triangle_polygon.push_back(static_cast<int>(t));
  return welded;
}

std::vector<MeshPiece> mesh_pieces(const Mesh& mesh, const WeldMap& weld) {
  const Mesh welded = welded_mesh(mesh, weld);
  const int count = weld.welded_count();
  std::vector<int> parent(count);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> used(count, 0);
  for (const auto& tri : welded.triangles)
    for (int i = 0; i < 3; ++i) {
      used[tri[i]] = 1;
      join(parent, tri[i], tri[(i + 1) % 3]);
    }
  // Pieces numbered in the order of their lowest file vertex (file order visits welded vertices in order).
  std::vector<int> piece_of_root(count, -1);
  std::vector<MeshPiece> pieces;
  for (size_t v = 0; v < weld.welded_of.size(); ++v) {
    int w = weld.welded_of[v];
    if (!used[w]) continue;
    int root = find_root(parent, w);
    if (piece_of_root[root] < 0) {
      piece_of_root[root] = static_cast<int>(pieces.size());
      pieces.emplace_back();
      pieces.back().lo = pieces.back().hi = mesh.positions[v];
    }
    MeshPiece& piece = pieces[piece_of_root[root]];
    piece.vertices.push_back(static_cast<int>(v));
    piece.lo = glm::min(piece.lo, mesh.positions[v]);
    piece.hi = glm::max(piece.hi, mesh.positions[v]);
  }
  for (const auto& tri : welded.triangles) ++pieces[piece_of_root[find_root(parent, tri[0])]].triangle_count;
  for (const auto& loop : boundary_loops(welded))
    ++pieces[piece_of_root[find_root(parent, loop.front())]].boundary_loops;
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const MeshPiece& a, const MeshPiece& b) { return a.vertices.size() > b.vertices.size(); });
  return pieces;
}

std::vector<std::vector<int>> boundary_loops(const Mesh& welded) {
  // Undirected edges with their use count and the direction of their first use.
  struct EdgeUse {
    int count = 0;
    int from = -1, to = -1;
  };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  auto key = edge_key;
  for (const auto& tri : welded.triangles)
    for (int i = 0; i < 3; ++i) {
      EdgeUse& use = edges[key(tri[i], tri[(i + 1) % 3])];
      if (use.count++ == 0) {
        use.from = tri[i];
        use.to = tri[(i + 1) % 3];
      }
    }
  // Boundary half-edges leaving each vertex, in a deterministic order.
  std::vector<std::pair<int, int>> boundary;
  for (const auto& [unused, use] : edges)
    if (use.count == 1) boundary.emplace_back(use.from, use.to);
  std::sort(boundary.begin(), boundary.end());
  std::unordered_map<int, std::vector<int>> outgoing;  // vertex → indices into boundary
  for (size_t e = 0; e < boundary.size(); ++e) outgoing[boundary[e].first].push_back(static_cast<int>(e));

  std::vector<char> taken(boundary.size(), 0);
  std::vector<std::vector<int>> loops;
  for (size_t start = 0; start < boundary.size(); ++start) {
    if (taken[start]) continue;
    std::vector<int> loop;
    const int origin = boundary[start].first;
    int e = static_cast<int>(start);
    bool closed = false;
    while (e >= 0) {
      taken[e] = 1;
      loop.push_back(boundary[e].first);
      int at = boundary[e].second;
      if (at == origin) {
        closed = true;
        break;
      }
      e = -1;
      auto it = outgoing.find(at);
      if (it != outgoing.end())
        for (int candidate : it->second)
          if (!taken[candidate]) {
            e = candidate;
            break;
          }
    }
    if (!closed) continue;
    std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
    loops.push_back(std::move(loop));
  }
  std::sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return loops;
}

}  // namespace facewarp
