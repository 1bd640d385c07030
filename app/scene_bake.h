// Baking: the scene's take played through its deformer, one mesh per frame (OBJ or PLY, with exactly
// the input mesh's vertex count and order, faces and UVs) or one PC2 point cache (Blender, Maya).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "app/scene_animation.h"
#include "geometry/mesh.h"

namespace facewarp {

enum class BakeFormat { obj, ply, pc2 };

struct BakeRange {
  int first = 0, last = -1;  // frame indices into the take, inclusive; last < 0: to the end
};
// Parses "A:B" (inclusive, either side may be empty) against the take's frame numbers.
Expected<BakeRange> parse_frame_range(const std::string& text, const SceneAnimation& animation);

// Deforms the mesh for one frame's marker positions and returns the deformed positions.
using FrameDeform = std::function<const std::vector<glm::dvec3>&(std::span<const glm::dvec3> markers)>;

// What a bake folder holds, written first as incomplete and again, complete, after the last frame:
// DIR/bake.json {"format": "facewarp-bake", "version": 1, "complete": bool, "mesh_format", "frames":
// [first, last] (the take's frame numbers), "count", "vertices", plus `about` (the scene, the deformer).
inline constexpr const char* bake_manifest_name = "bake.json";

// Writes DIR/frame_NNNN.obj|ply (NNNN = the take's frame number) or DIR/take.pc2, and DIR/bake.json;
// calls progress(done, total). What an earlier bake left in DIR (its frames, cache, manifest and
// temporary files) is removed first, so that a folder never mixes two bakes; other files are left.
// `about`: a JSON object of what the manifest should say about the bake's origin.
Expected<int> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                   const std::filesystem::path& folder, BakeFormat format, BakeRange range,
                   const std::function<void(int, int)>& progress = {}, const std::string& about = "{}");

}  // namespace facewarp
