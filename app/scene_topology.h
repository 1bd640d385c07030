// The topology stage of a scene: place the markers on the mesh, fit the projection, triangulate the
// projected markers into the control topology, and lay the control polyhedron out in 3-D.
#pragma once

#include <string>
#include <vector>

#include "app/markers.h"
#include "app/scene.h"
#include "geometry/control_topology.h"
#include "geometry/projection.h"

namespace facewarp {

struct SceneTopology {
  MarkerSet markers;
  Projection projection;
  std::vector<std::string> projection_report;  // the fitted projection(s), one line each
  ControlTopology topology;
  // Control polyhedron vertices: the markers in scene order, then the Steiner points placed at the
  // midpoint of their parent segment in 3-D (the surface stage moves them onto the edge curves).
  std::vector<glm::dvec3> positions;
  std::vector<std::string> warnings;
};

Expected<SceneTopology> build_scene_topology(const Scene& scene, const Mesh& mesh, const TriangleBvh& bvh);

// The control polyhedron as OBJ: v lines in vertex order, then f lines (1-based).
std::string control_obj_text(const SceneTopology& topology);

}  // namespace facewarp
