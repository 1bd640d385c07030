// The farm (app/farm.h): a batch of takes and scenes baked in chunks, on this machine and on a real
// one-machine Slurm cluster (tools/slurm.sh), gives the files `facewarp bake` writes for each take.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/farm.h"
#include "app/farm_batch.h"
#include "app/slurm.h"
#include "geometry/file_io.h"
#include "geometry/take_formats.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

const std::vector<std::string> scene_names = {"default", "default_mirrored"};
const std::vector<std::string> take_files = {"default_take.trc", "reversed.c3d", "damped.csv"};
// The outputs of every format, by folder, and how `facewarp bake` writes each.
const std::vector<std::pair<std::string, std::string>> formats = {
    {"obj", "--format obj"},   {"ply-binary", "--format ply --binary"},
    {"pc2", "--format pc2"},   {"mdd", "--format mdd"},
    {"usda", "--format usda"}, {"glb", "--format glb"}};

std::string stem(const std::string& file) {
  return std::filesystem::path(file).stem().string();
}

// Three takes of the default scene's marker set (as read, reversed in time, damped) in three formats, two
// takes that cannot be baked (not a take; markers of other names), and what `facewarp bake` makes of each
// good take on each of the two scenes: baked once for every test.
class Farm : public ::testing::Test {
 protected:
  // Made once for every test process of one build of facewarp (the tests run in processes of their own,
  // side by side): the first makes it under a lock, the others wait for it. One folder per build tree,
  // made again when its facewarp changes.
  static std::filesystem::path data() {
    return std::filesystem::temp_directory_path() / "facewarp-tests" /
           fmt::format("Farm.data-{:x}", std::hash<std::string>{}(FACEWARP_BINARY));
  }

  static void SetUpTestSuite() {
    const auto dir = data();
    std::filesystem::create_directories(dir.parent_path());
    const int lock = ::open((dir.string() + ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    ASSERT_GE(lock, 0);
    ASSERT_EQ(::flock(lock, LOCK_EX), 0);
    struct Unlock {
      int fd;
      ~Unlock() { ::close(fd); }
    } unlock{lock};
    std::error_code error;
    const std::string build =
        fmt::format("{}\n", std::filesystem::last_write_time(FACEWARP_BINARY, error).time_since_epoch().count());
    if (auto ready = read_file(dir / "ready"); ready && *ready == build) return;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    ASSERT_EQ(run("make-default " + quoted(dir)).exit_code, 0);
    auto take = load_take_file(dir / "default_take.trc");
    ASSERT_TRUE(take.ok());
    MarkerTake reversed = *take, damped = *take, renamed = *take;
    std::reverse(reversed.frames.begin(), reversed.frames.end());
    for (auto& frame : damped.frames)
      for (size_t m = 0; m < frame.size(); ++m) frame[m] = take->frames[0][m] + 0.7 * (frame[m] - take->frames[0][m]);
    for (auto& name : renamed.names) name = "other_" + name;
    ASSERT_TRUE(take_format_named("c3d")->save(dir / "reversed.c3d", reversed).ok());
    ASSERT_TRUE(take_format_named("csv")->save(dir / "damped.csv", damped).ok());
    ASSERT_TRUE(take_format_named("trc")->save(dir / "renamed.trc", renamed).ok());
    ASSERT_TRUE(write_file_atomically(dir / "broken.trc", "not a take\n").ok());
    for (const auto& scene : scene_names)
      for (const auto& take_file : take_files)
        for (const auto& [folder, options] : formats) {
          const auto out = dir / "plain" / scene / stem(take_file) / folder;
          auto baked = run(fmt::format("bake {} --take {} {} --out {}", quoted(dir / (scene + ".json")),
                                       quoted(dir / take_file), options, quoted(out)));
          ASSERT_EQ(baked.exit_code, 0) << baked.output;
        }
    ASSERT_TRUE(write_file_atomically(dir / "ready", build).ok());
  }

  // A batch over the data: the three good takes on both scenes, and `extra` jobs.
  static std::filesystem::path write_batch(const std::filesystem::path& dir, const std::string& extra = "",
                                           int retries = 1) {
    nlohmann::json takes = nlohmann::json::array();
    for (const auto& take : take_files) takes.push_back((data() / take).string());
    nlohmann::json batch = {
        {"format", "facewarp-batch"},
        {"version", 1},
        {"output", (dir / "out").string()},
        {"frames_per_chunk", 50},
        {"retries", retries},
        {"formats", {"obj", {{"format", "ply"}, {"binary", true}}, "pc2", "mdd", "usda", "glb"}},
        {"jobs",
         {{{"scenes", {(data() / "default.json").string(), (data() / "default_mirrored.json").string()}},
           {"takes", takes}}}}};
    if (!extra.empty()) batch["jobs"].push_back(nlohmann::json::parse(extra));
    const auto path = dir / "batch.json";
    EXPECT_TRUE(write_file_atomically(path, batch.dump(2)).ok());
    return path;
  }

  // Every file under `a` is under `b` with the same bytes, and `b`'s folder holds no other; `manifests`:
  // the bakes' manifests and take reports too (they name the take's file).
  static void expect_same_files(const std::filesystem::path& a, const std::filesystem::path& b, bool manifests) {
    std::set<std::string> names_a, names_b;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(a))
      if (entry.is_regular_file()) names_a.insert(std::filesystem::relative(entry.path(), a).string());
    for (const auto& entry : std::filesystem::recursive_directory_iterator(b))
      if (entry.is_regular_file()) names_b.insert(std::filesystem::relative(entry.path(), b).string());
    EXPECT_EQ(names_a, names_b) << a << " against " << b;
    for (const auto& name : names_a) {
      if (!manifests && (name == "bake.json" || name == "take_report.json")) continue;
      auto bytes_a = read_file(a / name), bytes_b = read_file(b / name);
      ASSERT_TRUE(bytes_a.ok() && bytes_b.ok()) << name;
      EXPECT_TRUE(*bytes_a == *bytes_b) << (b / name) << " differs from the plain bake's";
    }
  }

  // Each good take's outputs equal `facewarp bake`'s, and its manifest says it is complete. `copies`: the
  // batch bakes copies of the takes (the manifests name other files).
  static void expect_plain_outputs(const std::filesystem::path& out, bool copies = false) {
    for (const auto& scene : scene_names)
      for (const auto& take : take_files) {
        const auto folder = out / scene / stem(take);
        for (const auto& [format, options] : formats)
          expect_same_files(data() / "plain" / scene / stem(take) / format, folder / format, !copies);
        auto manifest = nlohmann::json::parse(*read_file(folder / "take.json"));
        EXPECT_TRUE(manifest["complete"].get<bool>()) << folder;
      }
  }

  static nlohmann::json status(const std::filesystem::path& batch) {
    auto ran = run("farm status --json " + quoted(batch));
    EXPECT_EQ(ran.exit_code, 0) << ran.output;
    const auto document = nlohmann::json::parse(ran.output);
    nlohmann::json by_take = nlohmann::json::object();
    for (const auto& take : document["takes"]) by_take[take["take"].get<std::string>()] = take;
    by_take["slurm_jobs"] = document["slurm_jobs"];
    return by_take;
  }

  // The local runner's task logs: which chunks ran.
  static std::set<std::string> task_logs(const std::filesystem::path& out) {
    std::set<std::string> names;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(out / ".farm" / "logs", error))
      if (entry.path().filename().string().starts_with("local-task-")) names.insert(entry.path().filename().string());
    return names;
  }
};

TEST_F(Farm, BatchErrorsNameTheFileAndLine) {
  const auto dir = test::temporary_dir();
  auto refused = [&](const std::string& text, const std::string& expected) {
    ASSERT_TRUE(write_file_atomically(dir / "batch.json", text).ok());
    auto batch = load_batch(dir / "batch.json");
    ASSERT_FALSE(batch.ok()) << text;
    EXPECT_NE(batch.error().message.find(expected), std::string::npos) << batch.error().message;
  };
  refused("{\"output\": \"o\", \"formats\": [\"pc2\"],\n \"jobz\": []}", "batch.json:2: unknown key 'jobz'");
  refused("{\"output\": \"o\",\n \"formats\": [\"fbx\"], \"jobs\": [{\"scene\": \"a.json\"}]}",
          "batch.json:2: unknown format 'fbx'");
  refused("{\"output\": \"o\", \"formats\": [\"pc2\", \"pc2\"], \"jobs\": [{\"scene\": \"a.json\"}]}",
          "two outputs write to the folder 'pc2'");
  refused("{\"output\": \"o\", \"formats\": [\"pc2\"]}", "a batch needs \"jobs\"");
  refused("{\"output\": \"o\", \"formats\": [\"pc2\"], \"frames_per_chunk\": 0, \"jobs\": [{\"scene\": \"a.json\"}]}",
          "\"frames_per_chunk\" must be a whole number from 1");
  refused(fmt::format("{{\"output\": \"o\", \"formats\": [\"pc2\"], \"jobs\": [{{\"scene\": \"{0}\", \"takes\": "
                      "[\"{1}\", \"{1}\"]}}]}}",
                      (data() / "default.json").string(), (data() / "default_take.trc").string()),
          "two takes bake into default/default_take");
}

TEST_F(Farm, TheShippedBatchPlansTheDefaultScenes) {
  const auto dir = test::temporary_dir();
  std::filesystem::create_directories(dir / "scenes");
  for (const char* file :
       {"farm_batch.json", "default.json", "default_mirrored.json", "default_head.obj", "default_take.trc"})
    std::filesystem::copy_file(test::source_dir() / "scenes" / file, dir / "scenes" / file);
  auto batch = load_batch(dir / "scenes/farm_batch.json");
  ASSERT_TRUE(batch.ok()) << batch.error().message;
  EXPECT_EQ(batch->output, dir / "out/farm");
  ASSERT_EQ(batch->takes.size(), 2u);
  EXPECT_EQ(batch->takes[1].name, "default_mirrored/default_take");
  EXPECT_TRUE(batch->takes[0].error.empty()) << batch->takes[0].error;
  EXPECT_EQ(batch->chunks.size(), 6u);  // 144 frames, chunks of 50
  ASSERT_TRUE(batch->render.has_value());
  EXPECT_TRUE(batch->render->video);
  EXPECT_EQ(batch->formats.size(), 3u);
}

TEST_F(Farm, LocalWorkersBakeWhatThePlainBakeDoesAndABrokenTakeFailsAlone) {
  const auto dir = test::temporary_dir();
  const auto batch = write_batch(
      dir, fmt::format("{{\"scene\": \"{}\", \"takes\": [\"{}\", \"{}\"]}}", (data() / "default.json").string(),
                       (data() / "broken.trc").string(), (data() / "renamed.trc").string()));
  auto ran = run("farm submit --local 2 " + quoted(batch));
  EXPECT_EQ(ran.exit_code, 1) << ran.output;  // two takes failed
  EXPECT_NE(ran.output.find("default/broken: failed"), std::string::npos) << ran.output;
  expect_plain_outputs(dir / "out");
  // The take that cannot be read: its error, in its manifest and the status.
  auto broken = nlohmann::json::parse(*read_file(dir / "out/default/broken/take.json"));
  EXPECT_FALSE(broken["complete"].get<bool>());
  EXPECT_NE(broken["error"].get<std::string>().find("broken.trc"), std::string::npos) << broken.dump();
  const auto states = status(batch);
  EXPECT_NE(states["default/broken"]["error"].get<std::string>().find("broken.trc"), std::string::npos);
  // The take whose markers the scene does not know: each chunk tried twice (one retry), its error kept.
  const auto& renamed = states["default/renamed"];
  EXPECT_FALSE(renamed["complete"].get<bool>());
  ASSERT_EQ(renamed["chunks"].size(), 3u);
  for (const auto& chunk : renamed["chunks"]) {
    EXPECT_EQ(chunk["state"], "failed");
    EXPECT_EQ(chunk["attempts"], 2);
    EXPECT_NE(chunk["error"].get<std::string>().find("other_"), std::string::npos) << chunk.dump();
  }
  for (const auto& scene : scene_names)
    for (const auto& take : take_files) EXPECT_TRUE(states[scene + "/" + stem(take)]["complete"].get<bool>());
  // Nothing left to do: a resubmission runs nothing of the complete takes.
  const auto before = task_logs(dir / "out");
  std::filesystem::remove_all(dir / "out/.farm/logs");
  ran = run("farm submit --local 2 " + quoted(batch));
  for (const auto& log : task_logs(dir / "out"))
    EXPECT_TRUE(log == "local-task-18.log" || log == "local-task-19.log" || log == "local-task-20.log") << log;
  EXPECT_FALSE(before.empty());
}

TEST_F(Farm, AResubmissionRunsOnlyWhatIsMissingOrStale) {
  const auto dir = test::temporary_dir();
  std::filesystem::create_directories(dir / "takes");
  for (const auto& take : take_files) std::filesystem::copy_file(data() / take, dir / "takes" / take);
  const auto batch = write_batch(dir);
  // The batch's takes are this test's copies.
  auto text = *read_file(batch);
  for (const auto& take : take_files) {
    const std::string from = (data() / take).string(), to = (dir / "takes" / take).string();
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  }
  ASSERT_TRUE(write_file_atomically(batch, text).ok());
  auto planned = load_batch(batch);
  ASSERT_TRUE(planned.ok()) << planned.error().message;
  ASSERT_EQ(planned->chunks.size(), 18u);  // 6 takes of 144 frames, chunks of 50
  // Every chunk but one baked by its task; one task killed in the middle left its partial folder (a
  // complete-looking manifest inside): the chunk is not done.
  for (int c = 0; c < 18; ++c) {
    if (c == 4) continue;
    ASSERT_EQ(run(fmt::format("farm task {} --task {}", quoted(batch), c)).exit_code, 0);
  }
  const auto chunk = chunk_folder(*planned, 4);
  const auto partial = chunk.parent_path() / ("." + chunk.filename().string() + ".partial-host-999999");
  std::filesystem::create_directories(partial);
  ASSERT_TRUE(write_file_atomically(partial / "chunk.json", "{\"complete\": true}").ok());
  EXPECT_EQ(chunks_to_run(*planned), std::vector<int>{4});
  auto ran = run("farm submit --local 2 " + quoted(batch));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  EXPECT_EQ(task_logs(dir / "out"), std::set<std::string>{"local-task-4.log"});
  EXPECT_FALSE(std::filesystem::exists(partial));
  expect_plain_outputs(dir / "out", true);
  // A take changed on disk is stale: baked again, and only it.
  std::filesystem::remove_all(dir / "out/.farm/logs");
  auto damped = load_take_file(dir / "takes/damped.csv");
  ASSERT_TRUE(damped.ok());
  damped->frames[10][0].x += 0.5;
  ASSERT_TRUE(take_format_named("csv")->save(dir / "takes/damped.csv", *damped).ok());
  EXPECT_FALSE(status(batch)["default/damped"]["complete"].get<bool>());
  EXPECT_TRUE(status(batch)["default/reversed"]["complete"].get<bool>());
  ran = run("farm submit --local 2 " + quoted(batch));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  // The damped take's three chunks on each scene: tasks 12-14 and 15-17 are default_mirrored's; 6-8 default's.
  EXPECT_EQ(task_logs(dir / "out"),
            (std::set<std::string>{"local-task-6.log", "local-task-7.log", "local-task-8.log", "local-task-15.log",
                                   "local-task-16.log", "local-task-17.log"}));
}

TEST_F(Farm, RendersAreChunkedAndTheirVideoJoinedAsARenderWritesThem) {
  const auto dir = test::temporary_dir();
  nlohmann::json batch = {
      {"output", (dir / "out").string()},
      {"frames_per_chunk", 50},
      {"formats", {"pc2"}},
      {"render", {{"size", "160x120"}, {"overlay", "markers"}, {"video", true}}},
      {"jobs",
       {{{"scene", (data() / "default.json").string()},
         {"takes", {(data() / "default_take.trc").string(), (data() / "reversed.c3d").string()}}}}}};
  ASSERT_TRUE(write_file_atomically(dir / "batch.json", batch.dump(2)).ok());
  auto ran = run("farm submit --local 2 " + quoted(dir / "batch.json"));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  for (const std::string take : {"default_take.trc", "reversed.c3d"}) {
    const auto plain = dir / "plain" / stem(take);
    auto rendered = run(fmt::format("render {} --take {} --out {} --size 160x120 --overlay markers --video {}",
                                    quoted(data() / "default.json"), quoted(data() / take), quoted(plain),
                                    quoted(plain / "take.mp4")));
    ASSERT_EQ(rendered.exit_code, 0) << rendered.output;
    const auto farm = dir / "out/default" / stem(take) / "render";
    ASSERT_TRUE(std::filesystem::exists(farm / "render.json"));
    std::filesystem::copy_file(farm / "render.json", plain / "render.json");
    expect_same_files(plain, farm, true);
    expect_same_files(data() / "plain/default" / stem(take) / "pc2", dir / "out/default" / stem(take) / "pc2", true);
  }
}

TEST_F(Farm, HowSlurmEndedATaskIsReadFromItsLog) {
  const auto dir = test::temporary_dir();
  auto batch = load_batch(write_batch(dir, "", 0));
  ASSERT_TRUE(batch.ok()) << batch.error().message;
  // Chunk 4's task started once and Slurm cancelled it; chunk 5's ran out of time in an earlier job and
  // was cancelled in a later one: the later counts.
  std::filesystem::create_directories(chunk_folder(*batch, 4).parent_path());
  for (int c : {4, 5}) ASSERT_TRUE(write_file_atomically(chunk_folder(*batch, c).string() + ".attempt", "1\n").ok());
  const auto jobs = batch->farm_folder() / "jobs", logs = farm_log_folder(*batch);
  ASSERT_TRUE(write_file_atomically(jobs / "77.json", R"({"job": "77", "kind": "bake", "items": [4, 5]})").ok());
  ASSERT_TRUE(write_file_atomically(jobs / "9.json", R"({"job": "9", "kind": "bake", "items": [5]})").ok());
  ASSERT_TRUE(write_file_atomically(logs / "bake-77_0.log",
                                    "facewarp: deforming frame 3/50 (6%)\nslurmstepd-vm: error: *** JOB 78 ON vm "
                                    "CANCELLED AT 2026-12-25T14:49:45 ***\n")
                  .ok());
  ASSERT_TRUE(write_file_atomically(logs / "bake-77_1.log",
                                    "slurmstepd: error: *** JOB 79 ON vm CANCELLED AT "
                                    "2026-12-25T15:00:00 ***\n")
                  .ok());
  ASSERT_TRUE(write_file_atomically(logs / "bake-9_0.log",
                                    "slurmstepd: error: *** JOB 9 ON vm CANCELLED AT "
                                    "2026-12-25T10:00:00 DUE TO TIME LIMIT ***\n")
                  .ok());
  const auto endings = slurm_endings(*batch);
  ASSERT_EQ(endings.size(), 2u);
  EXPECT_NE(endings.at(4).find("cancelled at 2026-12-25T14:49:45"), std::string::npos) << endings.at(4);
  EXPECT_NE(endings.at(5).find("cancelled at 2026-12-25T15:00:00"), std::string::npos) << endings.at(5);
  const auto statuses = farm_status(*batch, {}, endings);
  const auto& chunk = statuses[static_cast<size_t>(batch->chunks[4].take)].chunks[1];
  EXPECT_EQ(chunk.state, ChunkState::failed);
  EXPECT_NE(chunk.error.find("its task ended without a result: cancelled at 2026-12-25T14:49:45"), std::string::npos)
      << chunk.error;
}

// Slurm is there when tools/slurm.sh started it (as .ci/run does); FACEWARP_SLURM_REQUIRED=1 makes its
// absence a failure.
bool slurm_running() {
  return test::run_command("sinfo --noheader --format=%T").output.find("idle") != std::string::npos ||
         test::run_command("sinfo --noheader --format=%T").output.find("mixed") != std::string::npos;
}

#define FACEWARP_REQUIRE_SLURM()                                                                    \
  do {                                                                                              \
    if (!slurm_running()) {                                                                         \
      const char* required = std::getenv("FACEWARP_SLURM_REQUIRED");                                \
      if (required && std::string(required) == "1") {                                               \
        FAIL() << "no Slurm cluster answers (tools/slurm.sh start)";                                \
      }                                                                                             \
      GTEST_SKIP() << "no Slurm cluster answers here; `tools/slurm.sh start` (as root) starts one"; \
    }                                                                                               \
  } while (false)

// Waits until none of the batch's jobs is queued or running (at most `seconds`).
bool wait_for_batch(const std::filesystem::path& batch, int seconds) {
  // Once a second: `farm status` takes CPU from the tasks it watches.
  for (int waited = 0; waited < seconds; ++waited) {
    auto ran = run("farm status --json " + quoted(batch));
    if (ran.exit_code == 0 && nlohmann::json::parse(ran.output)["slurm_jobs"].empty()) return true;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  return false;
}

TEST_F(Farm, OnSlurmACancelledTaskIsRunAgainAloneOnResubmission) {
  FACEWARP_REQUIRE_SLURM();
  const auto dir = test::temporary_dir();
  const auto batch = write_batch(dir,
                                 fmt::format("{{\"scene\": \"{}\", \"take\": \"{}\"}}",
                                             (data() / "default.json").string(), (data() / "broken.trc").string()),
                                 0);
  auto ran = run("farm submit " + quoted(batch));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  ASSERT_NE(ran.output.find("submitted 18 chunk tasks of 6 takes"), std::string::npos) << ran.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "batch.bake.sbatch"));
  EXPECT_TRUE(std::filesystem::exists(dir / "batch.collect.sbatch"));
  // The last chunk task (default_mirrored/damped, frames 101-144), cancelled while it waits for a CPU.
  const auto at = ran.output.find("(jobs ");
  ASSERT_NE(at, std::string::npos);
  const std::string job = ran.output.substr(at + 6, ran.output.find(')', at) - at - 6);
  ASSERT_EQ(test::run_command("scancel " + job + "_17").exit_code, 0);
  ASSERT_TRUE(wait_for_batch(batch, 240)) << *read_file(batch);
  auto states = status(batch);
  EXPECT_FALSE(states["default_mirrored/damped"]["complete"].get<bool>());
  EXPECT_EQ(states["default_mirrored/damped"]["chunks"][2]["state"], "waiting");
  EXPECT_TRUE(states["default/damped"]["complete"].get<bool>());
  EXPECT_NE(states["default/broken"]["error"].get<std::string>().find("broken.trc"), std::string::npos);
  // Resubmitted: only the cancelled chunk runs, then its take's assembly.
  ran = run("farm submit " + quoted(batch));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  EXPECT_NE(ran.output.find("submitted 1 chunk tasks of 1 takes"), std::string::npos) << ran.output;
  ASSERT_TRUE(wait_for_batch(batch, 120));
  expect_plain_outputs(dir / "out");
  ran = run("farm submit " + quoted(batch));
  EXPECT_NE(ran.output.find("nothing to do"), std::string::npos) << ran.output;
}

}  // namespace
}  // namespace facewarp
