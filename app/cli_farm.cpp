// facewarp farm submit | status | task | collect: a batch of takes and scenes baked on a render farm
// through Slurm, or on this machine (app/farm.h, docs/FARM.md).
#include <algorithm>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/cli_support.h"
#include "app/farm.h"
#include "app/processes.h"
#include "app/slurm.h"

namespace facewarp {
namespace {

using namespace cli;

// `idle`: none of the batch's jobs is queued (a waiting chunk then waits for a resubmission).
std::string describe_take(const Batch& batch, const TakeStatus& status, bool idle = false) {
  const FarmTake& take = batch.takes[static_cast<size_t>(status.take)];
  if (!take.error.empty()) return fmt::format("{}: failed: {}", take.name, take.error);
  const int total = take.frame_count();
  std::string line = fmt::format(
      "{}: {} — chunks {} done, {} running, {} failed, {} waiting of {}; frames {}/{} ({:.0f}%)", take.name,
      status.complete ? "complete" : "not complete", status.count(ChunkState::done), status.count(ChunkState::running),
      status.count(ChunkState::failed), status.count(ChunkState::waiting), status.chunks.size(), status.frames_done,
      total, total > 0 ? 100.0 * status.frames_done / total : 0.0);
  if (!status.error.empty()) line += fmt::format("\n  error: {}", status.error);
  if (!status.complete && idle && status.error.empty() &&
      status.count(ChunkState::done) == static_cast<int>(status.chunks.size()))
    line += "\n  its chunks are done but it is not assembled (its job cancelled?); `facewarp farm submit` assembles it";
  // Chunks that ended alike, once: "frames 000001-000050, 000051-000100 (failed, 2 attempts): why".
  std::vector<std::pair<std::string, std::vector<std::string>>> alike;
  for (const ChunkStatus& chunk : status.chunks) {
    std::string how;
    if (!chunk.error.empty())
      how = fmt::format("{}, {} attempt{}): {}", to_string(chunk.state), chunk.attempts, chunk.attempts == 1 ? "" : "s",
                        chunk.error);
    else if (idle && chunk.state == ChunkState::waiting)
      how = "waiting): not queued (cancelled before it ran?); `facewarp farm submit` runs it";
    if (how.empty()) continue;
    auto same = std::find_if(alike.begin(), alike.end(), [&](const auto& entry) { return entry.first == how; });
    if (same == alike.end()) same = alike.insert(alike.end(), {how, {}});
    same->second.push_back(batch.chunks[static_cast<size_t>(chunk.chunk)].name());
  }
  for (const auto& [how, chunks] : alike) line += fmt::format("\n  frames {} ({}", fmt::join(chunks, ", "), how);
  return line;
}

void print_statuses(const Batch& batch, const std::vector<TakeStatus>& statuses, bool idle = false) {
  for (const TakeStatus& status : statuses) fmt::print("{}\n", describe_take(batch, status, idle));
}

int failed_takes(const std::vector<TakeStatus>& statuses) {
  return static_cast<int>(
      std::count_if(statuses.begin(), statuses.end(), [](const TakeStatus& s) { return !s.complete; }));
}

int submit_command(const std::vector<std::string>& words) {
  std::string path, executable = this_executable().string();
  std::optional<int> local;
  std::optional<std::string> partition, time, memory;
  std::optional<int> cpus;
  CommandLine command_line(
      "farm submit",
      "Bake a batch (docs/FARM.md) on a Slurm cluster: an array job with one task per take and chunk of frames, "
      "then a job that assembles each take's outputs once its chunks are done. Only what is not complete runs; "
      "with --local N, the same tasks run on this machine with N workers.");
  command_line.positional("BATCH", path, "the batch file (.json)");
  command_line.option("--local", local, "run on this machine with this many workers instead of Slurm")
      .range(1, 256)
      .value_name("N");
  command_line.option("--partition", partition, "Slurm partition (default: the batch's, or the cluster's default)");
  command_line.option("--time", time, "each task's time limit (default: the batch's, or 1:00:00)");
  command_line.option("--memory", memory, "each task's memory (default: the batch's, or 4G)");
  command_line.option("--cpus", cpus, "each task's CPUs, its deformer's threads (default: the batch's, or 1)")
      .range(1, 1024);
  command_line
      .option("--facewarp", executable,
              "the facewarp the tasks run, as the cluster's nodes reach it (default: this one)")
      .value_name("PATH");
  if (auto exit = command_line.parse(words)) return *exit;
  auto batch = load_batch(path);
  if (!batch) return report_error(batch.error());
  if (partition) batch->slurm.partition = *partition;
  if (time) batch->slurm.time = *time;
  if (memory) batch->slurm.memory = *memory;
  if (cpus) batch->slurm.cpus = *cpus;
  for (const FarmTake& take : batch->takes)
    if (!take.error.empty()) fmt::print(stderr, "facewarp: {}: cannot be baked: {}\n", take.name, take.error);
  if (local) {
    auto statuses = run_farm_locally(*batch, *local, executable,
                                     [](const std::string& line) { fmt::print(stderr, "facewarp: {}\n", line); });
    if (!statuses) return report_error(statuses.error());
    print_statuses(*batch, *statuses);
    return failed_takes(*statuses) == 0 ? ok : failed;
  }
  if (!slurm_available()) {
    fmt::print(stderr,
               "facewarp: farm submit: Slurm's sbatch and squeue are not on the PATH (tools/slurm.sh starts a "
               "cluster on this machine; --local N runs the batch here without one)\n");
    return failed;
  }
  auto queue = slurm_queue(*batch);
  if (!queue) return report_error(queue.error());
  if (!queue->jobs.empty()) {
    fmt::print(stderr,
               "facewarp: farm submit: the batch is still running (Slurm jobs {}); `facewarp farm status {}` follows "
               "it, scancel stops it\n",
               fmt::join(queue->jobs, ", "), path);
    return failed;
  }
  const std::vector<int> chunks = chunks_to_run(*batch);
  const std::vector<int> takes = takes_to_collect(*batch);
  if (chunks.empty() && takes.empty()) {
    fmt::print("nothing to do: every take of {} is complete\n", path);
    return failed_takes(farm_status(*batch)) == 0 ? ok : failed;
  }
  reset_attempts(*batch, chunks);
  auto submission = submit_to_slurm(*batch, chunks, takes, executable);
  if (!submission) return report_error(submission.error());
  fmt::print("submitted {} chunk tasks of {} takes (jobs {}) and their assembly (jobs {}); scripts {} and {}\n",
             chunks.size(), takes.size(), fmt::join(submission->bake_jobs, ", "),
             fmt::join(submission->collect_jobs, ", "), bake_script_path(*batch).string(),
             collect_script_path(*batch).string());
  return ok;
}

int status_command(const std::vector<std::string>& words) {
  std::string path;
  bool json = false;
  CommandLine command_line("farm status",
                           "Where a batch stands: per take, its chunks done, running, failed and waiting, with the "
                           "failed chunks' errors.");
  command_line.positional("BATCH", path, "the batch file (.json)");
  command_line.flag("--json", json, "print it as JSON (facewarp-farm-status)");
  if (auto exit = command_line.parse(words)) return *exit;
  auto batch = load_batch(path);
  if (!batch) return report_error(batch.error());
  SlurmQueue queue;
  std::map<int, std::string> endings;
  if (slurm_available()) {
    auto read = slurm_queue(*batch);
    if (!read) return report_error(read.error());
    queue = *read;
    endings = slurm_endings(*batch);
  }
  const auto statuses = farm_status(*batch, queue.chunks, endings);
  if (!json) {
    print_statuses(*batch, statuses, queue.jobs.empty());
    if (!queue.jobs.empty()) fmt::print("Slurm jobs still queued or running: {}\n", fmt::join(queue.jobs, ", "));
    return ok;
  }
  nlohmann::json takes = nlohmann::json::array();
  for (const TakeStatus& status : statuses) {
    const FarmTake& take = batch->takes[static_cast<size_t>(status.take)];
    nlohmann::json chunks = nlohmann::json::array();
    for (const ChunkStatus& chunk : status.chunks) {
      const FarmChunk& c = batch->chunks[static_cast<size_t>(chunk.chunk)];
      chunks.push_back({{"frames", {c.first, c.last}},
                        {"state", to_string(chunk.state)},
                        {"attempts", chunk.attempts},
                        {"error", chunk.error}});
    }
    takes.push_back({{"take", take.name},
                     {"complete", status.complete},
                     {"frames", {take.first, take.last}},
                     {"frames_done", status.frames_done},
                     {"error", status.error},
                     {"chunks", chunks}});
  }
  nlohmann::json body = {{"batch", batch->path.string()}, {"takes", takes}};
  body["slurm_jobs"] = queue.jobs;
  fmt::print("{}", report_text("farm-status", body));
  return ok;
}

int task_command(const std::vector<std::string>& words) {
  std::string path;
  int task = -1, threads = 1;
  CommandLine command_line("farm task", "Bake one chunk of a batch (what each of the farm's tasks runs).");
  command_line.positional("BATCH", path, "the batch file (.json)");
  command_line.option("--task", task, "the chunk's number in the batch").required().range(0, 1e9);
  command_line.option("--threads", threads, "the deformer's threads (0: all)").range(0, 1024);
  if (auto exit = command_line.parse(words)) return *exit;
  auto batch = load_batch(path);
  if (!batch) return report_error(batch.error());
  if (task >= static_cast<int>(batch->chunks.size()))
    return report_error(Error{fmt::format("{}: no task {} (the batch has {})", path, task, batch->chunks.size())});
  const FarmChunk& chunk = batch->chunks[static_cast<size_t>(task)];
  fmt::print(stderr, "facewarp: farm task {}: {} frames {}\n", task, batch->takes[static_cast<size_t>(chunk.take)].name,
             chunk.name());
  Progress progress("deforming frame");
  auto ran = run_farm_task(*batch, task, threads, [&](int done, int total) { progress(done, total); });
  if (!ran) return report_error(ran.error());
  fmt::print("chunk {} of {} done: {}\n", chunk.name(), batch->takes[static_cast<size_t>(chunk.take)].name,
             chunk_folder(*batch, task).string());
  return ok;
}

int collect_command(const std::vector<std::string>& words) {
  std::string path;
  std::optional<int> take;
  bool resubmit = false;
  CommandLine command_line("farm collect",
                           "Assemble the outputs of a batch's takes whose chunks are done (what the farm's "
                           "assembly job runs); the others' manifests say what is missing.");
  command_line.positional("BATCH", path, "the batch file (.json)");
  command_line.option("--take", take, "only this take (its number in the batch)").range(0, 1e9);
  command_line.flag("--resubmit", resubmit,
                    "on Slurm: submit again the take's chunks that failed with retries left, and its assembly");
  if (auto exit = command_line.parse(words)) return *exit;
  auto batch = load_batch(path);
  if (!batch) return report_error(batch.error());
  if (take && *take >= static_cast<int>(batch->takes.size()))
    return report_error(Error{fmt::format("{}: no take {} (the batch has {})", path, *take, batch->takes.size())});
  int incomplete = 0;
  for (int t = 0; t < static_cast<int>(batch->takes.size()); ++t) {
    if (take && t != *take) continue;
    const FarmTake& farm_take = batch->takes[static_cast<size_t>(t)];
    Progress progress(fmt::format("assembling {}, step", farm_take.name));
    auto collected = collect_farm_take(*batch, t, [&](int done, int total) { progress(done, total); });
    if (!collected) {
      fmt::print(stderr, "facewarp: {}: {}\n", farm_take.name, collected.error().message);
      ++incomplete;
      continue;
    }
    if (*collected) {
      fmt::print("{}: complete ({})\n", farm_take.name, (batch->output / farm_take.name).string());
      continue;
    }
    ++incomplete;
    if (!resubmit || !farm_take.error.empty()) {
      fmt::print("{}\n", describe_take(*batch, farm_status(*batch)[static_cast<size_t>(t)]));
      continue;
    }
    // Chunks whose task ran and failed (or was killed) and has retries left go again, with this take's
    // assembly after them; chunks cancelled before they ran are left to a resubmission of the batch.
    auto queue = slurm_queue(*batch);
    if (!queue) return report_error(queue.error());
    std::vector<int> retry;
    for (int c : chunks_to_run(*batch, batch->retries + 1, {t}))
      if (!queue->chunks.count(c) && chunk_starts(*batch, c) > 0) retry.push_back(c);
    if (retry.empty()) {
      fmt::print("{}\n", describe_take(*batch, farm_status(*batch, queue->chunks)[static_cast<size_t>(t)]));
      continue;
    }
    auto submission = submit_to_slurm(*batch, retry, {t}, this_executable());
    if (!submission) return report_error(submission.error());
    fmt::print("{}: {} chunks again (jobs {}), then its assembly (job {})\n", farm_take.name, retry.size(),
               fmt::join(submission->bake_jobs, ", "), fmt::join(submission->collect_jobs, ", "));
  }
  return incomplete == 0 ? ok : failed;
}

}  // namespace

std::vector<CliCommand> farm_commands() {
  return {{"farm submit",
           "  farm submit BATCH.json [--local N] [--partition P] [--time T] [--memory M] [--cpus C]\n"
           "      Bake a batch of scenes and takes on a Slurm cluster (chunks of frames as array tasks, each\n"
           "      take assembled when its chunks are done), or with --local N on this machine; only what is\n"
           "      not complete runs (docs/FARM.md).\n",
           submit_command},
          {"farm status",
           "  farm status BATCH.json [--json]\n"
           "      Per take: chunks done, running, failed and waiting, the failed chunks' errors.\n",
           status_command},
          {"farm task",
           "  farm task BATCH.json --task N [--threads N]\n"
           "      Bake one chunk of a batch (what each farm task runs).\n",
           task_command},
          {"farm collect",
           "  farm collect BATCH.json [--take N] [--resubmit]\n"
           "      Assemble the takes whose chunks are done (what the farm's assembly job runs).\n",
           collect_command}};
}

}  // namespace facewarp
