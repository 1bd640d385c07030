// Bounding-volume hierarchy over a mesh's triangles for closest-point queries (snapping markers to
// the surface) and ray casts (picking). Built once per mesh; queries are const and thread-safe.
#pragma once

#include <optional>
#include <vector>

#include "geometry/mesh.h"

namespace facewarp {

struct ClosestPoint {
  SurfacePoint point;
  glm::dvec3 position{0.0};
  double distance = 0.0;
};

struct RayHit {
  SurfacePoint point;
  double t = 0.0;  // ray parameter: origin + t * direction
};

class TriangleBvh {
 public:
  explicit TriangleBvh(const Mesh& mesh);

  ClosestPoint closest_point(const glm::dvec3& query) const;
  std::optional<RayHit> ray_cast(const glm::dvec3& origin, const glm::dvec3& direction) const;

 private:
  struct Node {
    glm::dvec3 lo, hi;
    int first = 0, count = 0;  // leaf: triangles order_[first, first + count)
    int left = -1, right = -1;
  };
  int build(int first, int count);

  const Mesh& mesh_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

// Closest point of triangle (a, b, c) to p, as barycentric weights of a, b, c.
glm::dvec3 closest_point_barycentric(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                                     const glm::dvec3& c);

}  // namespace facewarp
