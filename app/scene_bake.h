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
// The bake formats, one row each (scene_bake.cpp's table, which names each format's writer): what the
// command line offers and checks, and what the bake writes.
struct BakeFormatInfo {
  BakeFormat format;
  const char* name;             // "obj", "ply", "pc2", "mdd", "usda", "glb"
  const char* units = nullptr;  // the units written unless told otherwise ("m" for glb); null: the scene's
  bool binary = false;          // offers --binary
  int passes = 1;               // passes over the take's frames (progress counts them all)
};
std::span<const BakeFormatInfo> bake_formats();
const BakeFormatInfo& bake_format_info(BakeFormat format);
// A row's format by its name; nullopt for anything else.
std::optional<BakeFormat> parse_bake_format(const std::string& name);
const char* to_string(BakeFormat format);

struct BakeRange {
  int first = 0, last = -1;  // frame indices into the take, inclusive; last < 0: to the end
};
// Parses "A:B" (inclusive, either side may be empty) against the take's frame numbers.
Expected<BakeRange> parse_frame_range(const std::string& text, const SceneAnimation& animation);
// Of `count` frames numbered from `first_number`.
Expected<BakeRange> parse_frame_range(const std::string& text, int first_number, int count);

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
  // Bake into a folder that holds files no bake wrote (they are left as they are; one the bake would
  // write over is still refused).
  bool force = false;
  // Files written with the bake and listed in its manifest, by name (the take report).
  std::vector<std::pair<std::string, std::string>> extra_files;
  // OBJ and PLY: where the file of a frame (by the take's frame number and the file's name, frame_NNNN.obj)
  // was already written by a bake of the same options (a farm's chunk, app/farm.h); it is moved into the
  // bake instead of written again. Empty path, or no function: written.
  std::function<std::filesystem::path(int frame, const std::string& name)> written_frame;
};

struct BakeResult {
  int frames = 0;
  std::optional<GltfReport> gltf;  // glb: the basis and the error it leaves
};

// Deforms the mesh for one frame's marker positions and returns the deformed positions.
using FrameDeform = std::function<const std::vector<glm::dvec3>&(std::span<const glm::dvec3> markers)>;
// The deformed mesh of the take's frame index f (in the scene's convention).
using DeformedFrames = std::function<const std::vector<glm::dvec3>&(int f)>;

// What a bake folder holds: DIR/bake.json {"format": "facewarp-bake", "version": 1, "complete": bool,
// "mesh_format", "frames": [first, last] (the take's frame numbers), "count", "vertices", "rate", "axes",
// "units", "files" (every file the bake wrote, the manifest aside), the glTF basis' figures for glb, plus
// `about` (the scene, the deformer).
inline constexpr const char* bake_manifest_name = "bake.json";

// Writes DIR/frame_NNNN.obj|ply (NNNN = the take's frame number), or DIR/take.pc2|mdd|usda|glb, the
// options' extra files and DIR/bake.json; calls progress(done, total) (a glb passes over the frames three
// times: total is three times the frames).
//
// A bake owns only what its manifest lists. It refuses, naming them, a folder that holds other files
// (unless options.force, and never to write over one). The new bake is written beside the old one, in
// DIR/.facewarp-bake-PID (its own manifest there, incomplete until the last frame), and only once it is
// complete are its files moved into DIR (the old manifest first marked incomplete), the old bake's other
// files removed and the folder removed: a bake killed at any point leaves either the old bake complete or
// a manifest that says it is not. What a dead bake left (its folder, its writes' temporary files) is
// removed first. `about`: a JSON object of what the manifest should say about the bake's origin.
Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const DeformedFrames& deformed,
                          const std::filesystem::path& folder, const BakeOptions& options,
                          const std::function<void(int, int)>& progress = {}, const std::string& about = "{}");
// With each frame's markers deformed.
Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                          const std::filesystem::path& folder, const BakeOptions& options,
                          const std::function<void(int, int)>& progress = {}, const std::string& about = "{}");

}  // namespace facewarp
