// Markers placed on the mesh: each scene marker becomes a surface point (triangle + barycentric
// weights) with its position and smooth surface normal, and mirror partners are found from the scene's
// explicit pairs and the _L/_R naming convention.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "app/scene.h"
#include "geometry/mesh.h"

namespace facewarp {

class TriangleBvh;

struct MarkerSet {
  std::vector<std::string> names;
  std::vector<SurfacePoint> points;
  std::vector<glm::dvec3> positions;              // on the surface, scene units
  std::vector<glm::dvec3> normals;                // unit, interpolated vertex normals
  std::vector<double> snap_distances;             // how far a "position" marker moved to reach the surface
  std::vector<std::pair<int, int>> mirror_pairs;  // (left, right)
  std::vector<std::string> warnings;

  size_t size() const { return names.size(); }
};

// Fails on a vertex index out of range, or on two markers at the same place on the surface.
Expected<MarkerSet> place_markers(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh);

// Explicit pairs first, then every name_L with an unpaired name_R.
std::vector<std::pair<int, int>> find_mirror_pairs(const Scene& scene);

}  // namespace facewarp
