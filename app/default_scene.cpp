#include "app/default_scene.h"

#include "geometry/mesh_io.h"

namespace facewarp {

Scene default_scene(const ProceduralHead& head, bool mirrored) {
  Scene scene;
  scene.units = "cm";
  scene.mesh = "default_head.obj";
  for (const auto& marker : head.markers) scene.markers.push_back({marker.name, -1, marker.position});
  for (const auto& boundary : head.boundaries) {
    BoundaryKind kind = boundary.kind == "mask"    ? BoundaryKind::mask
                        : boundary.kind == "mouth" ? BoundaryKind::mouth
                        : boundary.kind == "eye"   ? BoundaryKind::eye
                                                   : BoundaryKind::midline;
    scene.boundaries.push_back({boundary.name, kind, boundary.markers});
  }
  scene.mirror = mirrored;
  scene.projection = ProjectionChoice::automatic;
  scene.topology_mode = TopologyMode::conforming;
  return scene;
}

Expected<bool> write_default_scenes(const std::filesystem::path& folder) {
  ProceduralHead head = make_procedural_head();
  std::error_code ignored;
  std::filesystem::create_directories(folder, ignored);
  if (auto saved = save_obj(folder / "default_head.obj", head.mesh); !saved) return saved;
  if (auto saved = save_scene(default_scene(head, false), folder / "default.json"); !saved) return saved;
  return save_scene(default_scene(head, true), folder / "default_mirrored.json");
}

}  // namespace facewarp
