#include "geometry/bvh.h"

#include <algorithm>
#include <limits>

#include <glm/geometric.hpp>

namespace facewarp {

// Ericson, Real-Time Collision Detection, 5.1.5: Voronoi regions of the triangle's features.
glm::dvec3 closest_point_barycentric(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                                     const glm::dvec3& c) {
  glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {1, 0, 0};
  glm::dvec3 bp = p - b;
  double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return {0, 1, 0};
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  glm::dvec3 cp = p - c;
  double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return {0, 0, 1};
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  double denominator = 1.0 / (va + vb + vc);
  double v = vb * denominator, w = vc * denominator;
  return {1 - v - w, v, w};
}

TriangleBvh::TriangleBvh(const Mesh& mesh) : mesh_(mesh) {
  order_.resize(mesh.triangles.size());
  for (size_t t = 0; t < order_.size(); ++t) order_[t] = static_cast<int>(t);
  nodes_.reserve(2 * order_.size() / 4 + 1);
  if (!order_.empty()) build(0, static_cast<int>(order_.size()));
}

int TriangleBvh::build(int first, int count) {
  int index = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  glm::dvec3 centroid_lo = lo, centroid_hi = hi;
  auto centroid = [&](int t) {
    const auto& tri = mesh_.triangles[t];
    return (mesh_.positions[tri[0]] + mesh_.positions[tri[1]] + mesh_.positions[tri[2]]) / 3.0;
  };
  for (int i = first; i < first + count; ++i) {
    for (int v : mesh_.triangles[order_[i]]) {
      lo = glm::min(lo, mesh_.positions[v]);
      hi = glm::max(hi, mesh_.positions[v]);
    }
    glm::dvec3 c = centroid(order_[i]);
    centroid_lo = glm::min(centroid_lo, c);
    centroid_hi = glm::max(centroid_hi, c);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (count <= 4) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  glm::dvec3 extent = centroid_hi - centroid_lo;
  int axis = extent.x > extent.y ? (extent.x > extent.z ? 0 : 2) : (extent.y > extent.z ? 1 : 2);
  int middle = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + middle, order_.begin() + first + count,
                   [&](int a, int b) { return centroid(a)[axis] < centroid(b)[axis]; });
  int left = build(first, middle - first);
  int right = build(middle, first + count - middle);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

namespace {
double box_distance_squared(const glm::dvec3& p, const glm::dvec3& lo, const glm::dvec3& hi) {
  glm::dvec3 d = glm::max(glm::max(lo - p, p - hi), glm::dvec3(0.0));
  return glm::dot(d, d);
}
}  // namespace

ClosestPoint TriangleBvh::closest_point(const glm::dvec3& query) const {
  ClosestPoint best;
  double best_squared = std::numeric_limits<double>::infinity();
  if (nodes_.empty()) return best;
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& node = nodes_[stack.back()];
    stack.pop_back();
    if (box_distance_squared(query, node.lo, node.hi) >= best_squared) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        int t = order_[i];
        const auto& tri = mesh_.triangles[t];
        const auto& a = mesh_.positions[tri[0]];
        const auto& b = mesh_.positions[tri[1]];
        const auto& c = mesh_.positions[tri[2]];
        glm::dvec3 w = closest_point_barycentric(query, a, b, c);
        glm::dvec3 x = w[0] * a + w[1] * b + w[2] * c;
        double squared = glm::dot(x - query, x - query);
        if (squared < best_squared) {
          best_squared = squared;
          best = {{t, w}, x, 0.0};
        }
      }
      continue;
    }
    // Visit the nearer child last so that it is popped first.
    double dl = box_distance_squared(query, nodes_[node.left].lo, nodes_[node.left].hi);
    double dr = box_distance_squared(query, nodes_[node.right].lo, nodes_[node.right].hi);
    if (dl < dr) {
      stack.push_back(node.right);
      stack.push_back(node.left);
    } else {
      stack.push_back(node.left);
      stack.push_back(node.right);
    }
  }
  best.distance = std::sqrt(best_squared);
  return best;
}

std::optional<RayHit> TriangleBvh::ray_cast(const glm::dvec3& origin, const glm::dvec3& direction) const {
  std::optional<RayHit> best;
  if (nodes_.empty()) return best;
  glm::dvec3 inverse = 1.0 / direction;
  auto hits_box = [&](const Node& node, double limit) {
    glm::dvec3 t0 = (node.lo - origin) * inverse, t1 = (node.hi - origin) * inverse;
    glm::dvec3 near = glm::min(t0, t1), far = glm::max(t0, t1);
    double enter = std::max({near.x, near.y, near.z, 0.0});
    double leave = std::min({far.x, far.y, far.z, limit});
    return enter <= leave;
  };
  double limit = std::numeric_limits<double>::infinity();
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& node = nodes_[stack.back()];
    stack.pop_back();
    if (!hits_box(node, limit)) continue;
    if (node.left >= 0) {
      stack.push_back(node.left);
      stack.push_back(node.right);
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      // Möller–Trumbore.
      int t = order_[i];
      const auto& tri = mesh_.triangles[t];
      glm::dvec3 a = mesh_.positions[tri[0]];
      glm::dvec3 e1 = mesh_.positions[tri[1]] - a, e2 = mesh_.positions[tri[2]] - a;
      glm::dvec3 pv = glm::cross(direction, e2);
      double det = glm::dot(e1, pv);
      if (std::abs(det) < 1e-300) continue;
      double inv = 1.0 / det;
      glm::dvec3 tv = origin - a;
      double u = glm::dot(tv, pv) * inv;
      if (u < 0.0 || u > 1.0) continue;
      glm::dvec3 qv = glm::cross(tv, e1);
      double v = glm::dot(direction, qv) * inv;
      if (v < 0.0 || u + v > 1.0) continue;
      double distance = glm::dot(e2, qv) * inv;
      if (distance < 0.0 || distance >= limit) continue;
      limit = distance;
      best = RayHit{{t, {1.0 - u - v, u, v}}, distance};
    }
  }
  return best;
}

}  // namespace facewarp
