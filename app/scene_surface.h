// The surface stage of a scene: the control surface S over its control topology, with the scene's
// edge-curve offsets, its measured G1 defect, and a tessellation for inspection.
#pragma once

#include <string>

#include "app/scene_topology.h"
#include "geometry/control_surface.h"
#include "geometry/mesh.h"

namespace facewarp {

struct SceneSurface {
  ControlSurface surface;
  EdgeOffsets offsets;  // one pair per control-mesh edge
  G1Defect defect;
};

Expected<SceneSurface> build_scene_surface(const Scene& scene, const SceneTopology& topology);

// Each micro-patch split into `subdivisions`² triangles; corner UVs hold the micro-patch coordinates.
// With `normals`, also the surface's unit normal at each vertex.
Mesh tessellate(const ControlSurface& surface, int subdivisions, std::vector<glm::dvec3>* normals = nullptr);
// Tessellation as OBJ with per-vertex normals of the surface.
std::string tessellation_obj_text(const ControlSurface& surface, int subdivisions);

}  // namespace facewarp
