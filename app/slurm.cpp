#include "app/slurm.h"

#include <chrono>
#include <sstream>

#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/farm.h"
#include "app/processes.h"
#include "geometry/file_io.h"

namespace facewarp {

namespace {

std::filesystem::path jobs_folder(const Batch& batch) {
  return batch.farm_folder() / "jobs";
}

// A path as one word of a shell script.
std::string quoted(const std::string& word) {
  std::string text = "'";
  for (char c : word) text += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return text + "'";
}

std::filesystem::path script_path(const Batch& batch, const char* kind) {
  return batch.path.parent_path() / (batch.path.stem().string() + "." + kind + ".sbatch");
}

std::string script_text(const Batch& batch, const std::string& kind, const std::filesystem::path& executable) {
  const bool bake = kind == "bake";
  std::string text = "#!/bin/bash\n";
  text += bake ? "# facewarp farm: each array task bakes one chunk of one take's frames into the batch's farm folder.\n"
               : "# facewarp farm: each array task assembles one take's outputs from its chunks, and resubmits\n"
                 "# chunks that failed while they have retries left.\n";
  text += fmt::format("# Batch: {}\n", batch.path.string());
  text += fmt::format(
      "# Submitted by `facewarp farm submit` as: sbatch --array=0-N {} LIST\n"
      "# where LIST holds the batch's {} numbers, one per line (line K for array task K).\n",
      script_path(batch, kind.c_str()).filename().string(), bake ? "task" : "take");
  text += fmt::format("#SBATCH --job-name=facewarp-{}\n", kind);
  text += fmt::format("#SBATCH --output={}\n", (farm_log_folder(batch) / (kind + "-%A_%a.log")).string());
  if (!batch.slurm.partition.empty()) text += fmt::format("#SBATCH --partition={}\n", batch.slurm.partition);
  text += fmt::format("#SBATCH --time={}\n", batch.slurm.time);
  text += fmt::format("#SBATCH --mem={}\n", batch.slurm.memory);
  text += fmt::format("#SBATCH --cpus-per-task={}\n", bake ? batch.slurm.cpus : 1);
  text += "set -euo pipefail\n";
  text += "item=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" \"$1\")\n";
  if (bake)
    text += fmt::format("exec {} farm task {} --task \"$item\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
                        quoted(executable.string()), quoted(batch.path.string()));
  else
    text += fmt::format("exec {} farm collect {} --take \"$item\" --resubmit\n", quoted(executable.string()),
                        quoted(batch.path.string()));
  return text;
}

// Submits one array job over `items`; its job id.
Expected<std::string> submit_array(const Batch& batch, const std::string& kind, const std::vector<int>& items,
                                   const std::vector<std::string>& after) {
  static int submissions = 0;
  const auto stamp = std::chrono::system_clock::now().time_since_epoch().count();
  const auto list = jobs_folder(batch) / fmt::format("{}-{}-{}-{}.list", kind, stamp, ::getpid(), ++submissions);
  if (auto saved = write_file_atomically(list, fmt::format("{}\n", fmt::join(items, "\n"))); !saved)
    return saved.error();
  std::vector<std::string> argv = {"sbatch", "--parsable", fmt::format("--array=0-{}", items.size() - 1)};
  if (!after.empty()) argv.push_back(fmt::format("--dependency=afterany:{}", fmt::join(after, ":")));
  argv.push_back(script_path(batch, kind.c_str()).string());
  argv.push_back(list.string());
  auto ran = run_process(argv);
  if (!ran) return ran.error();
  std::string output = ran->output;
  while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
  if (ran->status != 0) return Error{fmt::format("sbatch refused the {} job: {}", kind, output)};
  // "ID" or "ID;CLUSTER", possibly after warnings on lines of their own.
  std::string id = output.substr(output.rfind('\n') == std::string::npos ? 0 : output.rfind('\n') + 1);
  id = id.substr(0, id.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    return Error{fmt::format("sbatch answered '{}', not a job id", output)};
  nlohmann::json record = {{"job", id}, {"kind", kind}, {"items", items}, {"list", list.string()}};
  if (auto saved = write_file_atomically(jobs_folder(batch) / (id + ".json"), record.dump(2) + "\n"); !saved)
    return saved.error();
  return id;
}

// The batch's submitted jobs (.farm/jobs/ID.json), by job id.
std::map<std::string, nlohmann::json> job_records(const Batch& batch) {
  std::map<std::string, nlohmann::json> records;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(jobs_folder(batch), error)) {
    if (entry.path().extension() != ".json") continue;
    auto text = read_file(entry.path());
    if (!text) continue;
    auto record = nlohmann::json::parse(*text, nullptr, false);
    if (record.is_object() && record.contains("job") && record["items"].is_array())
      records[record.value("job", "")] = record;
  }
  return records;
}

}  // namespace

std::filesystem::path bake_script_path(const Batch& batch) {
  return script_path(batch, "bake");
}

std::filesystem::path collect_script_path(const Batch& batch) {
  return script_path(batch, "collect");
}

bool slurm_available() {
  auto ran = run_process({"squeue", "--version"});
  auto sbatch = run_process({"sbatch", "--version"});
  return ran && ran->status == 0 && sbatch && sbatch->status == 0;
}

Expected<SlurmQueue> slurm_queue(const Batch& batch) {
  SlurmQueue queue;
  const auto records = job_records(batch);
  if (records.empty()) return queue;
  auto ran = run_process({"squeue", "--noheader", "--array", "--format=%i %t"});
  if (!ran) return ran.error();
  if (ran->status != 0) return Error{fmt::format("squeue failed: {}", ran->output)};
  std::istringstream lines(ran->output);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string id, state;
    words >> id >> state;
    const size_t underscore = id.find('_');
    const std::string job = id.substr(0, underscore);
    auto record = records.find(job);
    if (record == records.end()) continue;
    queue.jobs.insert(job);
    const auto& items = record->second["items"];
    auto add = [&](size_t index) {
      if (index >= items.size()) return;
      (record->second.value("kind", "") == "bake" ? queue.chunks : queue.takes).insert(items[index].get<int>());
    };
    if (underscore == std::string::npos) continue;
    const std::string element = id.substr(underscore + 1);
    if (element.starts_with("[")) {  // a range not yet expanded: "[3-9%2]"
      size_t first = 0, last = 0;
      if (std::sscanf(element.c_str(), "[%zu-%zu", &first, &last) == 2)
        for (size_t i = first; i <= last; ++i) add(i);
      else if (std::sscanf(element.c_str(), "[%zu", &first) == 1)
        add(first);
    } else {
      try {
        add(std::stoul(element));
      } catch (const std::exception&) {
      }
    }
  }
  return queue;
}

std::map<int, std::string> slurm_endings(const Batch& batch) {
  std::map<int, std::pair<long long, std::string>> latest;  // chunk → (job, how)
  for (const auto& [job, record] : job_records(batch)) {
    if (record.value("kind", "") != "bake") continue;
    long long number = 0;
    try {
      number = std::stoll(job);
    } catch (const std::exception&) {
      continue;
    }
    const auto& items = record["items"];
    for (size_t k = 0; k < items.size(); ++k) {
      const auto log = farm_log_folder(batch) / fmt::format("bake-{}_{}.log", job, k);
      auto output = read_file(log);
      if (!output) continue;
      const size_t at = output->rfind("*** JOB ");
      if (at == std::string::npos) continue;
      std::string line = output->substr(at, output->find('\n', at) - at);
      std::string how =
          line.find("TIME LIMIT") != std::string::npos ? "out of time"
          : line.find("MEMORY") != std::string::npos   ? "out of memory"
          : line.find("CANCELLED") != std::string::npos
              ? "cancelled" + (line.find(" AT ") != std::string::npos ? " at " + line.substr(line.find(" AT ") + 4, 19)
                                                                      : std::string())
              : line;
      const int chunk = items[k].get<int>();
      if (!latest.count(chunk) || latest[chunk].first < number)
        latest[chunk] = {number, fmt::format("{} (log: {})", how, log.string())};
    }
  }
  std::map<int, std::string> endings;
  for (const auto& [chunk, ending] : latest) endings[chunk] = ending.second;
  return endings;
}

Expected<SlurmSubmission> submit_to_slurm(const Batch& batch, const std::vector<int>& chunks,
                                          const std::vector<int>& takes, const std::filesystem::path& executable) {
  std::error_code error;
  std::filesystem::create_directories(jobs_folder(batch), error);
  std::filesystem::create_directories(farm_log_folder(batch), error);
  if (error)
    return Error{fmt::format("{}: cannot create the folder: {}", batch.farm_folder().string(), error.message())};
  for (const char* kind : {"bake", "collect"})
    if (auto saved = write_file_atomically(script_path(batch, kind), script_text(batch, kind, executable)); !saved)
      return saved.error();
  SlurmSubmission submission;
  const size_t size = static_cast<size_t>(std::max(1, batch.slurm.max_array));
  std::map<int, std::vector<std::string>> tasks_of_take;  // "JOB_INDEX" of each submitted chunk, by take
  for (size_t start = 0; start < chunks.size(); start += size) {
    std::vector<int> part(chunks.begin() + static_cast<long>(start),
                          chunks.begin() + static_cast<long>(std::min(chunks.size(), start + size)));
    auto id = submit_array(batch, "bake", part, {});
    if (!id) return id.error();
    submission.bake_jobs.push_back(*id);
    for (size_t k = 0; k < part.size(); ++k)
      tasks_of_take[batch.chunks[static_cast<size_t>(part[k])].take].push_back(fmt::format("{}_{}", *id, k));
  }
  for (int take : takes) {
    auto id = submit_array(batch, "collect", {take}, tasks_of_take[take]);
    if (!id) return id.error();
    submission.collect_jobs.push_back(*id);
  }
  return submission;
}

}  // namespace facewarp
