// A baked take as one binary glTF 2.0 file (.glb): the rest mesh (positions, normals, UVs when the mesh has
// them, triangles) and the take as morph targets driven by a weights animation at the take's rate, which
// web viewers, Blender, Unreal and three.js play.
//
// One target per frame would make the file as large as the take; instead the targets are a compact basis
// of the take's displacements from the rest pose, built in one pass over the frames: a frame whose
// displacement the basis cannot reproduce within `tolerance` (at its worst vertex) adds its remainder as a
// new, orthonormal direction. A second pass projects every frame onto the finished basis and measures the
// error that is actually written, which the report states. Each target is scaled so that its weights lie
// in [-1, 1]. Vertices that a UV seam splits are split in the file (glTF attributes are per vertex).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

struct GltfOptions {
  double tolerance = 0.005;  // largest position error to aim for, in the mesh's units
  int max_targets = 64;      // at most this many morph targets (the error may then exceed the tolerance)
};

struct GltfReport {
  int frames = 0, targets = 0, vertices = 0;  // vertices: in the file (UV seams split)
  double max_error = 0.0;                     // worst vertex, worst frame, mesh units
  double rms_error = 0.0;                     // over all vertices and frames
  int worst_frame = 0;                        // index of the frame with the largest error
};

// positions(f), f in [0, frames): the frame's positions, the mesh's vertex count (called twice per frame).
using FramePositions = std::function<std::vector<glm::dvec3>(int frame)>;

// Writes PATH atomically. `mesh` is the rest pose; `rate` the frames per second of the weights animation.
Expected<GltfReport> write_glb(const std::filesystem::path& path, const Mesh& mesh, int frames, double rate,
                               const FramePositions& positions, const GltfOptions& options = {});

}  // namespace facewarp
