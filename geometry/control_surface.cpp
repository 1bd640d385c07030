#include "geometry/control_surface.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace facewarp {

ControlMesh make_control_mesh(const ControlTopology& topology) {
  ControlMesh mesh;
  mesh.marker_count = topology.marker_count;
  mesh.vertex_count = topology.vertex_count();
  mesh.triangles = topology.triangles;
  mesh.steiner = topology.steiner;
  std::map<std::pair<int, int>, int> index;
  for (const auto& t : mesh.triangles) {
    std::array<int, 3> edges{};
    for (int k = 0; k < 3; ++k) {
      int a = t[(k + 1) % 3], b = t[(k + 2) % 3];
      auto key = std::minmax(a, b);
      auto [it, inserted] = index.try_emplace(key, static_cast<int>(mesh.edges.size()));
      if (inserted) {
        mesh.edges.push_back({key.first, key.second});
        mesh.edge_triangles.push_back({-1, -1});
      }
      edges[k] = it->second;
      auto& sides = mesh.edge_triangles[it->second];
      int triangle = static_cast<int>(mesh.triangle_edges.size());
      if (sides[0] < 0)
        sides[0] = triangle;
      else
        sides[1] = triangle;
    }
    mesh.triangle_edges.push_back(edges);
  }
  return mesh;
}

glm::dvec3 weights_on_edge(const ControlMesh& mesh, int triangle, int a, int b, double s) {
  glm::dvec3 w(0.0);
  for (int i = 0; i < 3; ++i) {
    if (mesh.triangles[triangle][i] == a) w[i] = 1.0 - s;
    if (mesh.triangles[triangle][i] == b) w[i] = s;
  }
  return w;
}

glm::dvec3 edge_curve_point(const glm::dvec3& pl, const glm::dvec3& pm, const glm::dvec3& nl, const glm::dvec3& nlm) {
  glm::dvec3 third = (2.0 * pl + pm) / 3.0;
  double along = glm::dot(nlm, nl);
  // Where the edge normal is nearly perpendicular to the vertex normal, pushing along it would shoot
  // the point far away; push along the vertex normal instead (still in the tangent plane).
  glm::dvec3 push = along > 0.2 ? nlm : nl;
  if (along <= 0.2) along = 1.0;
  return third - (glm::dot(pm - pl, nl) / (3.0 * along)) * push;
}

ControlSurface::ControlSurface(ControlMesh mesh, SurfaceKind kind) : mesh_(std::move(mesh)), kind_(kind) {
  positions_.resize(mesh_.vertex_count);
  vertex_normals_.resize(mesh_.vertex_count);
  face_normals_.resize(mesh_.triangles.size());
  edge_normals_.resize(mesh_.edges.size());
  edge_points_.resize(2 * mesh_.edges.size());
  patches_.resize(3 * mesh_.triangles.size());
}

void ControlSurface::compute_normals() {
  std::fill(vertex_normals_.begin(), vertex_normals_.end(), glm::dvec3(0.0));
  for (size_t t = 0; t < mesh_.triangles.size(); ++t) {
    const auto& tri = mesh_.triangles[t];
    glm::dvec3 n = glm::cross(positions_[tri[1]] - positions_[tri[0]], positions_[tri[2]] - positions_[tri[0]]);
    double length = glm::length(n);
    face_normals_[t] = length > 0.0 ? n / length : glm::dvec3(0.0);
    // Weighted by the corner angle: splitting an edge at a point on its chord leaves the normals at
    // its ends unchanged, so Steiner points at chord midpoints do not tilt their parents' normals.
    for (int i = 0; i < 3; ++i) {
      glm::dvec3 e1 = positions_[tri[(i + 1) % 3]] - positions_[tri[i]];
      glm::dvec3 e2 = positions_[tri[(i + 2) % 3]] - positions_[tri[i]];
      double angle = std::atan2(glm::length(glm::cross(e1, e2)), glm::dot(e1, e2));
      vertex_normals_[tri[i]] += angle * face_normals_[t];
    }
  }
  for (auto& n : vertex_normals_) {
    double length = glm::length(n);
    if (length > 0.0) n /= length;
  }
  for (size_t e = 0; e < mesh_.edges.size(); ++e) {
    auto [t0, t1] = mesh_.edge_triangles[e];
    glm::dvec3 n = face_normals_[t0] + (t1 >= 0 ? face_normals_[t1] : glm::dvec3(0.0));
    double length = glm::length(n);
    edge_normals_[e] = length > 0.0 ? n / length : face_normals_[t0];
  }
}

// A Steiner point sits at the middle of the edge curve of its parent segment, which is not an edge of
// the polyhedron: that curve uses the parents' vertex normals and their mean as its edge normal. The
// normals depend on where the Steiner points are, so the points start at the chord midpoints and are
// placed once more on the curves from the normals of that first polyhedron; parents come first, so a
// single top-down pass suffices.
void ControlSurface::place_steiner_points() {
  if (mesh_.steiner.empty()) return;
  for (size_t k = 0; k < mesh_.steiner.size(); ++k) {
    const auto& s = mesh_.steiner[k];
    positions_[mesh_.marker_count + k] = (1.0 - s.t) * positions_[s.a] + s.t * positions_[s.b];
  }
  compute_normals();
  for (size_t k = 0; k < mesh_.steiner.size(); ++k) {
    const auto& s = mesh_.steiner[k];
    const glm::dvec3 &pa = positions_[s.a], &pb = positions_[s.b];
    glm::dvec3 na = vertex_normals_[s.a], nb = vertex_normals_[s.b];
    glm::dvec3 mean = na + nb;
    glm::dvec3 nab = glm::length(mean) > 0.0 ? glm::normalize(mean) : na;
    glm::dvec3 ba = edge_curve_point(pa, pb, na, nab), bb = edge_curve_point(pb, pa, nb, nab);
    positions_[mesh_.marker_count + k] = cubic_bezier(pa, ba, bb, pb, s.t);
  }
}

void ControlSurface::build_edge_points(const EdgeOffsets& offsets) {
  for (size_t e = 0; e < mesh_.edges.size(); ++e) {
    for (int end = 0; end < 2; ++end) {
      int l = mesh_.edges[e][end], m = mesh_.edges[e][1 - end];
      glm::dvec3 b = edge_curve_point(positions_[l], positions_[m], vertex_normals_[l], edge_normals_[e]);
      if (!offsets.empty()) {
        const EdgeOffset& offset = offsets[e][end];
        if (offset.along != 0.0 || offset.across != 0.0)
          if (auto frame = offset_frame(static_cast<int>(e), end))
            b += frame->length * (offset.along * frame->along + offset.across * frame->across);
      }
      edge_points_[2 * e + end] = b;
    }
  }
}

std::optional<ControlSurface::OffsetFrame> ControlSurface::offset_frame(int e, int end) const {
  int l = mesh_.edges[e][end], m = mesh_.edges[e][1 - end];
  const glm::dvec3& n = vertex_normals_[l];
  glm::dvec3 chord = positions_[m] - positions_[l];
  glm::dvec3 along = chord - glm::dot(chord, n) * n;
  double length = glm::length(along);
  if (length == 0.0) return std::nullopt;
  along /= length;
  return OffsetFrame{positions_[l], n, along, glm::cross(n, along), glm::length(chord)};
}

EdgeOffset ControlSurface::offset_towards(int e, int end, const glm::dvec3& point, const EdgeOffset& current) const {
  auto frame = offset_frame(e, end);
  if (!frame) return current;
  glm::dvec3 unoffset =
      edge_point(e, end) - frame->length * (current.along * frame->along + current.across * frame->across);
  glm::dvec3 d = point - unoffset;
  return {glm::dot(d, frame->along) / frame->length, glm::dot(d, frame->across) / frame->length};
}

std::vector<glm::dvec3> ControlSurface::edge_curve(int e, int samples) const {
  const auto& edge = mesh_.edges[e];
  std::vector<glm::dvec3> points;
  for (int k = 0; k <= samples; ++k)
    points.push_back(cubic_bezier(positions_[edge[0]], edge_point(e, 0), edge_point(e, 1), positions_[edge[1]],
                                  static_cast<double>(k) / samples));
  return points;
}

void ControlSurface::build_patches() {
  for (size_t t = 0; t < mesh_.triangles.size(); ++t) {
    const auto& tri = mesh_.triangles[t];
    // Border points of each macro-edge k (corners k+1, k+2): p_a, b_ab, b_ba, p_b.
    glm::dvec3 near_start[3], near_end[3];
    for (int k = 0; k < 3; ++k) {
      int a = tri[(k + 1) % 3], e = mesh_.triangle_edges[t][k];
      int end = mesh_.edges[e][0] == a ? 0 : 1;
      near_start[k] = edge_points_[2 * e + end];
      near_end[k] = edge_points_[2 * e + 1 - end];
    }
    // Corner points c_i = (p_i + b_ij + b_ik) / 3: corner i is the start of edge (i+1 → ...) and the
    // end of another; edge k starts at corner k+1 and ends at corner k+2.
    glm::dvec3 corner[3];
    for (int i = 0; i < 3; ++i) {
      int leaving = (i + 2) % 3, arriving = (i + 1) % 3;  // edge k = i+2 starts at i, edge k = i+1 ends at i
      corner[i] = (positions_[tri[i]] + near_start[leaving] + near_end[arriving]) / 3.0;
    }
    // Cross-boundary points d_k of edge k, from the cross derivative towards the centre, whose
    // quadratic Bézier coefficients are D_j = row1_j - (row0_j + row0_{j+1}) / 2.
    glm::dvec3 inner[3];
    for (int k = 0; k < 3; ++k) {
      int a = (k + 1) % 3, b = (k + 2) % 3;
      const glm::dvec3 &pa = positions_[tri[a]], &pb = positions_[tri[b]];
      glm::dvec3 D0 = corner[a] - 0.5 * (pa + near_start[k]);
      glm::dvec3 D2 = corner[b] - 0.5 * (near_end[k] + pb);
      // Linear cross derivative (the Clough–Tocher default), then corrected so that at the edge
      // midpoint it lies in the plane of the curve tangent and the edge normal's perpendicular.
      glm::dvec3 D1 = 0.5 * (D0 + D2);
      glm::dvec3 tangent =
          0.25 * (near_start[k] - pa) + 0.5 * (near_end[k] - near_start[k]) + 0.25 * (pb - near_end[k]);
      glm::dvec3 n = edge_normals_[mesh_.triangle_edges[t][k]];
      double tangent_length2 = glm::dot(tangent, tangent);
      if (tangent_length2 > 0.0) n -= (glm::dot(n, tangent) / tangent_length2) * tangent;
      double n_length = glm::length(n);
      if (n_length > 0.0) {
        n /= n_length;
        D1 -= glm::dot(0.5 * D0 + D1 + 0.5 * D2, n) * n;
      }
      inner[k] = D1 + 0.5 * (near_start[k] + near_end[k]);
    }
    // Split-edge points and the centre, by the C1 conditions of the centroid split.
    glm::dvec3 split[3];
    for (int i = 0; i < 3; ++i) {
      int leaving = (i + 2) % 3, arriving = (i + 1) % 3;
      split[i] = (corner[i] + inner[leaving] + inner[arriving]) / 3.0;
    }
    glm::dvec3 centre = (split[0] + split[1] + split[2]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      int a = (k + 1) % 3, b = (k + 2) % 3;
      CubicTriangle& patch = patches_[3 * t + k];
      patch[b300] = positions_[tri[a]];
      patch[b030] = positions_[tri[b]];
      patch[b003] = centre;
      patch[b210] = near_start[k];
      patch[b120] = near_end[k];
      patch[b021] = corner[b];
      patch[b012] = split[b];
      patch[b102] = split[a];
      patch[b201] = corner[a];
      patch[b111] = inner[k];
    }
  }
}

void ControlSurface::update(std::span<const glm::dvec3> marker_positions, const EdgeOffsets& offsets) {
  if (static_cast<int>(marker_positions.size()) != mesh_.marker_count)
    throw std::invalid_argument("ControlSurface::update: one position per marker expected");
  if (!offsets.empty() && offsets.size() != mesh_.edges.size())
    throw std::invalid_argument("ControlSurface::update: one offset pair per edge expected");
  std::copy(marker_positions.begin(), marker_positions.end(), positions_.begin());
  if (kind_ == SurfaceKind::flat) {
    for (size_t k = 0; k < mesh_.steiner.size(); ++k) {
      const auto& s = mesh_.steiner[k];
      positions_[mesh_.marker_count + k] = (1.0 - s.t) * positions_[s.a] + s.t * positions_[s.b];
    }
    compute_normals();
    build_flat_patches();
    return;
  }
  place_steiner_points();
  compute_normals();
  build_edge_points(offsets);
  build_patches();
}

// Each micro-patch is its flat sub-triangle: control points at the Bézier domain points.
void ControlSurface::build_flat_patches() {
  for (size_t t = 0; t < mesh_.triangles.size(); ++t) {
    const auto& tri = mesh_.triangles[t];
    glm::dvec3 centre = (positions_[tri[0]] + positions_[tri[1]] + positions_[tri[2]]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 &a = positions_[tri[(k + 1) % 3]], &b = positions_[tri[(k + 2) % 3]];
      CubicTriangle& patch = patches_[3 * t + k];
      patch[b300] = a;
      patch[b030] = b;
      patch[b003] = centre;
      patch[b210] = (2.0 * a + b) / 3.0;
      patch[b120] = (a + 2.0 * b) / 3.0;
      patch[b021] = (2.0 * b + centre) / 3.0;
      patch[b012] = (b + 2.0 * centre) / 3.0;
      patch[b102] = (a + 2.0 * centre) / 3.0;
      patch[b201] = (2.0 * a + centre) / 3.0;
      patch[b111] = (a + b + centre) / 3.0;
    }
  }
  for (size_t e = 0; e < mesh_.edges.size(); ++e)
    for (int end = 0; end < 2; ++end) {
      const glm::dvec3 &l = positions_[mesh_.edges[e][end]], &m = positions_[mesh_.edges[e][1 - end]];
      edge_points_[2 * e + end] = (2.0 * l + m) / 3.0;
    }
}

ControlSurface::MicroPoint ControlSurface::to_micro(int triangle, const glm::dvec3& weights) {
  int k = weights[0] <= weights[1] ? (weights[0] <= weights[2] ? 0 : 2) : (weights[1] <= weights[2] ? 1 : 2);
  return {3 * triangle + k, weights[(k + 1) % 3] - weights[k], weights[(k + 2) % 3] - weights[k]};
}

PatchSample ControlSurface::evaluate(int triangle, const glm::dvec3& weights) const {
  MicroPoint micro = to_micro(triangle, weights);
  return facewarp::evaluate(patches_[micro.patch], micro.u, micro.v);
}

namespace {
double angle_degrees(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / M_PI;
}
}  // namespace

G1Defect measure_g1_defect(const ControlSurface& surface, int samples) {
  const ControlMesh& mesh = surface.mesh();
  G1Defect defect;
  defect.per_edge_degrees.assign(mesh.edges.size(), 0.0);
  for (size_t e = 0; e < mesh.edges.size(); ++e) {
    auto [t0, t1] = mesh.edge_triangles[e];
    if (t1 < 0) continue;
    auto [a, b] = mesh.edges[e];
    for (int i = 1; i <= samples; ++i) {
      double s = double(i) / (samples + 1);
      glm::dvec3 n0 = surface.evaluate(t0, weights_on_edge(mesh, t0, a, b, s)).normal;
      glm::dvec3 n1 = surface.evaluate(t1, weights_on_edge(mesh, t1, a, b, s)).normal;
      defect.per_edge_degrees[e] = std::max(defect.per_edge_degrees[e], angle_degrees(n0, n1));
    }
    if (defect.per_edge_degrees[e] > defect.max_macro_edge_degrees) {
      defect.max_macro_edge_degrees = defect.per_edge_degrees[e];
      defect.worst_edge = static_cast<int>(e);
    }
  }
  // Split edges: from corner k of the macro-triangle to its centre, between micro-patches k+1 and k+2.
  const auto& patches = surface.micro_patches();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      for (int i = 1; i <= samples; ++i) {
        double s = double(i) / (samples + 1);  // 0 at the corner, 1 at the centre
        // Corner k is the "v" corner (b030) of patch k+1 and the "u" corner (b300) of patch k+2.
        const auto& left = patches[3 * t + (k + 1) % 3];
        const auto& right = patches[3 * t + (k + 2) % 3];
        glm::dvec3 n0 = evaluate(left, 0.0, 1.0 - s).normal;
        glm::dvec3 n1 = evaluate(right, 1.0 - s, 0.0).normal;
        defect.max_split_edge_degrees = std::max(defect.max_split_edge_degrees, angle_degrees(n0, n1));
      }
    }
  }
  return defect;
}

}  // namespace facewarp
