#include "geometry/control_topology.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <fmt/format.h>
#include <glm/geometric.hpp>

namespace facewarp {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_2;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::No_constraint_intersection_tag>;

using Edge = std::pair<int, int>;
Edge undirected(int a, int b) {
  return a < b ? Edge{a, b} : Edge{b, a};
}

Point to_point(const glm::dvec2& p) {
  return {p.x, p.y};
}

// A boundary segment between two markers, with where it came from (for messages).
struct Segment {
  int a, b;
  int boundary;
};

class Builder {
 public:
  explicit Builder(const TopologyInput& input) : input_(input) {}

  ControlTopology run() {
    validate_boundaries();
    validate_points();
    validate_segments();
    validate_nesting();
    if (input_.mirror) prepare_mirror();
    triangulate();
    classify_regions();
    if (input_.mirror) apply_mirror();
    finish();
    return std::move(result_);
  }

 private:
  const std::string& name(int marker) const { return input_.names[marker]; }
  std::string segment_name(const Segment& s) const {
    return fmt::format("segment {}–{} of boundary '{}'", name(s.a), name(s.b), input_.boundaries[s.boundary].name);
  }
  bool is_loop(const TopologyBoundary& boundary) const { return boundary.kind != BoundaryKind::midline; }

  void validate_boundaries() {
    int masks = 0, midlines = 0;
    for (size_t k = 0; k < input_.boundaries.size(); ++k) {
      const auto& boundary = input_.boundaries[k];
      size_t minimum = is_loop(boundary) ? 3 : 2;
      if (boundary.markers.size() < minimum)
        throw DataError(fmt::format("boundary '{}' ({}) has {} markers; it needs at least {}", boundary.name,
                                    to_string(boundary.kind), boundary.markers.size(), minimum));
      std::set<int> seen;
      for (int m : boundary.markers) {
        if (m < 0 || m >= static_cast<int>(input_.points.size()))
          throw std::logic_error("boundary marker index out of range");
        if (!seen.insert(m).second)
          throw DataError(fmt::format("boundary '{}' passes through marker '{}' twice", boundary.name, name(m)));
      }
      masks += boundary.kind == BoundaryKind::mask;
      midlines += boundary.kind == BoundaryKind::midline;
      size_t n = boundary.markers.size();
      size_t segments = is_loop(boundary) ? n : n - 1;
      for (size_t i = 0; i < segments; ++i)
        segments_.push_back({boundary.markers[i], boundary.markers[(i + 1) % n], static_cast<int>(k)});
    }
    if (masks > 1) throw DataError("more than one boundary of kind 'mask'; the mask is the single outer boundary");
    if (midlines > 1) throw DataError("more than one boundary of kind 'midline'");
  }

  void validate_points() {
    const auto& p = input_.points;
    if (p.size() < 3) throw DataError(fmt::format("{} markers: a control topology needs at least 3", p.size()));
    glm::dvec2 lo = p[0], hi = p[0];
    for (const auto& q : p) {
      if (!std::isfinite(q.x) || !std::isfinite(q.y)) throw DataError("a marker projects to a non-finite point");
      lo = glm::min(lo, q);
      hi = glm::max(hi, q);
    }
    extent_ = glm::length(hi - lo);
    if (extent_ <= 0.0) throw DataError("all markers project to the same point");
    // Coincidence: sort by x and compare neighbours within the tolerance.
    const double tolerance = 1e-6 * extent_;
    std::vector<int> order(p.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return p[a].x < p[b].x; });
    for (size_t i = 0; i < order.size(); ++i)
      for (size_t j = i + 1; j < order.size() && p[order[j]].x - p[order[i]].x <= tolerance; ++j)
        if (glm::length(p[order[j]] - p[order[i]]) <= tolerance)
          throw DataError(fmt::format("markers '{}' and '{}' coincide in the 2-D domain",
                                      name(std::min(order[i], order[j])), name(std::max(order[i], order[j]))));
    bool collinear = true;
    for (size_t i = 2; i < p.size() && collinear; ++i)
      collinear = CGAL::orientation(to_point(p[0]), to_point(p[1]), to_point(p[i])) == CGAL::COLLINEAR;
    if (collinear) throw DataError("all markers are collinear in the 2-D domain; no triangle can be made");
  }

  void validate_segments() {
    const auto& p = input_.points;
    for (const auto& s : segments_) {
      // A marker on a segment's interior would split it silently.
      for (size_t m = 0; m < p.size(); ++m) {
        if (static_cast<int>(m) == s.a || static_cast<int>(m) == s.b) continue;
        Point a = to_point(p[s.a]), b = to_point(p[s.b]), q = to_point(p[m]);
        if (CGAL::collinear(a, b, q) && CGAL::collinear_are_strictly_ordered_along_line(a, q, b))
          throw DataError(
              fmt::format("marker '{}' lies on {}; add it to that boundary or move it", name(int(m)), segment_name(s)));
      }
    }
    for (size_t i = 0; i < segments_.size(); ++i) {
      for (size_t j = i + 1; j < segments_.size(); ++j) {
        const Segment &s = segments_[i], &t = segments_[j];
        int shared = (s.a == t.a) + (s.a == t.b) + (s.b == t.a) + (s.b == t.b);
        // Segments that share a marker meet there (overlap is excluded by the on-segment test); two
        // boundaries sharing a whole segment keep it once.
        if (shared > 0) continue;
        if (CGAL::do_intersect(Kernel::Segment_2(to_point(p[s.a]), to_point(p[s.b])),
                               Kernel::Segment_2(to_point(p[t.a]), to_point(p[t.b])))) {
          if (s.boundary == t.boundary)
            throw DataError(fmt::format("boundary '{}' crosses itself: {} crosses segment {}–{}",
                                        input_.boundaries[s.boundary].name, segment_name(s), name(t.a), name(t.b)));
          throw DataError(
              fmt::format("boundaries cross in the 2-D domain: {} crosses {}", segment_name(s), segment_name(t)));
        }
      }
    }
  }

  std::vector<glm::dvec2> polygon(const std::vector<int>& markers) const {
    std::vector<glm::dvec2> result;
    for (int m : markers) result.push_back(input_.points[m]);
    return result;
  }

  void validate_nesting() {
    const TopologyBoundary* mask = nullptr;
    for (const auto& boundary : input_.boundaries)
      if (boundary.kind == BoundaryKind::mask) mask = &boundary;
    for (const auto& boundary : input_.boundaries) {
      if (is_opening(boundary.kind)) {
        if (mask) {
          auto outline = polygon(mask->markers);
          for (int m : boundary.markers)
            if (!inside_polygon(outline, input_.points[m]))
              throw DataError(fmt::format("opening '{}' is not inside the mask '{}': marker '{}' is outside",
                                          boundary.name, mask->name, name(m)));
        }
        for (const auto& other : input_.boundaries) {
          if (&other == &boundary || !is_opening(other.kind)) continue;
          if (inside_polygon(polygon(other.markers), input_.points[boundary.markers[0]]))
            throw DataError(fmt::format("opening '{}' lies inside opening '{}'", boundary.name, other.name));
        }
      }
      if (boundary.kind == BoundaryKind::midline && mask) {
        auto outline = polygon(mask->markers);
        std::set<int> on_mask(mask->markers.begin(), mask->markers.end());
        for (int m : boundary.markers)
          if (!on_mask.count(m) && !inside_polygon(outline, input_.points[m]))
            throw DataError(fmt::format("midline '{}' leaves the mask at marker '{}'", boundary.name, name(m)));
      }
    }
  }

  // Mirroring: the triangulated half is the left markers plus the midline; its outline is the mask's
  // left chain between the two midline ends, closed by the midline.
  void prepare_mirror() {
    const auto& partner = input_.partner;
    size_t n = input_.points.size();
    if (partner.size() != n || input_.mirror_left.size() != n) throw std::logic_error("mirror data size");
    const TopologyBoundary *midline = nullptr, *mask = nullptr;
    for (const auto& boundary : input_.boundaries) {
      if (boundary.kind == BoundaryKind::midline) midline = &boundary;
      if (boundary.kind == BoundaryKind::mask) mask = &boundary;
    }
    if (!midline) throw DataError("mirroring needs a boundary of kind 'midline'");
    if (!mask) throw DataError("mirroring needs a boundary of kind 'mask'");
    std::set<int> on_midline(midline->markers.begin(), midline->markers.end());
    for (size_t m = 0; m < n; ++m) {
      int p = partner[m];
      if (on_midline.count(int(m))) {
        if (p != int(m))
          throw DataError(fmt::format("midline marker '{}' has a mirror partner '{}'", name(int(m)), name(p)));
      } else if (p < 0 || p == int(m)) {
        throw DataError(fmt::format("marker '{}' has no mirror partner and is not on the midline", name(int(m))));
      } else if (partner[p] != int(m) || input_.mirror_left[m] == input_.mirror_left[p]) {
        throw DataError(fmt::format("mirror pair '{}'/'{}' is inconsistent", name(int(m)), name(p)));
      }
      in_half_.push_back(on_midline.count(int(m)) || input_.mirror_left[m]);
    }
    // Every boundary must map onto a boundary under the pairing.
    std::set<Edge> edges;
    for (const auto& s : segments_) edges.insert(undirected(s.a, s.b));
    for (const auto& s : segments_)
      if (!edges.count(undirected(partner[s.a], partner[s.b])))
        throw DataError(fmt::format("{} has no mirror image: no boundary segment joins '{}' and '{}'", segment_name(s),
                                    name(partner[s.a]), name(partner[s.b])));
    // The half outline.
    int first = midline->markers.front(), last = midline->markers.back();
    auto position = [&](int marker) {
      return std::find(mask->markers.begin(), mask->markers.end(), marker) - mask->markers.begin();
    };
    long i0 = position(first), i1 = position(last);
    long count = static_cast<long>(mask->markers.size());
    if (i0 == count || i1 == count)
      throw DataError(fmt::format("the midline '{}' must start and end on the mask '{}'", midline->name, mask->name));
    for (int direction : {1, -1}) {
      std::vector<int> chain;
      bool left = true;
      for (long i = i0;; i = (i + direction + count) % count) {
        chain.push_back(mask->markers[i]);
        if (i == i1) break;
        if (i != i0 && !in_half_[mask->markers[i]]) left = false;
      }
      if (!left || chain.size() < 3) continue;
      half_outline_ = polygon(chain);
      for (size_t k = midline->markers.size() - 1; k-- > 1;)
        half_outline_.push_back(input_.points[midline->markers[k]]);
    }
    if (half_outline_.empty())
      throw DataError("the mask has no chain of left-side markers between the midline's two ends");
  }

  int add_steiner(int a, int b) {
    int index = static_cast<int>(points_.size());
    points_.push_back(0.5 * (points_[a] + points_[b]));
    result_.steiner.push_back({a, b, 0.5});
    split_[undirected(a, b)] = index;
    return index;
  }

  void triangulate() {
    points_ = input_.points;
    result_.marker_count = static_cast<int>(points_.size());
    Cdt cdt;
    std::vector<Cdt::Vertex_handle> handles(points_.size());
    for (size_t m = 0; m < points_.size(); ++m) {
      if (input_.mirror && !in_half_[m]) continue;
      handles[m] = cdt.insert(to_point(points_[m]));
      handles[m]->info() = static_cast<int>(m);
    }
    if (cdt.dimension() < 2) throw DataError("the triangulated markers are collinear in the 2-D domain");
    std::vector<Segment> kept;
    for (const auto& s : segments_)
      if (!input_.mirror || (in_half_[s.a] && in_half_[s.b])) kept.push_back(s);
    if (input_.mode == TopologyMode::constrained) {
      for (const auto& s : kept) cdt.insert_constraint(handles[s.a], handles[s.b]);
    } else {
      // Lawson-style: a segment missing from the Delaunay triangulation is split at its midpoint, and
      // the pieces are checked again (a new point can also break pieces that were edges before) until
      // every piece is a Delaunay edge.
      const double shortest = extent_ * std::ldexp(1.0, -24);
      for (bool changed = true; changed;) {
        changed = false;
        for (const auto& s : kept) {
          std::vector<int> vertices;
          chain(s.a, s.b, vertices);
          vertices.push_back(s.b);
          for (size_t i = 0; i + 1 < vertices.size(); ++i) {
            int a = vertices[i], b = vertices[i + 1];
            if (cdt.is_edge(handles[a], handles[b])) continue;
            if (glm::length(points_[a] - points_[b]) < shortest)
              throw DataError(
                  fmt::format("cannot keep {} by midpoint insertion: it meets another boundary or a "
                              "marker at too small an angle",
                              segment_name(s)));
            int m = add_steiner(a, b);
            handles.push_back(cdt.insert(to_point(points_[m])));
            handles.back()->info() = m;
            changed = true;
          }
        }
      }
    }
    for (auto face = cdt.finite_faces_begin(); face != cdt.finite_faces_end(); ++face)
      triangles_.push_back({face->vertex(0)->info(), face->vertex(1)->info(), face->vertex(2)->info()});
    for (const auto& s : kept) chain(s.a, s.b, walls_);
  }

  // The vertices of segment a→b after splitting, without b.
  void chain(int a, int b, std::vector<int>& out) const {
    auto found = split_.find(undirected(a, b));
    if (found == split_.end()) {
      out.push_back(a);
      return;
    }
    chain(a, found->second, out);
    chain(found->second, b, out);
  }
  void chain(int a, int b, std::set<Edge>& walls) const {
    std::vector<int> vertices;
    chain(a, b, vertices);
    vertices.push_back(b);
    for (size_t i = 0; i + 1 < vertices.size(); ++i) walls.insert(undirected(vertices[i], vertices[i + 1]));
  }

  // Regions between boundary walls are found by propagation over triangle adjacency; each region is
  // then inside or outside every loop, decided once by the loop polygons (their orientation-free
  // crossing number) at one interior point.
  void classify_regions() {
    std::map<Edge, std::vector<int>> edge_triangles;
    for (size_t t = 0; t < triangles_.size(); ++t)
      for (int i = 0; i < 3; ++i)
        edge_triangles[undirected(triangles_[t][i], triangles_[t][(i + 1) % 3])].push_back(static_cast<int>(t));
    std::vector<int> region(triangles_.size(), -1);
    std::vector<bool> keep_region;
    const TopologyBoundary* mask = nullptr;
    for (const auto& boundary : input_.boundaries)
      if (boundary.kind == BoundaryKind::mask) mask = &boundary;
    for (size_t seed = 0; seed < triangles_.size(); ++seed) {
      if (region[seed] >= 0) continue;
      int id = static_cast<int>(keep_region.size());
      std::vector<int> stack = {static_cast<int>(seed)};
      region[seed] = id;
      while (!stack.empty()) {
        int t = stack.back();
        stack.pop_back();
        for (int i = 0; i < 3; ++i) {
          Edge e = undirected(triangles_[t][i], triangles_[t][(i + 1) % 3]);
          if (walls_.count(e)) continue;
          for (int u : edge_triangles[e])
            if (region[u] < 0) {
              region[u] = id;
              stack.push_back(u);
            }
        }
      }
      const auto& tri = triangles_[seed];
      glm::dvec2 centre = (points_[tri[0]] + points_[tri[1]] + points_[tri[2]]) / 3.0;
      bool keep = !mask || inside_polygon(polygon(mask->markers), centre);
      for (const auto& boundary : input_.boundaries)
        if (is_opening(boundary.kind) && inside_polygon(polygon(boundary.markers), centre)) keep = false;
      if (input_.mirror && !inside_polygon(half_outline_, centre)) keep = false;
      keep_region.push_back(keep);
    }
    std::vector<std::array<int, 3>> kept;
    for (size_t t = 0; t < triangles_.size(); ++t)
      if (keep_region[region[t]]) kept.push_back(triangles_[t]);
    triangles_ = std::move(kept);
  }

  void apply_mirror() {
    size_t half_vertices = points_.size();
    std::vector<int> mirror(half_vertices);
    for (int m = 0; m < result_.marker_count; ++m) mirror[m] = input_.partner[m];
    for (size_t v = result_.marker_count; v < half_vertices; ++v) {
      const auto& s = result_.steiner[v - result_.marker_count];
      bool self = mirror[s.a] == s.a && mirror[s.b] == s.b;
      bool swapped = mirror[s.a] == s.b && mirror[s.b] == s.a;
      mirror[v] = (self || swapped) ? static_cast<int>(v) : -1;
    }
    for (size_t v = result_.marker_count; v < half_vertices; ++v) {
      if (mirror[v] >= 0) continue;
      const auto s = result_.steiner[v - result_.marker_count];
      int image = add_steiner(mirror[s.a], mirror[s.b]);
      mirror[v] = image;
      mirror.push_back(static_cast<int>(v));
    }
    std::set<std::array<int, 3>> seen;
    auto canonical = [](std::array<int, 3> t) {
      std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
      return t;
    };
    for (const auto& t : triangles_) seen.insert(canonical(t));
    size_t half_triangles = triangles_.size();
    for (size_t t = 0; t < half_triangles; ++t) {
      const auto tri = triangles_[t];
      std::array<int, 3> image = {mirror[tri[0]], mirror[tri[2]], mirror[tri[1]]};
      if (seen.count(canonical(image)) || seen.count(canonical({image[0], image[2], image[1]})))
        throw DataError(
            fmt::format("the triangle of midline points {}, {}, {} is its own mirror image; add a marker "
                        "beside the midline there",
                        vertex_name(tri[0]), vertex_name(tri[1]), vertex_name(tri[2])));
      const auto &a = points_[image[0]], &b = points_[image[1]], &c = points_[image[2]];
      double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      if (area <= 0.0)
        throw DataError(
            fmt::format("the mirrored triangle {}, {}, {} is folded over in the 2-D domain: the right-side "
                        "markers are too far from mirror images of the left ones",
                        vertex_name(image[0]), vertex_name(image[1]), vertex_name(image[2])));
      triangles_.push_back(image);
    }
    result_.mirror = mirror;
  }

  std::string vertex_name(int v) const {
    if (v < result_.marker_count) return "'" + name(v) + "'";
    const auto& s = result_.steiner[v - result_.marker_count];
    return fmt::format("midpoint({}, {})", vertex_name(s.a), vertex_name(s.b));
  }

  void finish() {
    result_.domain_points = points_;
    result_.triangles = triangles_;
    if (result_.mirror.empty())
      for (int v = 0; v < static_cast<int>(points_.size()); ++v) result_.mirror.push_back(v);
    for (const auto& boundary : input_.boundaries) {
      std::vector<int> vertices;
      size_t n = boundary.markers.size();
      size_t segments = is_loop(boundary) ? n : n - 1;
      for (size_t i = 0; i < segments; ++i) chain(boundary.markers[i], boundary.markers[(i + 1) % n], vertices);
      if (!is_loop(boundary)) vertices.push_back(boundary.markers.back());
      result_.boundary_vertices.push_back(vertices);
    }
    std::vector<bool> used(points_.size(), false);
    for (const auto& t : triangles_)
      for (int v : t) used[v] = true;
    // Markers left out of every triangle: say where they are, they may be misplaced.
    std::map<std::string, std::vector<std::string>> unused;
    for (int m = 0; m < result_.marker_count; ++m) {
      if (used[m]) continue;
      std::string where = "outside the mask";
      for (const auto& boundary : input_.boundaries)
        if (is_opening(boundary.kind) && inside_polygon(polygon(boundary.markers), input_.points[m]))
          where = "inside opening '" + boundary.name + "'";
      unused[where].push_back(name(m));
    }
    for (const auto& [where, names] : unused)
      result_.warnings.push_back(
          fmt::format("{} marker(s) {} belong to no triangle: {}", names.size(), where, fmt::join(names, ", ")));
    if (triangles_.empty()) throw DataError("no triangle is left inside the mask and outside the openings");
  }

  const TopologyInput& input_;
  ControlTopology result_;
  std::vector<Segment> segments_;
  std::vector<glm::dvec2> points_;
  std::vector<std::array<int, 3>> triangles_;
  std::map<Edge, int> split_;  // segment piece → its Steiner midpoint
  std::set<Edge> walls_;
  std::vector<bool> in_half_;
  std::vector<glm::dvec2> half_outline_;
  double extent_ = 0.0;
};

}  // namespace

bool inside_polygon(const std::vector<glm::dvec2>& polygon, const glm::dvec2& q) {
  bool in = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const auto &a = polygon[i], &b = polygon[j];
    if ((a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

int ControlTopology::euler_characteristic() const {
  std::set<int> vertices;
  std::set<Edge> edges;
  for (const auto& t : triangles)
    for (int i = 0; i < 3; ++i) {
      vertices.insert(t[i]);
      edges.insert(undirected(t[i], t[(i + 1) % 3]));
    }
  return static_cast<int>(vertices.size()) - static_cast<int>(edges.size()) + static_cast<int>(triangles.size());
}

int ControlTopology::boundary_loop_count() const {
  std::map<Edge, int> count;
  for (const auto& t : triangles)
    for (int i = 0; i < 3; ++i) ++count[undirected(t[i], t[(i + 1) % 3])];
  std::map<int, std::vector<int>> next;
  for (const auto& t : triangles)
    for (int i = 0; i < 3; ++i)
      if (count[undirected(t[i], t[(i + 1) % 3])] == 1) next[t[i]].push_back(t[(i + 1) % 3]);
  std::set<int> visited;
  int loops = 0;
  for (const auto& [start, targets] : next) {
    if (visited.count(start)) continue;
    ++loops;
    std::vector<int> stack = {start};
    while (!stack.empty()) {
      int v = stack.back();
      stack.pop_back();
      if (!visited.insert(v).second) continue;
      for (int w : next[v]) stack.push_back(w);
    }
  }
  return loops;
}

Expected<ControlTopology> build_control_topology(const TopologyInput& input) {
  return catch_data_errors([&] { return Builder(input).run(); });
}

}  // namespace facewarp
