// Running a batch (app/farm_batch.h) on a farm: one task bakes one chunk of one take's frames into the
// batch's farm folder; once every chunk of a take is there its outputs are assembled in frame order
// (docs/FARM.md). Tasks run through Slurm (app/slurm.h) or on this machine; either way the outputs are
// those of `facewarp bake` of each take, byte for byte.
//
// Under the output root, per take (SCENE/TAKE):
//   .farm/chunks/SCENE/TAKE/FFFFFF-LLLLLL/        a chunk: chunk.json (last), frames.f64, FOLDER/frame_NNNN.*
//   .farm/chunks/SCENE/TAKE/FFFFFF-LLLLLL.attempt  how many times its task started
//   .farm/chunks/SCENE/TAKE/FFFFFF-LLLLLL.failed   why its last run failed
//   SCENE/TAKE/FOLDER/                             each format's bake (bake.json, as `facewarp bake` writes)
//   SCENE/TAKE/take.json                           the take's manifest, complete only once every output is
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "app/bake_setup.h"
#include "app/farm_batch.h"
#include "geometry/expected.h"

namespace facewarp {

// What a take's outputs are made from: a hash of its scene file, the scene's mesh, the take, the name
// table, the batch's formats and deformer, and this build. A chunk or an output made from other inputs is
// stale: baked again.
std::string take_fingerprint(const Batch& batch, int take);

// The bake of one take in one of the batch's formats (frames: "A:B", empty for all).
BakeRequest farm_bake_request(const Batch& batch, int take, const FarmFormat& format, const std::string& frames = "",
                              int threads = 1);

// Bakes chunk `chunk` (a task): each per-frame format's files and, for the point caches and glb, its
// deformed frames kept exactly (frames.f64), chunk.json last; written beside the chunk's folder and moved into place
// whole, so a task killed at any point leaves no chunk that looks complete. A chunk already done (same fingerprint) is
// left as it is. A failure is written to the chunk's .failed file and returned.
Expected<bool> run_farm_task(const Batch& batch, int chunk, int threads,
                             const std::function<void(int, int)>& progress = {});

// Assembles a take whose chunks are all done: each format baked into SCENE/TAKE/FOLDER from the chunks
// (frame files moved, caches and glb written from the chunks' frames), then take.json marked complete and
// the chunks removed. Otherwise take.json says what is missing. True when the take is complete (now, or
// already with this fingerprint).
Expected<bool> collect_farm_take(const Batch& batch, int take, const std::function<void(int, int)>& progress = {});

enum class ChunkState { done, running, failed, waiting };
const char* to_string(ChunkState state);

struct ChunkStatus {
  int chunk = 0;  // into Batch::chunks
  ChunkState state = ChunkState::waiting;
  int attempts = 0;   // its task's starts
  std::string error;  // failed: why (the task's error, or how Slurm ended it)
};
struct TakeStatus {
  int take = 0;
  bool complete = false;  // its outputs assembled
  std::vector<ChunkStatus> chunks;
  int frames_done = 0;  // in chunks done
  std::string error;    // the take cannot be baked (its file), or its assembly failed
  int count(ChunkState state) const;
};
// Running chunks are those `running` names (Slurm's queue); chunks with a failure and no attempt left are
// failed, chunks that ended without a result (cancelled, killed, out of time) with `ended` saying how.
std::vector<TakeStatus> farm_status(const Batch& batch, const std::set<int>& running = {},
                                    const std::map<int, std::string>& ended = {});

// The chunks that are not done, of takes not complete, whose task has started fewer than `max_starts`
// times (0: any); `takes` empty: every take.
std::vector<int> chunks_to_run(const Batch& batch, int max_starts = 0, const std::set<int>& takes = {});
// The takes with no error that are not complete; `takes` empty: every take.
std::vector<int> takes_to_collect(const Batch& batch, const std::set<int>& takes = {});
// How many times a chunk's task has started (since the batch was last submitted).
int chunk_starts(const Batch& batch, int chunk);
// Forgets the chunks' starts and failures: a resubmitted batch retries them afresh.
void reset_attempts(const Batch& batch, const std::vector<int>& chunks);

// Where a chunk's folder is, and its task's log when run on this machine.
std::filesystem::path chunk_folder(const Batch& batch, int chunk);
std::filesystem::path farm_log_folder(const Batch& batch);

// Runs the batch's chunks and assemblies on this machine with `workers` processes of `executable`
// (`facewarp farm task` and `farm collect`), each task retried up to the batch's retries; each take is
// assembled as soon as its chunks are done. `report` receives progress lines. Returns the statuses at
// the end.
Expected<std::vector<TakeStatus>> run_farm_locally(const Batch& batch, int workers,
                                                   const std::filesystem::path& executable,
                                                   const std::function<void(const std::string&)>& report);

}  // namespace facewarp
