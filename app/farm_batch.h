// A farm batch: scenes and takes to bake, the formats, the output root and the frames per chunk, as a
// JSON file (docs/FARM.md), planned into one task per take and chunk of frames. The farm (app/farm.h)
// runs the tasks, through Slurm or on this machine, and assembles each take's outputs.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/scene_bake.h"
#include "geometry/expected.h"
#include "geometry/mesh_deformer.h"

namespace facewarp {

// One output of every take: a bake format with its options, written to the take's folder `folder`.
struct FarmFormat {
  BakeFormat format = BakeFormat::obj;
  bool binary = false;              // PLY in binary
  std::string up, units;            // the written convention; empty: the scene's (m for glb)
  std::optional<double> tolerance;  // glb
  int max_targets = GltfOptions{}.max_targets;
  std::string folder;  // the format's name ("ply-binary" for binary PLY) unless the batch names one
  // OBJ and PLY: each chunk writes its frames' files, moved into place when the take is assembled; the
  // point caches and glb are written whole from the chunks' deformed frames.
  bool per_frame() const { return format == BakeFormat::obj || format == BakeFormat::ply; }
};

// Renders of every take besides its bakes: `facewarp render` of each chunk's frames, the PNG frames
// moved into the take's folder `folder` at assembly and, with `video`, encoded as FOLDER/take.mp4.
struct FarmRender {
  std::string size = "1280x720";           // WIDTHxHEIGHT
  std::string overlay, shading, wrinkles;  // as render's --overlay, --shading, --wrinkles; empty: its default
  bool video = false;
  std::string folder = "render";
};

// One take of one scene.
struct FarmTake {
  std::filesystem::path scene;  // absolute
  std::filesystem::path take;   // absolute; the scene's own take when the batch names none
  bool own_take = false;        // the scene's own: baked without --take
  std::filesystem::path names;  // a name table file for its marker set; empty: the scene's
  std::string name;             // "SCENE/TAKE": its folder under the output root
  int first = 0, last = -1;     // the take's frame numbers, inclusive
  std::string error;            // why it cannot be baked (its take unreadable); no chunks then
  int frame_count() const { return last - first + 1; }
};

// One task: a chunk of one take's frames.
struct FarmChunk {
  int take = 0;              // into Batch::takes
  int first = 0, last = 0;   // the take's frame numbers, inclusive
  std::string name() const;  // "000001-000050"
};

struct SlurmOptions {
  std::string partition;         // empty: the cluster's default
  std::string time = "1:00:00";  // each task's time limit
  std::string memory = "4G";     // each task's memory
  int cpus = 1;                  // each task's CPUs (the deformer's threads)
  int max_array = 1000;          // tasks per array job at most (Slurm's MaxArraySize)
};

struct Batch {
  std::filesystem::path path;       // the batch file, absolute
  std::filesystem::path output;     // the output root, absolute
  std::vector<FarmFormat> formats;  // may be empty when the batch renders
  std::optional<FarmRender> render;
  int frames_per_chunk = 100;
  int retries = 2;  // a failed or killed task is run again up to this many times
  std::optional<DeformerKind> deformer;
  std::optional<bool> examples;
  SlurmOptions slurm;
  std::vector<FarmTake> takes;
  std::vector<FarmChunk> chunks;  // the tasks, by index: by take, then frame
  // The batch's state under its output root: chunks, logs, submitted jobs.
  std::filesystem::path farm_folder() const { return output / ".farm"; }
  std::vector<int> chunks_of(int take) const;
};

// {"format": "facewarp-batch", "version": 1, "output": DIR, "formats": ["obj", {"format": "glb", …}, …],
//  "render": {"size": "WxH", "overlay", "shading", "wrinkles", "video": bool, "folder"},
//  "frames_per_chunk": N, "retries": N, "deformer": "shell", "examples": true,
//  "slurm": {"partition", "time", "memory", "cpus", "max_array"},
//  "jobs": [{"scene" | "scenes", "take" | "takes" (none: the scenes' own), "names"}, …]}; paths relative to
// the batch file. Reads each take for its frames (a take that cannot be read gets its error and no
// chunks; the others are planned). Fails, naming the file and line, for bad JSON, unknown keys, a format
// or a deformer that does not exist, two outputs in one folder, two takes in one folder.
Expected<Batch> load_batch(const std::filesystem::path& path);

}  // namespace facewarp
