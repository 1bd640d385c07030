// A baked take as one binary glTF 2.0 file (.glb): the rest mesh (positions, normals, UVs when the mesh has
// them, triangles) and the take as morph targets driven by a weights animation at the take's rate, which
// web viewers, Blender, Unreal and three.js play.
//
// The head's rigid motion (the best rigid fit of each frame to the rest pose, over every vertex) is the
// node's translation and rotation animation; what remains, the displacement in the head's frame, is held
// by morph targets. One target per frame would make the file as large as the take; instead the targets are
// a compact basis of those displacements: a randomised SVD (three passes over the frames: a sketch of
// their range, their projections onto it, and the error of every prefix of the basis) orders the
// directions by how much of the take they hold, and the fewest that reproduce every frame within
// `tolerance` at its worst vertex are written (at most `max_targets` targets; the report states the error
// that is actually written). The basis's weights lie in [0, 1], as rigs and DCC sliders expect them: a
// direction whose weights keep one sign is one target (turned round when they are negative), one whose
// weights change sign two (one each way, at most one of them weighted at a frame). Vertices that a UV
// seam splits are split in the file (glTF attributes are per vertex).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

// A morph target of its own, written before the basis with its name and its weight per frame: the scene's
// example shapes (app/scene_examples.h), so that their weights drive a rig's targets; the basis then
// holds what they leave of each frame. Weights are written clamped to [0, 1] (a rig's and Blender's
// range); what a weight beyond it would add is the basis's too.
struct NamedTarget {
  std::string name;
  std::vector<glm::dvec3> displacement;  // per mesh vertex, in the head's frame and the written convention
  std::vector<double> weights;           // per frame
};

struct GltfOptions {
  double tolerance = 0.005;  // largest position error to aim for, in the mesh's units
  int max_targets = 64;      // at most this many morph targets for the basis (the error may then exceed the tolerance)
  std::vector<NamedTarget> named_targets;
  int first_frame = 0;  // the take's frame number of the first frame, in the animation's extras
};

struct GltfReport {
  int frames = 0, targets = 0, vertices = 0;  // targets: named ones and the basis; vertices: in the file
  double max_error = 0.0;                     // worst vertex, worst frame, mesh units
  double rms_error = 0.0;                     // over all vertices and frames
  int worst_frame = 0;                        // index of the frame with the largest error
  bool head_motion = false;                   // the node carries a translation and rotation animation
};

// positions(f), f in [0, frames): the frame's positions, the mesh's vertex count (called three times per
// frame, in order each time).
using FramePositions = std::function<std::vector<glm::dvec3>(int frame)>;

// Writes PATH atomically. `mesh` is the rest pose; `rate` the frames per second of the weights animation.
Expected<GltfReport> write_glb(const std::filesystem::path& path, const Mesh& mesh, int frames, double rate,
                               const FramePositions& positions, const GltfOptions& options = {});

}  // namespace facewarp
