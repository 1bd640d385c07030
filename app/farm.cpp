#include "app/farm.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/processes.h"
#include "app/scene.h"
#include "app/version.h"
#include "geometry/file_io.h"

namespace facewarp {

using nlohmann::ordered_json;

namespace {

static_assert(std::endian::native == std::endian::little, "frames.f64 is little-endian");

constexpr const char* chunk_manifest_name = "chunk.json";
constexpr const char* take_manifest_name = "take.json";
constexpr const char* frames_file_name = "frames.f64";

// FNV-1a, 64 bits.
struct Hash {
  unsigned long long value = 14695981039346656037ull;
  void add(std::string_view bytes) {
    for (unsigned char c : bytes) {
      value ^= c;
      value *= 1099511628211ull;
    }
    add_separator();
  }
  void add_separator() {
    value ^= 0xff;
    value *= 1099511628211ull;
  }
  void add_file(const std::filesystem::path& path);
};

// A file's hash, read once per process for its size and time: the takes of a batch share a few scenes
// and meshes, and a status or a submission fingerprints every take.
unsigned long long file_hash(const std::filesystem::path& path) {
  static std::mutex mutex;
  static std::map<std::string, std::pair<std::string, unsigned long long>> known;  // path → (stamp, hash)
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  const auto written = std::filesystem::last_write_time(path, error);
  const std::string stamp = error ? "" : fmt::format("{} {}", size, written.time_since_epoch().count());
  {
    std::lock_guard lock(mutex);
    if (auto found = known.find(path.string()); !stamp.empty() && found != known.end() && found->second.first == stamp)
      return found->second.second;
  }
  Hash hash;
  auto text = read_file(path);
  hash.add(text ? *text : "unreadable " + path.string());
  std::lock_guard lock(mutex);
  if (!stamp.empty()) known[path.string()] = {stamp, hash.value};
  return hash.value;
}

void Hash::add_file(const std::filesystem::path& path) {
  if (path.empty()) return add("");
  add(fmt::format("{:016x}", file_hash(path)));
}

std::filesystem::path take_folder(const Batch& batch, int take) {
  return batch.output / batch.takes[static_cast<size_t>(take)].name;
}

std::optional<ordered_json> read_json(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return std::nullopt;
  auto document = ordered_json::parse(*text, nullptr, false);
  if (!document.is_object()) return std::nullopt;
  return document;
}

Expected<bool> write_json(const std::filesystem::path& path, const ordered_json& document) {
  return write_file_atomically(path, document.dump(2) + "\n");
}

bool chunk_done(const std::filesystem::path& folder, const std::string& fingerprint) {
  auto manifest = read_json(folder / chunk_manifest_name);
  return manifest && manifest->value("complete", false) && manifest->value("fingerprint", "") == fingerprint;
}

std::filesystem::path side_file(const Batch& batch, int chunk, const char* suffix) {
  const auto folder = chunk_folder(batch, chunk);
  return folder.parent_path() / (folder.filename().string() + suffix);
}

// The batch's first format, for what does not depend on the format (a default when the batch only renders).
const FarmFormat& first_format(const Batch& batch) {
  static const FarmFormat none;
  return batch.formats.empty() ? none : batch.formats[0];
}

bool take_complete(const Batch& batch, int take, const std::string& fingerprint) {
  const auto folder = take_folder(batch, take);
  auto manifest = read_json(folder / take_manifest_name);
  if (!manifest || !manifest->value("complete", false) || manifest->value("fingerprint", "") != fingerprint)
    return false;
  for (const FarmFormat& format : batch.formats) {
    auto bake = read_json(folder / format.folder / bake_manifest_name);
    if (!bake || !bake->value("complete", false)) return false;
  }
  if (batch.render) {
    auto render = read_json(folder / batch.render->folder / "render.json");
    if (!render || !render->value("complete", false)) return false;
  }
  return true;
}

// A chunk's deformed frames, as its task wrote them: a header (magic, vertices, first frame, count) and
// the positions as little-endian doubles, frame after frame.
struct FramesHeader {
  char magic[8] = {'F', 'W', 'F', 'R', 'A', 'M', 'E', 'S'};
  std::uint32_t version = 1;
  std::uint32_t vertices = 0;
  std::int32_t first = 0;
  std::int32_t count = 0;
};

class FramesFile {
 public:
  static Expected<FramesFile> open(const std::filesystem::path& path, size_t vertices) {
    FramesFile file;
    file.path_ = path;
    file.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (file.fd_ < 0) return Error{fmt::format("{}: cannot open the chunk's frames", path.string())};
    FramesHeader header, expected;
    if (::pread(file.fd_, &header, sizeof header, 0) != static_cast<ssize_t>(sizeof header) ||
        std::memcmp(header.magic, expected.magic, sizeof header.magic) != 0 || header.version != 1 ||
        header.vertices != vertices)
      return Error{fmt::format("{}: not the chunk's frames of {} vertices", path.string(), vertices)};
    std::error_code error;
    if (std::filesystem::file_size(path, error) !=
        sizeof header + static_cast<size_t>(header.count) * vertices * sizeof(glm::dvec3))
      return Error{fmt::format("{}: cut short", path.string())};
    file.header_ = header;
    return file;
  }
  FramesFile() = default;
  FramesFile(FramesFile&& other) noexcept { *this = std::move(other); }
  FramesFile& operator=(FramesFile&& other) noexcept {
    std::swap(fd_, other.fd_);
    std::swap(path_, other.path_);
    header_ = other.header_;
    return *this;
  }
  ~FramesFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool holds(int frame) const { return fd_ >= 0 && frame >= header_.first && frame < header_.first + header_.count; }
  Expected<bool> read(int frame, std::vector<glm::dvec3>& positions) const {
    positions.resize(header_.vertices);
    const size_t bytes = positions.size() * sizeof(glm::dvec3);
    const off_t at = static_cast<off_t>(sizeof(FramesHeader) + static_cast<size_t>(frame - header_.first) * bytes);
    if (::pread(fd_, positions.data(), bytes, at) != static_cast<ssize_t>(bytes))
      return Error{fmt::format("{}: cannot read frame {}", path_.string(), frame)};
    return true;
  }

 private:
  int fd_ = -1;
  std::filesystem::path path_;
  FramesHeader header_;
};

// Writes a chunk's frames as they are deformed.
Expected<bool> write_frames(const std::filesystem::path& path, BakeSetup& setup,
                            const std::function<void(int, int)>& progress) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return Error{fmt::format("{}: cannot write", path.string())};
  FramesHeader header;
  header.vertices = static_cast<std::uint32_t>(setup.pipeline.mesh.positions.size());
  header.first = setup.first_frame;
  header.count = setup.last_frame - setup.first_frame + 1;
  bool written = std::fwrite(&header, sizeof header, 1, file) == 1;
  const int first_index = setup.first_frame - setup.animation.take.first_frame;
  for (int i = 0; i < header.count && written; ++i) {
    const auto& positions = setup.deform(first_index + i);
    written = std::fwrite(positions.data(), sizeof(glm::dvec3), positions.size(), file) == positions.size();
    if (progress) progress(i + 1, header.count);
  }
  written = std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0 && written;
  written = std::fclose(file) == 0 && written;
  if (!written) return Error{fmt::format("{}: cannot write the frames (disk full?)", path.string())};
  return true;
}

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "host";
  return name;
}

}  // namespace

int chunk_starts(const Batch& batch, int chunk) {
  auto text = read_file(side_file(batch, chunk, ".attempt"));
  if (!text) return 0;
  try {
    return std::stoi(*text);
  } catch (const std::exception&) {
    return 0;
  }
}

std::string take_fingerprint(const Batch& batch, int take_index) {
  const FarmTake& take = batch.takes[static_cast<size_t>(take_index)];
  Hash hash;
  hash.add(FACEWARP_VERSION);
  hash.add(FACEWARP_GIT_COMMIT);
  hash.add_file(take.scene);
  auto scene = load_scene(take.scene);
  hash.add_file(scene ? scene->resolve(scene->mesh) : std::filesystem::path());
  if (scene && take.names.empty() && !scene->animation_options.names_file.empty())
    hash.add_file(scene->resolve(scene->animation_options.names_file));
  hash.add_file(take.take);
  hash.add_file(take.names);
  ordered_json options = {{"frames_per_chunk", batch.frames_per_chunk},
                          {"deformer", batch.deformer ? to_string(*batch.deformer) : ""},
                          {"examples", batch.examples ? (*batch.examples ? 1 : 0) : -1},
                          {"own_take", take.own_take}};
  for (const FarmFormat& format : batch.formats)
    options["formats"].push_back({to_string(format.format), format.binary, format.up, format.units,
                                  format.tolerance ? *format.tolerance : -1.0, format.max_targets, format.folder});
  if (const auto& render = batch.render)
    options["render"] = {render->size,     render->overlay, render->shading,
                         render->wrinkles, render->video,   render->folder};
  hash.add(options.dump());
  return fmt::format("{:016x}", hash.value);
}

BakeRequest farm_bake_request(const Batch& batch, int take_index, const FarmFormat& format, const std::string& frames,
                              int threads) {
  const FarmTake& take = batch.takes[static_cast<size_t>(take_index)];
  BakeRequest request;
  request.scene = take.scene;
  if (!take.own_take) request.take = take.take;
  request.names = take.names;
  request.format = format.format;
  request.binary = format.binary;
  request.up = format.up;
  request.units = format.units;
  request.tolerance = format.tolerance;
  request.max_targets = format.max_targets;
  request.deformer = batch.deformer;
  request.examples = batch.examples;
  request.frames = frames;
  request.threads = threads;
  return request;
}

std::filesystem::path chunk_folder(const Batch& batch, int chunk) {
  const FarmChunk& c = batch.chunks[static_cast<size_t>(chunk)];
  return batch.farm_folder() / "chunks" / batch.takes[static_cast<size_t>(c.take)].name / c.name();
}

std::filesystem::path farm_log_folder(const Batch& batch) {
  return batch.farm_folder() / "logs";
}

Expected<bool> run_farm_task(const Batch& batch, int chunk, int threads,
                             const std::function<void(int, int)>& progress) {
  if (chunk < 0 || chunk >= static_cast<int>(batch.chunks.size()))
    return Error{fmt::format("{}: no task {} (the batch has {})", batch.path.string(), chunk, batch.chunks.size())};
  const FarmChunk& c = batch.chunks[static_cast<size_t>(chunk)];
  const FarmTake& take = batch.takes[static_cast<size_t>(c.take)];
  const std::string fingerprint = take_fingerprint(batch, c.take);
  const std::filesystem::path folder = chunk_folder(batch, chunk);
  if (chunk_done(folder, fingerprint)) return true;
  std::error_code error;
  std::filesystem::create_directories(folder.parent_path(), error);
  if (error)
    return Error{fmt::format("{}: cannot create the folder: {}", folder.parent_path().string(), error.message())};
  if (auto saved = write_file_atomically(side_file(batch, chunk, ".attempt"),
                                         fmt::format("{}\n", chunk_starts(batch, chunk) + 1));
      !saved)
    return saved.error();
  // What an earlier run of this chunk left.
  const std::string partial = "." + c.name() + ".partial-";
  for (const auto& entry : std::filesystem::directory_iterator(folder.parent_path(), error))
    if (entry.path().filename().string().starts_with(partial)) std::filesystem::remove_all(entry.path(), error);
  const std::filesystem::path staging = folder.parent_path() / fmt::format("{}{}-{}", partial, host_name(), ::getpid());
  auto fail = [&](const Error& failure) -> Error {
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
    ordered_json record = {{"error", failure.message}, {"attempt", chunk_starts(batch, chunk)}, {"host", host_name()}};
    (void)write_json(side_file(batch, chunk, ".failed"), record);
    return failure;
  };
  std::filesystem::create_directories(staging, error);
  if (error) return fail(Error{fmt::format("{}: cannot create it: {}", staging.string(), error.message())});

  const std::string frames = fmt::format("{}:{}", c.first, c.last);
  if (batch.render) {
    std::vector<std::string> argv = {this_executable().string(),
                                     "render",
                                     take.scene.string(),
                                     "--out",
                                     (staging / batch.render->folder).string(),
                                     "--frames",
                                     frames,
                                     "--size",
                                     batch.render->size};
    if (!take.own_take) argv.insert(argv.end(), {"--take", take.take.string()});
    if (!take.names.empty()) argv.insert(argv.end(), {"--names", take.names.string()});
    if (!batch.render->overlay.empty()) argv.insert(argv.end(), {"--overlay", batch.render->overlay});
    if (!batch.render->shading.empty()) argv.insert(argv.end(), {"--shading", batch.render->shading});
    if (!batch.render->wrinkles.empty()) argv.insert(argv.end(), {"--wrinkles", batch.render->wrinkles});
    if (batch.deformer) argv.insert(argv.end(), {"--deformer", to_string(*batch.deformer)});
    if (batch.examples) argv.insert(argv.end(), {"--examples", *batch.examples ? "on" : "off"});
    auto rendered = run_process(argv);
    if (!rendered) return fail(rendered.error());
    if (rendered->status != 0) {
      std::string output = rendered->output;
      while (!output.empty() && output.back() == '\n') output.pop_back();
      return fail(
          Error{fmt::format("facewarp render failed (exit status {}): {}", rendered->status,
                            output.substr(output.rfind('\n') == std::string::npos ? 0 : output.rfind('\n') + 1))});
    }
  }
  std::optional<BakeSetup> setup;
  if (!batch.formats.empty()) {
    auto made = set_up_bake(farm_bake_request(batch, c.take, batch.formats[0], frames, threads));
    if (!made) return fail(made.error());
    setup.emplace(std::move(*made));
  }
  // The point caches and the glb are written at assembly from the chunks' deformed frames, kept exactly;
  // the per-frame formats are written here, from the deformer (deforming a frame costs far less than
  // writing it).
  const bool caches = std::any_of(batch.formats.begin(), batch.formats.end(),
                                  [](const FarmFormat& format) { return !format.per_frame(); });
  if (caches)
    if (auto wrote = write_frames(staging / frames_file_name, *setup, progress); !wrote) return fail(wrote.error());
  for (const FarmFormat& format : batch.formats) {
    if (!format.per_frame()) continue;
    if (auto chosen = choose_bake_format(*setup, farm_bake_request(batch, c.take, format, frames, threads)); !chosen)
      return fail(chosen.error());
    setup->options.extra_files.clear();
    auto baked = bake(
        setup->pipeline.mesh, setup->animation,
        [&](int f) -> const std::vector<glm::dvec3>& { return setup->deform(f); }, staging / format.folder,
        setup->options, caches ? std::function<void(int, int)>() : progress, setup->about);
    if (!baked) return fail(baked.error());
  }
  ordered_json manifest = {{"format", "facewarp-farm-chunk"},
                           {"version", 1},
                           {"complete", true},
                           {"take", take.name},
                           {"frames", {c.first, c.last}},
                           {"fingerprint", fingerprint},
                           {"host", host_name()}};
  if (auto saved = write_json(staging / chunk_manifest_name, manifest); !saved) return fail(saved.error());
  // A stale chunk (other inputs) goes as the new one moves in.
  std::filesystem::remove_all(folder, error);
  std::filesystem::rename(staging, folder, error);
  if (error)
    return fail(Error{fmt::format("{}: cannot move the chunk into place: {}", folder.string(), error.message())});
  std::filesystem::remove(side_file(batch, chunk, ".failed"), error);
  return true;
}

Expected<bool> collect_farm_take(const Batch& batch, int take_index, const std::function<void(int, int)>& progress) {
  const FarmTake& take = batch.takes[static_cast<size_t>(take_index)];
  const std::filesystem::path folder = take_folder(batch, take_index);
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) return Error{fmt::format("{}: cannot create the folder: {}", folder.string(), error.message())};
  ordered_json manifest = {{"format", "facewarp-farm-take"},
                           {"version", 1},
                           {"complete", false},
                           {"scene", take.scene.string()},
                           {"take", take.take.string()}};
  if (!take.error.empty()) {
    manifest["error"] = take.error;
    if (auto saved = write_json(folder / take_manifest_name, manifest); !saved) return saved.error();
    return false;
  }
  const std::string fingerprint = take_fingerprint(batch, take_index);
  if (take_complete(batch, take_index, fingerprint)) return true;
  manifest["frames"] = {take.first, take.last};
  manifest["fingerprint"] = fingerprint;
  const std::vector<int> chunks = batch.chunks_of(take_index);
  std::vector<std::string> missing;
  for (int c : chunks)
    if (!chunk_done(chunk_folder(batch, c), fingerprint))
      missing.push_back(batch.chunks[static_cast<size_t>(c)].name());
  manifest["chunks"] = chunks.size();
  manifest["chunks_done"] = chunks.size() - missing.size();
  if (!missing.empty()) manifest["chunks_missing"] = missing;
  if (auto saved = write_json(folder / take_manifest_name, manifest); !saved) return saved.error();
  if (!missing.empty()) return false;

  auto fail = [&](const Error& failure) -> Error {
    manifest["error"] = failure.message;
    (void)write_json(folder / take_manifest_name, manifest);
    return failure;
  };
  BakeRequest request = farm_bake_request(batch, take_index, first_format(batch));
  request.deform = false;  // the chunks hold the frames
  auto setup = set_up_bake(request);
  if (!setup) return fail(setup.error());
  // The chunk holding a frame, by the take's frame number.
  auto chunk_of = [&](int frame) { return chunks[static_cast<size_t>((frame - take.first) / batch.frames_per_chunk)]; };
  FramesFile file;
  std::vector<glm::dvec3> positions;
  int total = 0, done_before = 0;
  for (const FarmFormat& format : batch.formats) total += bake_format_info(format.format).passes * take.frame_count();
  for (const FarmFormat& format : batch.formats) {
    if (auto chosen = choose_bake_format(*setup, farm_bake_request(batch, take_index, format)); !chosen)
      return fail(chosen.error());
    if (format.per_frame())
      setup->options.written_frame = [&](int frame, const std::string& name) {
        return chunk_folder(batch, chunk_of(frame)) / format.folder / name;
      };
    else
      setup->options.written_frame = nullptr;
    std::optional<Error> read_error;
    auto baked = bake(
        setup->pipeline.mesh, setup->animation,
        [&](int f) -> const std::vector<glm::dvec3>& {
          const int frame = setup->animation.take.first_frame + f;
          if (!file.holds(frame)) {
            auto opened = FramesFile::open(chunk_folder(batch, chunk_of(frame)) / frames_file_name,
                                           setup->pipeline.mesh.positions.size());
            if (!opened) {
              read_error = opened.error();
              positions.assign(setup->pipeline.mesh.positions.size(), glm::dvec3(0.0));
              return positions;
            }
            file = std::move(*opened);
          }
          if (auto read = file.read(frame, positions); !read) read_error = read.error();
          return positions;
        },
        folder / format.folder, setup->options,
        [&](int done, int) {
          if (progress) progress(done_before + done, total);
        },
        setup->about);
    if (read_error) return fail(*read_error);
    if (!baked) return fail(baked.error());
    done_before += bake_format_info(format.format).passes * take.frame_count();
  }
  file = FramesFile();
  if (const auto& render = batch.render) {
    // The chunks' frames moved into a folder beside the take's render, the video encoded from them, then
    // the folder put in place of the earlier render.
    const auto partial = folder / fmt::format(".{}.partial-{}", render->folder, ::getpid());
    std::filesystem::remove_all(partial, error);
    std::filesystem::create_directories(partial, error);
    if (error) return fail(Error{fmt::format("{}: cannot create it: {}", partial.string(), error.message())});
    for (int frame = take.first; frame <= take.last; ++frame) {
      const std::string name = fmt::format("frame_{:04d}.png", frame);
      std::filesystem::rename(chunk_folder(batch, chunk_of(frame)) / render->folder / name, partial / name, error);
      if (error)
        return fail(Error{fmt::format("{}: frame {} of the render is missing: {}", take.name, frame, error.message())});
    }
    if (render->video) {
      const double rate = setup->animation.take.rate > 0 ? setup->animation.take.rate : 30.0;
      auto encoded = run_process(video_command(partial / "frame_%04d.png", rate, take.first, partial / "take.mp4"));
      if (!encoded) return fail(encoded.error());
      if (encoded->status != 0)
        return fail(Error{fmt::format("ffmpeg failed (exit status {}) to write {}: {}", encoded->status,
                                      (folder / render->folder / "take.mp4").string(), encoded->output)});
    }
    ordered_json about = {{"format", "facewarp-farm-render"},  {"version", 1},         {"complete", true},
                          {"frames", {take.first, take.last}}, {"size", render->size}, {"video", render->video}};
    if (auto saved = write_json(partial / "render.json", about); !saved) return fail(saved.error());
    std::filesystem::remove_all(folder / render->folder, error);
    std::filesystem::rename(partial, folder / render->folder, error);
    if (error)
      return fail(Error{fmt::format("{}: cannot move the render into place: {}", folder.string(), error.message())});
  }
  manifest.erase("chunks_done");
  manifest["complete"] = true;
  ordered_json outputs = ordered_json::object();
  for (const FarmFormat& format : batch.formats) outputs[format.folder] = to_string(format.format);
  if (batch.render) outputs[batch.render->folder] = "render";
  manifest["outputs"] = outputs;
  if (auto saved = write_json(folder / take_manifest_name, manifest); !saved) return saved.error();
  // The chunks are spent (their frame files moved); the take's outputs stand for them.
  std::filesystem::remove_all(batch.farm_folder() / "chunks" / take.name, error);
  return true;
}

const char* to_string(ChunkState state) {
  switch (state) {
    case ChunkState::done:
      return "done";
    case ChunkState::running:
      return "running";
    case ChunkState::failed:
      return "failed";
    case ChunkState::waiting:
      return "waiting";
  }
  return "waiting";
}

int TakeStatus::count(ChunkState state) const {
  return static_cast<int>(
      std::count_if(chunks.begin(), chunks.end(), [&](const ChunkStatus& c) { return c.state == state; }));
}

std::vector<TakeStatus> farm_status(const Batch& batch, const std::set<int>& running,
                                    const std::map<int, std::string>& ended) {
  std::vector<TakeStatus> statuses;
  for (int t = 0; t < static_cast<int>(batch.takes.size()); ++t) {
    const FarmTake& take = batch.takes[static_cast<size_t>(t)];
    TakeStatus status;
    status.take = t;
    status.error = take.error;
    if (!take.error.empty()) {
      statuses.push_back(status);
      continue;
    }
    const std::string fingerprint = take_fingerprint(batch, t);
    status.complete = take_complete(batch, t, fingerprint);
    if (!status.complete)
      if (auto manifest = read_json(take_folder(batch, t) / take_manifest_name);
          manifest && manifest->value("fingerprint", "") == fingerprint)
        status.error = manifest->value("error", "");
    for (int c : batch.chunks_of(t)) {
      ChunkStatus chunk;
      chunk.chunk = c;
      chunk.attempts = chunk_starts(batch, c);
      auto failed = read_json(side_file(batch, c, ".failed"));
      if (failed) chunk.error = failed->value("error", "");
      if (status.complete || chunk_done(chunk_folder(batch, c), fingerprint)) {
        chunk.state = ChunkState::done;
        chunk.error.clear();
      } else if (running.count(c)) {
        chunk.state = ChunkState::running;
      } else if (chunk.attempts > batch.retries) {
        chunk.state = ChunkState::failed;
        if (chunk.error.empty() || !failed || failed->value("attempt", 0) < chunk.attempts) {
          auto how = ended.find(c);
          chunk.error = how != ended.end()
                            ? fmt::format("its task ended without a result: {}", how->second)
                            : std::string("its task ended without a result (cancelled, killed or out of time)");
        }
      }
      if (chunk.state == ChunkState::done)
        status.frames_done +=
            batch.chunks[static_cast<size_t>(c)].last - batch.chunks[static_cast<size_t>(c)].first + 1;
      status.chunks.push_back(chunk);
    }
    statuses.push_back(status);
  }
  return statuses;
}

std::vector<int> chunks_to_run(const Batch& batch, int max_starts, const std::set<int>& takes) {
  std::vector<int> chunks;
  for (int t = 0; t < static_cast<int>(batch.takes.size()); ++t) {
    if ((!takes.empty() && !takes.count(t)) || !batch.takes[static_cast<size_t>(t)].error.empty()) continue;
    const std::string fingerprint = take_fingerprint(batch, t);
    if (take_complete(batch, t, fingerprint)) continue;
    for (int c : batch.chunks_of(t))
      if (!chunk_done(chunk_folder(batch, c), fingerprint) && (max_starts <= 0 || chunk_starts(batch, c) < max_starts))
        chunks.push_back(c);
  }
  return chunks;
}

std::vector<int> takes_to_collect(const Batch& batch, const std::set<int>& takes) {
  std::vector<int> list;
  for (int t = 0; t < static_cast<int>(batch.takes.size()); ++t)
    if ((takes.empty() || takes.count(t)) && batch.takes[static_cast<size_t>(t)].error.empty() &&
        !take_complete(batch, t, take_fingerprint(batch, t)))
      list.push_back(t);
  return list;
}

void reset_attempts(const Batch& batch, const std::vector<int>& chunks) {
  std::error_code error;
  for (int c : chunks) {
    std::filesystem::remove(side_file(batch, c, ".attempt"), error);
    std::filesystem::remove(side_file(batch, c, ".failed"), error);
  }
}

Expected<std::vector<TakeStatus>> run_farm_locally(const Batch& batch, int workers,
                                                   const std::filesystem::path& executable,
                                                   const std::function<void(const std::string&)>& report) {
  workers = std::max(1, workers);
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / workers);
  std::error_code error;
  std::filesystem::create_directories(farm_log_folder(batch), error);
  if (error)
    return Error{fmt::format("{}: cannot create the folder: {}", farm_log_folder(batch).string(), error.message())};
  const std::vector<int> pending = chunks_to_run(batch);
  reset_attempts(batch, pending);
  std::deque<int> queue(pending.begin(), pending.end());
  std::vector<int> collect = takes_to_collect(batch);
  std::set<int> to_collect(collect.begin(), collect.end()), failed_takes;
  struct Job {
    bool collect;
    int index;  // a chunk, or a take
  };
  std::map<long, Job> running;
  int chunks_done = 0, takes_done = 0;
  const int chunk_total = static_cast<int>(pending.size()), take_total = static_cast<int>(to_collect.size());
  auto all_chunks_done = [&](int take) {
    const std::string fingerprint = take_fingerprint(batch, take);
    for (int c : batch.chunks_of(take))
      if (!chunk_done(chunk_folder(batch, c), fingerprint)) return false;
    return true;
  };
  auto start = [&](const Job& job) -> Expected<bool> {
    std::vector<std::string> argv = {executable.string(), "farm", job.collect ? "collect" : "task",
                                     batch.path.string()};
    if (job.collect) {
      argv.insert(argv.end(), {"--take", std::to_string(job.index)});
    } else {
      argv.insert(argv.end(), {"--task", std::to_string(job.index), "--threads", std::to_string(threads)});
    }
    const auto log = farm_log_folder(batch) / (job.collect ? fmt::format("local-collect-{}.log", job.index)
                                                           : fmt::format("local-task-{}.log", job.index));
    auto pid = start_process(argv, log);
    if (!pid) return pid.error();
    running[*pid] = job;
    return true;
  };
  auto line = [&] {
    if (report)
      report(fmt::format("farm: {}/{} chunks done, {} running; {}/{} takes complete{}", chunks_done, chunk_total,
                         std::count_if(running.begin(), running.end(), [](const auto& r) { return !r.second.collect; }),
                         takes_done, take_total,
                         failed_takes.empty() ? std::string() : fmt::format(", {} failed", failed_takes.size())));
  };
  for (;;) {
    while (static_cast<int>(running.size()) < workers) {
      std::optional<Job> next;
      // A take whose chunks are all done is assembled first: its outputs are what the user waits for.
      for (int t : to_collect)
        if (!failed_takes.count(t) && all_chunks_done(t)) {
          next = Job{true, t};
          break;
        }
      if (next) {
        to_collect.erase(next->index);
      } else {
        if (queue.empty()) break;
        next = Job{false, queue.front()};
        queue.pop_front();
      }
      if (auto started = start(*next); !started) return started.error();
    }
    if (running.empty()) break;
    auto ended = wait_for_any();
    if (!ended) break;
    auto job = running.find(ended->first);
    if (job == running.end()) continue;
    const Job finished = job->second;
    running.erase(job);
    if (finished.collect) {
      if (ended->second == 0) {
        ++takes_done;
      } else {
        failed_takes.insert(finished.index);
        if (report)
          report(fmt::format("farm: {}: its outputs could not be assembled (log: {})",
                             batch.takes[static_cast<size_t>(finished.index)].name,
                             (farm_log_folder(batch) / fmt::format("local-collect-{}.log", finished.index)).string()));
      }
    } else if (ended->second == 0) {
      ++chunks_done;
    } else {
      const FarmChunk& c = batch.chunks[static_cast<size_t>(finished.index)];
      const std::string what = fmt::format("{} frames {}", batch.takes[static_cast<size_t>(c.take)].name, c.name());
      if (chunk_starts(batch, finished.index) <= batch.retries) {
        if (report) report(fmt::format("farm: {} failed, retrying", what));
        queue.push_back(finished.index);
      } else {
        failed_takes.insert(c.take);
        if (report) report(fmt::format("farm: {} failed", what));
      }
    }
    line();
  }
  // Every take's manifest says where it stands.
  for (int t = 0; t < static_cast<int>(batch.takes.size()); ++t)
    if (to_collect.count(t) || failed_takes.count(t) || !batch.takes[static_cast<size_t>(t)].error.empty())
      (void)collect_farm_take(batch, t);
  return farm_status(batch);
}

}  // namespace facewarp
