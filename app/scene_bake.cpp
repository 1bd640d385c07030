#include "app/scene_bake.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <set>

#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/mesh_caches.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/trc.h"

namespace facewarp {

Expected<BakeRange> parse_frame_range(const std::string& text, const SceneAnimation& animation) {
  return parse_frame_range(text, animation.take.first_frame, animation.frame_count());
}

Expected<BakeRange> parse_frame_range(const std::string& text, int first_number, int count) {
  auto colon = text.find(':');
  if (colon == std::string::npos) return Error{fmt::format("frame range '{}' is not of the form A:B", text)};
  int last_number = first_number + count - 1;
  auto number = [&](const std::string& part, int fallback) -> Expected<int> {
    if (part.empty()) return fallback;
    try {
      size_t used = 0;
      int value = std::stoi(part, &used);
      if (used == part.size()) return value;
    } catch (const std::exception&) {
    }
    return Error{fmt::format("frame range '{}': '{}' is not a frame number", text, part)};
  };
  auto a = number(text.substr(0, colon), first_number);
  if (!a) return a.error();
  auto b = number(text.substr(colon + 1), last_number);
  if (!b) return b.error();
  if (*a < first_number || *b > last_number || *a > *b)
    return Error{
        fmt::format("frame range {}:{} is outside the take's frames {}:{}", *a, *b, first_number, last_number)};
  return BakeRange{*a - first_number, *b - first_number};
}

Expected<ExportFrame> export_frame(const Scene& scene, const std::string& up, const std::string& units) {
  ExportFrame frame;
  frame.axes = scene.axes;
  frame.units = scene.units;
  if (!up.empty()) {
    if (up != "y" && up != "z") return Error{fmt::format("--up takes y or z (got '{}')", up)};
    frame.axes = up == "y" ? Axes{{0, 1, 0}, {0, 0, 1}} : Axes{{0, 0, 1}, {0, -1, 0}};
    frame.rotation = axes_rotation(scene.axes, frame.axes);
  }
  if (!units.empty()) {
    auto scale = unit_scale(scene.units, units);
    if (!scale) return Error{fmt::format("--units takes mm, cm, m or in (got '{}')", units)};
    frame.units = units;
    frame.scale = *scale;
  }
  return frame;
}

namespace {

// The process id at the end of NAME after the last `marker` (".tmp-", ".facewarp-bake-").
std::optional<long> pid_after(const std::string& name, const std::string& marker) {
  const size_t at = name.rfind(marker);
  return at == std::string::npos ? std::nullopt : parse_process_id(std::string_view(name).substr(at + marker.size()));
}

// The files the bake described by `manifest` wrote (the manifest itself aside): its "files", or for a
// manifest from before they were listed, what its format and frames say it wrote.
std::set<std::string> files_of_bake(const nlohmann::json& manifest) {
  std::set<std::string> files;
  if (manifest.contains("files") && manifest["files"].is_array()) {
    for (const auto& name : manifest["files"])
      if (name.is_string()) files.insert(name.get<std::string>());
    return files;
  }
  const std::string format = manifest.value("mesh_format", "");
  if (format == "obj" || format == "ply" || format == "ply-binary") {
    const auto& frames = manifest["frames"];
    if (frames.is_array() && frames.size() == 2 && frames[0].is_number_integer() && frames[1].is_number_integer())
      for (int f = frames[0].get<int>(); f <= frames[1].get<int>() && f - frames[0].get<int>() < 1000000; ++f)
        files.insert(fmt::format("frame_{:04d}.{}", f, format == "obj" ? "obj" : "ply"));
  } else if (!format.empty()) {
    files.insert("take." + format);
  }
  files.insert("take_report.json");
  return files;
}

// DIR's previous bake (the files its manifest lists) and the files no bake wrote; what dead bakes left
// (their folders, temporary files of their writes) is removed on the way. Fails where another bake is
// writing into DIR.
struct FolderContents {
  std::set<std::string> previous;  // the previous bake's files that are there, its manifest among them
  std::vector<std::string> foreign;
};
Expected<FolderContents> read_bake_folder(const std::filesystem::path& folder, const std::string& staging_name) {
  FolderContents contents;
  std::set<std::string> listed;
  if (auto text = read_file(folder / bake_manifest_name)) {
    const auto manifest = nlohmann::json::parse(*text, nullptr, false);
    if (manifest.is_object() && manifest.value("format", "") == "facewarp-bake") {
      listed = files_of_bake(manifest);
      listed.insert(bake_manifest_name);
    }
  }
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (listed.count(name)) {
      contents.previous.insert(name);
      continue;
    }
    if (name.starts_with(".facewarp-bake-")) {
      const long pid = pid_after(name, ".facewarp-bake-").value_or(0);
      if (name != staging_name && process_alive(pid))
        return Error{fmt::format("{}: another bake (process {}) is writing into this folder", folder.string(), pid)};
      std::filesystem::remove_all(entry.path(), error);
      continue;
    }
    // A write of a listed file that a kill interrupted.
    if (const long pid = pid_after(name, ".tmp-").value_or(0);
        pid > 0 && listed.count(name.substr(0, name.rfind(".tmp-"))) && !process_alive(pid)) {
      std::filesystem::remove(entry.path(), error);
      continue;
    }
    contents.foreign.push_back(name);
  }
  if (error) return Error{fmt::format("{}: cannot read the folder: {}", folder.string(), error.message())};
  std::sort(contents.foreign.begin(), contents.foreign.end());
  return contents;
}

// The first few of `names`, and how many more.
std::string some_of(const std::vector<std::string>& names) {
  std::vector<std::string> shown(names.begin(), names.begin() + static_cast<long>(std::min<size_t>(names.size(), 8)));
  return fmt::format("{}{}", fmt::join(shown, ", "),
                     names.size() > shown.size() ? fmt::format(" and {} more", names.size() - shown.size()) : "");
}

double meters_per_unit(const std::string& units) {
  auto scale = unit_scale(units, "m");
  return scale ? *scale : 0.01;
}

// What a format's writer is given (the staging folder, the mesh as read and in the written convention,
// the take's frames first..last and their positions in that convention) and what it adds to the bake:
// its files by name, the manifest's entries, the result.
struct BakeWrite {
  const std::filesystem::path &folder, &staging;
  const Mesh& mesh;
  Mesh& written;
  const std::function<const std::vector<glm::dvec3>&(int)>& positions;
  int first, last;   // frame indices into the take
  int first_number;  // the take's frame number of index 0
  double rate;
  const BakeOptions& options;
  const std::function<void(int, int)>& progress;
  std::vector<std::string>& files;
  nlohmann::ordered_json& manifest;
  BakeResult& result;
  int total() const { return last - first + 1; }
  void done(int f) const {
    if (progress) progress(f - first + 1, total());
  }
};

// One mesh file per frame, DIR/frame_NNNN.obj|ply.
Expected<bool> write_frame_meshes(BakeWrite& w) {
  const BakeFormat format = w.options.format;
  // The input's polygons, by vertex.
  std::vector<std::vector<int>> faces;
  for (const auto& corners : face_corners(w.mesh)) {
    faces.emplace_back();
    for (int c : corners)
      faces.back().push_back(w.mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3]);
  }
  for (int f = w.first; f <= w.last; ++f) {
    const std::string name = fmt::format("frame_{:04d}.{}", w.first_number + f, to_string(format));
    w.files.push_back(name);
    if (const auto written =
            w.options.written_frame ? w.options.written_frame(w.first_number + f, name) : std::filesystem::path();
        !written.empty()) {
      std::error_code error;
      std::filesystem::rename(written, w.staging / name, error);
      if (error)
        return Error{
            fmt::format("{}: cannot move {} into the bake: {}", w.folder.string(), written.string(), error.message())};
      w.done(f);
      continue;
    }
    const auto& p = w.positions(f);
    Expected<bool> saved = true;
    if (format == BakeFormat::obj) {
      w.written.positions = p;
      saved = write_file_atomically(w.staging / name, obj_text(w.written));
    } else {
      PlyContent ply;
      ply.positions = p;
      ply.faces = faces;
      ply.comment = "facewarp bake";
      saved = write_file_atomically(w.staging / name, ply_bytes(ply, w.options.binary));
    }
    if (!saved) return saved.error();
    w.done(f);
  }
  return true;
}

// One point cache, DIR/take.pc2|mdd|usda (app/mesh_caches.h).
Expected<bool> write_point_cache(BakeWrite& w, CacheFormat cache_format) {
  const ExportFrame& frame = w.options.frame;
  CacheInfo info{.frames = w.total(),
                 .first_frame = w.first_number + w.first,
                 .rate = w.rate,
                 .up_axis = static_cast<char>(std::toupper(to_string(frame.axes.up).back())),
                 .meters_per_unit = meters_per_unit(frame.units)};
  if (cache_format == CacheFormat::usda && frame.axes.up != glm::ivec3(0, 1, 0) && frame.axes.up != glm::ivec3(0, 0, 1))
    return Error{fmt::format("{}: USD's upAxis is Y or Z; bake with --up y or --up z (the scene is {}-up)",
                             w.folder.string(), to_string(frame.axes.up))};
  auto cache = open_point_cache(cache_format, w.staging / cache_file_name(cache_format), w.written, info);
  w.files.push_back(cache_file_name(cache_format));
  if (!cache) return cache.error();
  for (int f = w.first; f <= w.last; ++f) {
    if (auto added = (*cache)->add(w.positions(f)); !added) return added.error();
    w.done(f);
  }
  return (*cache)->finish();
}

// One binary glTF, DIR/take.glb: the take as morph targets (app/gltf_export.h), three passes over the frames.
Expected<bool> write_gltf(BakeWrite& w) {
  GltfOptions gltf_options = w.options.gltf;
  gltf_options.first_frame = w.first_number + w.first;
  int done = 0;
  auto gltf = write_glb(
      w.staging / "take.glb", w.written, w.total(), w.rate,
      [&](int f) {
        auto p = w.positions(w.first + f);
        if (w.progress) w.progress(++done, 3 * w.total());
        return p;
      },
      gltf_options);
  if (!gltf) return gltf.error();
  w.files.push_back("take.glb");
  w.result.gltf = *gltf;
  w.manifest["gltf"] = {{"targets", gltf->targets},
                        {"tolerance", w.options.gltf.tolerance},
                        {"max_error", gltf->max_error},
                        {"rms_error", gltf->rms_error},
                        {"worst_frame", w.first_number + w.first + gltf->worst_frame},
                        {"file_vertices", gltf->vertices},
                        {"head_motion_on_node", gltf->head_motion}};
  return true;
}

struct BakeFormatRow {
  BakeFormatInfo info;
  Expected<bool> (*write)(BakeWrite&);
};
constexpr std::array<BakeFormatRow, 6> bake_format_rows = {{
    {{BakeFormat::obj, "obj"}, write_frame_meshes},
    {{BakeFormat::ply, "ply", nullptr, true}, write_frame_meshes},
    {{BakeFormat::pc2, "pc2"}, [](BakeWrite& w) { return write_point_cache(w, CacheFormat::pc2); }},
    {{BakeFormat::mdd, "mdd"}, [](BakeWrite& w) { return write_point_cache(w, CacheFormat::mdd); }},
    {{BakeFormat::usda, "usda"}, [](BakeWrite& w) { return write_point_cache(w, CacheFormat::usda); }},
    // glTF's lengths are metres by its specification.
    {{BakeFormat::glb, "glb", "m", false, 3}, write_gltf},
}};

const BakeFormatRow& bake_format_row(BakeFormat format) {
  for (const BakeFormatRow& row : bake_format_rows)
    if (row.info.format == format) return row;
  return bake_format_rows[0];
}

}  // namespace

std::span<const BakeFormatInfo> bake_formats() {
  static const std::vector<BakeFormatInfo> infos = [] {
    std::vector<BakeFormatInfo> list;
    for (const auto& row : bake_format_rows) list.push_back(row.info);
    return list;
  }();
  return infos;
}

const BakeFormatInfo& bake_format_info(BakeFormat format) {
  return bake_format_row(format).info;
}

std::optional<BakeFormat> parse_bake_format(const std::string& name) {
  for (const auto& row : bake_format_rows)
    if (name == row.info.name) return row.info.format;
  return std::nullopt;
}

const char* to_string(BakeFormat format) {
  return bake_format_row(format).info.name;
}

Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                          const std::filesystem::path& folder, const BakeOptions& options,
                          const std::function<void(int, int)>& progress, const std::string& about) {
  return bake(
      mesh, animation,
      [&](int f) -> const std::vector<glm::dvec3>& { return deform(animation.take.frames[static_cast<size_t>(f)]); },
      folder, options, progress, about);
}

Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const DeformedFrames& deformed_frame,
                          const std::filesystem::path& folder, const BakeOptions& options,
                          const std::function<void(int, int)>& progress, const std::string& about) {
  const BakeRange range = options.range;
  const BakeFormat format = options.format;
  const ExportFrame& frame = options.frame;
  int last = range.last < 0 ? animation.frame_count() - 1 : range.last;
  int total = last - range.first + 1;
  if (total < 1 || range.first < 0 || last >= animation.frame_count())
    return Error{fmt::format("{}: no frames to bake in {}:{}", folder.string(), range.first, last)};
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) return Error{fmt::format("{}: cannot create the folder: {}", folder.string(), error.message())};
  const std::string staging_name = fmt::format(".facewarp-bake-{}", ::getpid());
  auto contents = read_bake_folder(folder, staging_name);
  if (!contents) return contents.error();
  if (!contents->foreign.empty() && !options.force)
    return Error{fmt::format(
        "{}: the folder holds files no bake wrote ({}); bake into an empty folder, or pass --force to bake beside "
        "them (they are left as they are)",
        folder.string(), some_of(contents->foreign))};
  const std::filesystem::path staging = folder / staging_name;
  std::filesystem::create_directories(staging, error);
  if (error) return Error{fmt::format("{}: cannot create {}: {}", folder.string(), staging_name, error.message())};
  // The manifest first, incomplete: a bake that dies says so (in its own folder; DIR's stays the old bake's).
  // "format" and "version" first, then what the bake holds, then `about`.
  nlohmann::ordered_json manifest = {{"format", "facewarp-bake"}, {"version", 1}};
  const nlohmann::ordered_json origin = nlohmann::ordered_json::parse(about, nullptr, false);
  manifest["complete"] = false;
  manifest["mesh_format"] = format == BakeFormat::ply && options.binary ? "ply-binary" : to_string(format);
  manifest["frames"] = {animation.take.first_frame + range.first, animation.take.first_frame + last};
  manifest["count"] = total;
  manifest["vertices"] = mesh.positions.size();
  manifest["rate"] = animation.take.rate;
  manifest["axes"] = {{"up", to_string(frame.axes.up)}, {"forward", to_string(frame.axes.forward)}};
  manifest["units"] = frame.units;
  // What reading the take left out (frames declared but absent, a row cut short): the bake is complete for
  // the take as read, and says so.
  manifest["take_warnings"] = animation.performer.warnings;
  if (origin.is_object())
    for (const auto& [key, value] : origin.items())
      if (!manifest.contains(key)) manifest[key] = value;
  if (auto saved = write_file_atomically(staging / bake_manifest_name, manifest.dump(2) + "\n"); !saved)
    return saved.error();
  std::vector<std::string> files;  // what this bake writes, by name

  // The rest mesh and every frame in the written convention.
  Mesh written = mesh;
  for (auto& p : written.positions) p = frame.apply(p);
  std::vector<glm::dvec3> positions;
  const std::function<const std::vector<glm::dvec3>&(int)> frame_positions =
      [&](int f) -> const std::vector<glm::dvec3>& {
    const auto& deformed = deformed_frame(f);
    positions.resize(deformed.size());
    for (size_t v = 0; v < deformed.size(); ++v) positions[v] = frame.apply(deformed[v]);
    return positions;
  };

  BakeResult result;
  result.frames = total;
  BakeWrite write{folder,
                  staging,
                  mesh,
                  written,
                  frame_positions,
                  range.first,
                  last,
                  animation.take.first_frame,
                  animation.take.rate,
                  options,
                  progress,
                  files,
                  manifest,
                  result};
  if (auto wrote = bake_format_row(format).write(write); !wrote) return wrote.error();
  for (const auto& [name, text] : options.extra_files) {
    if (auto saved = write_file_atomically(staging / name, text); !saved) return saved.error();
    files.push_back(name);
  }
  // No file of the user's is written over, --force or not.
  std::vector<std::string> clashes;
  for (const auto& name : files)
    if (std::find(contents->foreign.begin(), contents->foreign.end(), name) != contents->foreign.end())
      clashes.push_back(name);
  if (!clashes.empty()) {
    std::filesystem::remove_all(staging, error);
    return Error{fmt::format("{}: the bake would write over files no bake wrote ({}); they are left as they are",
                             folder.string(), some_of(clashes))};
  }
  manifest["files"] = files;
  manifest["complete"] = true;
  if (auto saved = write_file_atomically(staging / bake_manifest_name, manifest.dump(2) + "\n"); !saved)
    return saved.error();

  // The new bake is complete: the old manifest says it is being replaced, the new files move in, the new
  // manifest last, then what the old bake had that the new one has not goes.
  if (contents->previous.count(bake_manifest_name))
    if (auto old = read_file(folder / bake_manifest_name)) {
      auto replaced = nlohmann::ordered_json::parse(*old, nullptr, false);
      if (replaced.is_object()) {
        replaced["complete"] = false;
        replaced["replaced_by"] = staging_name;
        if (auto saved = write_file_atomically(folder / bake_manifest_name, replaced.dump(2) + "\n"); !saved)
          return saved.error();
      }
    }
  for (const auto& name : files) {
    std::filesystem::rename(staging / name, folder / name, error);
    if (error) return Error{fmt::format("{}: cannot move {} into place: {}", folder.string(), name, error.message())};
  }
  std::filesystem::rename(staging / bake_manifest_name, folder / bake_manifest_name, error);
  if (error) return Error{fmt::format("{}: cannot move the manifest into place: {}", folder.string(), error.message())};
  const std::set<std::string> now(files.begin(), files.end());
  for (const auto& name : contents->previous)
    if (name != bake_manifest_name && !now.count(name)) std::filesystem::remove(folder / name, error);
  std::filesystem::remove_all(staging, error);
  return result;
}

}  // namespace facewarp
