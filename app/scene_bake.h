// Baking: the scene's take played through its deformer into files other applications read: one mesh per
// frame (OBJ, or PLY in text or binary, with exactly the input mesh's vertex count and order, its polygons
// and UVs), one point cache (PC2, MDD, USD; app/mesh_caches.h) or one binary glTF with the take as morph
// targets (app/gltf_export.h); in the scene's axes and units or converted to a target pipeline's.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "app/gltf_export.h"
#include "app/scene_animation.h"
#include "geometry/axes.h"
#include "geometry/mesh.h"

namespace facewarp {

enum class BakeFormat { obj, ply, pc2, mdd, usda, glb };
// "obj", "ply", "pc2", "mdd", "usda", "glb"; nullopt for anything else.
std::optional<BakeFormat> parse_bake_format(const std::string& name);
const char* to_string(BakeFormat format);

struct BakeRange {
  int first = 0, last = -1;  // frame indices into the take, inclusive; last < 0: to the end
};
// Parses "A:B" (inclusive, either side may be empty) against the take's frame numbers.
Expected<BakeRange> parse_frame_range(const std::string& text, const SceneAnimation& animation);

// The convention the files are written in: positions p are written as scale · rotation · p.
struct ExportFrame {
  Axes axes;          // the written files' convention
  std::string units;  // the written files' units
  glm::dmat3 rotation{1.0};
  double scale = 1.0;
  glm::dvec3 apply(const glm::dvec3& p) const { return scale * (rotation * p); }
};
// From the scene's axes and units to a target's: `up` "y" (forward +z) or "z" (forward -y), empty = the
// scene's axes; `units` mm, cm, m or in, empty = the scene's units.
Expected<ExportFrame> export_frame(const Scene& scene, const std::string& up, const std::string& units);

struct BakeOptions {
  BakeFormat format = BakeFormat::obj;
  BakeRange range;
  bool binary = false;  // PLY: binary little-endian instead of text
  ExportFrame frame;    // default: as the scene is (its units must then be given in frame.units for USD)
  GltfOptions gltf;     // glb: the morph-target basis' tolerance (in the written units) and size
};

struct BakeResult {
  int frames = 0;
  std::optional<GltfReport> gltf;  // glb: the basis and the error it leaves
};

// Deforms the mesh for one frame's marker positions and returns the deformed positions.
using FrameDeform = std::function<const std::vector<glm::dvec3>&(std::span<const glm::dvec3> markers)>;

// What a bake folder holds, written first as incomplete and again, complete, after the last frame:
// DIR/bake.json {"format": "facewarp-bake", "version": 1, "complete": bool, "mesh_format", "frames":
// [first, last] (the take's frame numbers), "count", "vertices", "rate", "axes", "units", the glTF basis'
// figures for glb, plus `about` (the scene, the deformer).
inline constexpr const char* bake_manifest_name = "bake.json";

// Writes DIR/frame_NNNN.obj|ply (NNNN = the take's frame number), or DIR/take.pc2|mdd|usda|glb, and
// DIR/bake.json; calls progress(done, total) (a glb passes over the frames three times: total is three
// times the frames). What an earlier bake left in DIR (its frames, caches, manifest and temporary files) is removed
// first, so that a folder never mixes two bakes; other files are left. Caches are written as the frames
// come. `about`: a JSON object of what the manifest should say about the bake's origin.
Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                          const std::filesystem::path& folder, const BakeOptions& options,
                          const std::function<void(int, int)>& progress = {}, const std::string& about = "{}");

}  // namespace facewarp
