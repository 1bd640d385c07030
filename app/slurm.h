// A batch's tasks on a Slurm cluster (docs/FARM.md): an array job of chunk tasks, one array task per
// chunk, and a dependent array job that assembles each take; the scripts written beside the batch
// (BATCH.bake.sbatch, BATCH.collect.sbatch) so that a TD can read them; every job submitted recorded
// under the farm folder (.farm/jobs/ID.json) for `farm status`.
#pragma once

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "app/farm_batch.h"
#include "geometry/expected.h"

namespace facewarp {

// Whether sbatch and squeue are on the PATH.
bool slurm_available();

// The batch's jobs that Slurm still holds (pending or running) and what they run.
struct SlurmQueue {
  std::set<std::string> jobs;  // job ids
  std::set<int> chunks;        // chunk tasks pending or running
  std::set<int> takes;         // assemblies pending or running
};
Expected<SlurmQueue> slurm_queue(const Batch& batch);

// How Slurm ended the chunk tasks it stopped, by chunk, from their logs ("*** JOB 12 ON node CANCELLED AT
// …", "… DUE TO TIME LIMIT", "… DUE TO MEMORY"): "cancelled at 2026-12-25T14:49:45 (log: …)". The last
// submission of a chunk counts.
std::map<int, std::string> slurm_endings(const Batch& batch);

struct SlurmSubmission {
  std::vector<std::string> bake_jobs;     // one array job per max_array chunks
  std::vector<std::string> collect_jobs;  // one per take to be assembled
};
// Submits `chunks` (sbatch arrays) and then the assembly of each of `takes`, once the tasks of its chunks
// have ended (afterany on those array tasks), so that a take is ready as soon as its chunks are. The
// assemblies retry what failed (`farm collect --resubmit`). The tasks run `executable`, which must be
// reachable from the cluster's nodes (as the batch's files must be).
Expected<SlurmSubmission> submit_to_slurm(const Batch& batch, const std::vector<int>& chunks,
                                          const std::vector<int>& takes, const std::filesystem::path& executable);

std::filesystem::path bake_script_path(const Batch& batch);
std::filesystem::path collect_script_path(const Batch& batch);

}  // namespace facewarp
