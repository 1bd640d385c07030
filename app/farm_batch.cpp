#include "app/farm_batch.h"

#include <cstdio>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/json_locations.h"
#include "app/scene.h"
#include "app/scene_animation.h"
#include "app/scene_deformer.h"
#include "geometry/file_io.h"
#include "geometry/take_formats.h"

namespace facewarp {

using json = nlohmann::ordered_json;

std::string FarmChunk::name() const {
  return fmt::format("{:06d}-{:06d}", first, last);
}

std::vector<int> Batch::chunks_of(int take) const {
  std::vector<int> list;
  for (size_t c = 0; c < chunks.size(); ++c)
    if (chunks[c].take == take) list.push_back(static_cast<int>(c));
  return list;
}

namespace {

// A file's size and modification time, as text ("" when it cannot be read).
std::string file_stamp(const std::filesystem::path& path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  if (error) return "";
  const auto written = std::filesystem::last_write_time(path, error);
  if (error) return "";
  return fmt::format("{} {}", size, written.time_since_epoch().count());
}

// A file's name without its extensions (".trc.gz" → the stem of both).
std::string bare_stem(const std::filesystem::path& path) {
  std::filesystem::path name = path.filename();
  if (name.extension() == ".gz") name = name.stem();
  return name.stem().string();
}

}  // namespace

Expected<Batch> load_batch(const std::filesystem::path& path) {
  auto file = read_located_json(path);
  if (!file) return file.error();
  const json& document = file->document;
  auto fail = [&](const std::string& pointer, const std::string& what) { return file->error(pointer, what); };
  if (!document.is_object()) return fail("", "a batch is a JSON object");
  auto check_keys = [&](const json& object, const std::string& pointer,
                        const std::set<std::string>& known) -> std::optional<Error> {
    for (const auto& [key, value] : object.items())
      if (!known.count(key)) return fail(pointer + "/" + key, fmt::format("unknown key '{}'", key));
    return std::nullopt;
  };
  if (auto bad = check_keys(document, "",
                            {"format", "version", "output", "formats", "render", "frames_per_chunk", "retries",
                             "deformer", "examples", "slurm", "jobs"}))
    return *bad;
  if (document.contains("format") && document["format"] != "facewarp-batch")
    return fail("/format", "format must be \"facewarp-batch\"");
  if (document.contains("version") && document["version"] != 1) return fail("/version", "version must be 1");

  Batch batch;
  batch.path = std::filesystem::absolute(path).lexically_normal();
  const std::filesystem::path base = batch.path.parent_path();
  auto resolve = [&](const std::string& relative) { return (base / relative).lexically_normal(); };
  auto string_at = [&](const json& object, const std::string& key, const std::string& pointer,
                       std::string& value) -> std::optional<Error> {
    if (!object.contains(key)) return std::nullopt;
    if (!object[key].is_string() || object[key].get<std::string>().empty())
      return fail(pointer + "/" + key, fmt::format("\"{}\" must be a non-empty string", key));
    value = object[key].get<std::string>();
    return std::nullopt;
  };
  auto integer_at = [&](const json& object, const std::string& key, const std::string& pointer, int low, int high,
                        int& value) -> std::optional<Error> {
    if (!object.contains(key)) return std::nullopt;
    if (!object[key].is_number_integer() || object[key].get<long long>() < low || object[key].get<long long>() > high)
      return fail(pointer + "/" + key, fmt::format("\"{}\" must be a whole number from {} to {}", key, low, high));
    value = object[key].get<int>();
    return std::nullopt;
  };

  std::string output;
  if (auto bad = string_at(document, "output", "", output)) return *bad;
  if (output.empty()) return fail("", "a batch needs \"output\": the folder its bakes go to");
  batch.output = resolve(output);
  if (auto bad = integer_at(document, "frames_per_chunk", "", 1, 1000000, batch.frames_per_chunk)) return *bad;
  if (auto bad = integer_at(document, "retries", "", 0, 100, batch.retries)) return *bad;
  if (document.contains("deformer")) {
    std::string name;
    if (auto bad = string_at(document, "deformer", "", name)) return *bad;
    batch.deformer = parse_deformer_kind(name);
    if (!batch.deformer) return fail("/deformer", fmt::format("unknown deformer '{}' ({})", name, deformer_names()));
  }
  if (document.contains("examples")) {
    if (!document["examples"].is_boolean()) return fail("/examples", "\"examples\" must be true or false");
    batch.examples = document["examples"].get<bool>();
  }
  if (document.contains("slurm")) {
    const json& slurm = document["slurm"];
    if (!slurm.is_object()) return fail("/slurm", "\"slurm\" must be an object");
    if (auto bad = check_keys(slurm, "/slurm", {"partition", "time", "memory", "cpus", "max_array"})) return *bad;
    if (auto bad = string_at(slurm, "partition", "/slurm", batch.slurm.partition)) return *bad;
    if (auto bad = string_at(slurm, "time", "/slurm", batch.slurm.time)) return *bad;
    if (auto bad = string_at(slurm, "memory", "/slurm", batch.slurm.memory)) return *bad;
    if (auto bad = integer_at(slurm, "cpus", "/slurm", 1, 1024, batch.slurm.cpus)) return *bad;
    if (auto bad = integer_at(slurm, "max_array", "/slurm", 1, 10000000, batch.slurm.max_array)) return *bad;
  }

  // The renders.
  std::set<std::string> folders;
  if (document.contains("render")) {
    const json& spec = document["render"];
    if (!spec.is_object()) return fail("/render", "\"render\" must be an object {\"size\": \"WxH\", …}");
    if (auto bad = check_keys(spec, "/render", {"size", "overlay", "shading", "wrinkles", "video", "folder"}))
      return *bad;
    FarmRender render;
    if (auto bad = string_at(spec, "size", "/render", render.size)) return *bad;
    int width = 0, height = 0;
    char x = 0;
    if (std::sscanf(render.size.c_str(), "%d%c%d", &width, &x, &height) != 3 || x != 'x' || width < 16 || height < 16 ||
        width > 16384 || height > 16384)
      return fail("/render/size", "\"size\" is WIDTHxHEIGHT, 16 to 16384 each");
    if (auto bad = string_at(spec, "overlay", "/render", render.overlay)) return *bad;
    if (auto bad = string_at(spec, "shading", "/render", render.shading)) return *bad;
    if (auto bad = string_at(spec, "wrinkles", "/render", render.wrinkles)) return *bad;
    if (spec.contains("video")) {
      if (!spec["video"].is_boolean()) return fail("/render/video", "\"video\" must be true or false");
      render.video = spec["video"].get<bool>();
    }
    if (auto bad = string_at(spec, "folder", "/render", render.folder)) return *bad;
    if (render.folder.find('/') != std::string::npos || render.folder.starts_with("."))
      return fail("/render/folder", "\"folder\" is one folder name");
    folders.insert(render.folder);
    batch.render = render;
  }

  // The formats.
  if (document.contains("formats") && !document["formats"].is_array())
    return fail("/formats", "\"formats\" must be a list of bake formats (obj, ply, pc2, mdd, usda, glb)");
  if (!batch.render && (!document.contains("formats") || document["formats"].empty()))
    return fail("", "a batch needs \"formats\" (a list of bake formats: obj, ply, pc2, mdd, usda, glb) or \"render\"");
  const json formats = document.value("formats", json::array());
  for (size_t i = 0; i < formats.size(); ++i) {
    const json& entry = formats[i];
    const std::string pointer = fmt::format("/formats/{}", i);
    json spec = entry.is_string() ? json{{"format", entry}} : entry;
    if (!spec.is_object()) return fail(pointer, "a format is its name or an object {\"format\": NAME, …}");
    if (auto bad = check_keys(spec, pointer, {"format", "binary", "up", "units", "tolerance", "max_targets", "folder"}))
      return *bad;
    FarmFormat format;
    std::string name;
    if (auto bad = string_at(spec, "format", pointer, name)) return *bad;
    auto parsed = parse_bake_format(name);
    if (!parsed) {
      std::string known;
      for (const auto& row : bake_formats()) known += (known.empty() ? "" : ", ") + std::string(row.name);
      return fail(pointer, fmt::format("unknown format '{}' ({})", name, known));
    }
    format.format = *parsed;
    if (spec.contains("binary")) {
      if (!spec["binary"].is_boolean() || (spec["binary"].get<bool>() && !bake_format_info(*parsed).binary))
        return fail(pointer + "/binary", fmt::format("\"binary\" is true or false, and only for ply"));
      format.binary = spec["binary"].get<bool>();
    }
    if (auto bad = string_at(spec, "up", pointer, format.up)) return *bad;
    if (!format.up.empty() && format.up != "y" && format.up != "z") return fail(pointer + "/up", "\"up\" is y or z");
    if (auto bad = string_at(spec, "units", pointer, format.units)) return *bad;
    if (!format.units.empty() && !unit_scale(format.units, "m"))
      return fail(pointer + "/units", "\"units\" is mm, cm, m or in");
    if (spec.contains("tolerance")) {
      if (!spec["tolerance"].is_number() || !(spec["tolerance"].get<double>() > 0.0))
        return fail(pointer + "/tolerance", "\"tolerance\" must be a positive number");
      format.tolerance = spec["tolerance"].get<double>();
    }
    if (auto bad = integer_at(spec, "max_targets", pointer, 1, 1024, format.max_targets)) return *bad;
    format.folder = format.binary ? name + "-binary" : name;
    if (auto bad = string_at(spec, "folder", pointer, format.folder)) return *bad;
    if (format.folder.find('/') != std::string::npos || format.folder.starts_with("."))
      return fail(pointer + "/folder", "\"folder\" is one folder name");
    if (!folders.insert(format.folder).second)
      return fail(pointer, fmt::format("two outputs write to the folder '{}'; give one a \"folder\"", format.folder));
    batch.formats.push_back(format);
  }

  // The takes' frames as the last reading found them (.farm/takes.json, by file, its size and time): every
  // task of a batch plans it, and a batch of hundreds of takes is not read again by each.
  const std::filesystem::path known_path = batch.farm_folder() / "takes.json";
  json frames_known = json::object();
  if (auto known = read_file(known_path)) {
    frames_known = json::parse(*known, nullptr, false);
    if (!frames_known.is_object()) frames_known = json::object();
  }
  bool frames_learnt = false;

  // The jobs: scenes × takes.
  if (!document.contains("jobs") || !document["jobs"].is_array() || document["jobs"].empty())
    return fail("", "a batch needs \"jobs\": [{\"scenes\": [...], \"takes\": [...]}, ...]");
  std::map<std::string, std::string> folder_of;  // take folder → where it was named
  for (size_t j = 0; j < document["jobs"].size(); ++j) {
    const json& job = document["jobs"][j];
    const std::string pointer = fmt::format("/jobs/{}", j);
    if (!job.is_object()) return fail(pointer, "a job is an object {\"scenes\": [...], \"takes\": [...]}");
    if (auto bad = check_keys(job, pointer, {"scene", "scenes", "take", "takes", "names"})) return *bad;
    auto list = [&](const std::string& one, const std::string& many,
                    std::vector<std::string>& values) -> std::optional<Error> {
      if (job.contains(one) && job.contains(many))
        return fail(pointer, fmt::format("a job gives \"{}\" or \"{}\", not both", one, many));
      if (job.contains(one)) {
        std::string value;
        if (auto bad = string_at(job, one, pointer, value)) return bad;
        values.push_back(value);
      }
      if (job.contains(many)) {
        if (!job[many].is_array() || job[many].empty())
          return fail(pointer + "/" + many, fmt::format("\"{}\" must be a list of files", many));
        for (size_t k = 0; k < job[many].size(); ++k) {
          if (!job[many][k].is_string() || job[many][k].get<std::string>().empty())
            return fail(fmt::format("{}/{}/{}", pointer, many, k), "a file name must be a non-empty string");
          values.push_back(job[many][k].get<std::string>());
        }
      }
      return std::nullopt;
    };
    std::vector<std::string> scenes, takes;
    if (auto bad = list("scene", "scenes", scenes)) return *bad;
    if (auto bad = list("take", "takes", takes)) return *bad;
    if (scenes.empty()) return fail(pointer, "a job needs \"scene\" or \"scenes\"");
    std::string names;
    if (auto bad = string_at(job, "names", pointer, names)) return *bad;
    for (const auto& scene_name : scenes) {
      const std::filesystem::path scene_path = resolve(scene_name);
      struct Named {
        std::filesystem::path path;
        bool own;            // the scene's own take
        std::string format;  // its take format's name
      };
      std::vector<Named> scene_takes;
      // A scene that cannot be read fails its takes, not the batch.
      auto scene = load_scene(scene_path);
      std::string scene_error = scene ? "" : scene.error().message;
      if (takes.empty()) {
        if (scene && scene->animation.empty())
          scene_error = fmt::format("{}: the scene has no take (give the job \"takes\")", scene_path.string());
        if (scene && !scene->animation.empty())
          scene_takes.push_back({scene->resolve(scene->animation).lexically_normal(), true, scene->animation_format});
        else
          scene_takes.push_back({scene_path, true, ""});
      }
      for (const auto& take_name : takes) {
        const TakeFormat* row = take_format_of(resolve(take_name));
        scene_takes.push_back({resolve(take_name), false, row ? row->name : ""});
      }
      for (const Named& named : scene_takes) {
        FarmTake take;
        take.scene = scene_path;
        take.take = named.path;
        take.own_take = named.own;
        if (!names.empty()) take.names = resolve(names);
        take.name = bare_stem(scene_path) + "/" + bare_stem(named.path);
        const std::string where = named.own ? pointer : pointer + "/takes";
        if (auto [at, inserted] = folder_of.emplace(take.name, where); !inserted)
          return fail(where, fmt::format("two takes bake into {} (scene and take file names must differ; {} names "
                                         "it first)",
                                         take.name, at->second));
        take.error = scene_error;
        if (take.error.empty() && named.format.empty())
          take.error = fmt::format("{}: not a take ({})", named.path.string(), take_format_names(true));
        if (take.error.empty()) {
          const std::string stamp = file_stamp(named.path);
          const std::string key = named.path.string();
          if (frames_known.contains(key) && frames_known[key].value("stamp", "") == stamp) {
            take.first = frames_known[key].value("first", 0);
            take.last = frames_known[key].value("last", -1);
          } else if (auto read = load_take(named.path, named.format); !read) {
            take.error = read.error().message;
          } else if (read->frames.empty()) {
            take.error = fmt::format("{}: the take has no frames", named.path.string());
          } else {
            take.first = read->first_frame;
            take.last = read->first_frame + static_cast<int>(read->frames.size()) - 1;
            frames_known[key] = {{"stamp", stamp}, {"first", take.first}, {"last", take.last}};
            frames_learnt = true;
          }
        }
        const int index = static_cast<int>(batch.takes.size());
        if (take.error.empty())
          for (int first = take.first; first <= take.last; first += batch.frames_per_chunk)
            batch.chunks.push_back({index, first, std::min(take.last, first + batch.frames_per_chunk - 1)});
        batch.takes.push_back(std::move(take));
      }
    }
  }
  if (frames_learnt) {
    std::error_code error;
    std::filesystem::create_directories(known_path.parent_path(), error);
    (void)write_file_atomically(known_path, frames_known.dump(1) + "\n");  // a cache: without it, read again
  }
  return batch;
}

}  // namespace facewarp
