#include "app/scene_bake.h"

#include <algorithm>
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
  auto colon = text.find(':');
  if (colon == std::string::npos) return Error{fmt::format("frame range '{}' is not of the form A:B", text)};
  int first_number = animation.take.first_frame;
  int last_number = first_number + animation.frame_count() - 1;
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

std::optional<BakeFormat> parse_bake_format(const std::string& name) {
  for (BakeFormat format :
       {BakeFormat::obj, BakeFormat::ply, BakeFormat::pc2, BakeFormat::mdd, BakeFormat::usda, BakeFormat::glb})
    if (name == to_string(format)) return format;
  return std::nullopt;
}

const char* to_string(BakeFormat format) {
  switch (format) {
    case BakeFormat::obj:
      return "obj";
    case BakeFormat::ply:
      return "ply";
    case BakeFormat::pc2:
      return "pc2";
    case BakeFormat::mdd:
      return "mdd";
    case BakeFormat::usda:
      return "usda";
    case BakeFormat::glb:
      return "glb";
  }
  return "obj";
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

template <class T>
void append(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

// The input's faces (polygons kept, geometry/mesh.h: face_corners), in text or binary little-endian.
std::string ply_bytes(const Mesh& mesh, const std::vector<std::vector<int>>& faces,
                      const std::vector<glm::dvec3>& positions, bool binary) {
  std::string bytes = fmt::format(
      "ply\nformat {} 1.0\ncomment facewarp bake\nelement vertex {}\nproperty float x\nproperty float y\n"
      "property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
      binary ? "binary_little_endian" : "ascii", positions.size(), faces.size());
  auto vertex = [&](int c) { return mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3]; };
  if (binary) {
    bytes.reserve(bytes.size() + positions.size() * 12 + faces.size() * 17);
    for (const auto& p : positions)
      for (int k = 0; k < 3; ++k) append<float>(bytes, static_cast<float>(p[k]));
    for (const auto& face : faces) {
      append<uint8_t>(bytes, static_cast<uint8_t>(face.size()));
      for (int c : face) append<int32_t>(bytes, vertex(c));
    }
    return bytes;
  }
  for (const auto& p : positions) bytes += fmt::format("{:.7g} {:.7g} {:.7g}\n", p.x, p.y, p.z);
  for (const auto& face : faces) {
    bytes += fmt::format("{}", face.size());
    for (int c : face) bytes += fmt::format(" {}", vertex(c));
    bytes += "\n";
  }
  return bytes;
}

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

}  // namespace

Expected<BakeResult> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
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
  auto frame_positions = [&](int f) -> const std::vector<glm::dvec3>& {
    const auto& deformed = deform(animation.take.frames[static_cast<size_t>(f)]);
    positions.resize(deformed.size());
    for (size_t v = 0; v < deformed.size(); ++v) positions[v] = frame.apply(deformed[v]);
    return positions;
  };

  BakeResult result;
  result.frames = total;
  if (format == BakeFormat::glb) {
    GltfOptions gltf_options = options.gltf;
    gltf_options.first_frame = animation.take.first_frame + range.first;
    int done = 0;
    auto gltf = write_glb(
        staging / "take.glb", written, total, animation.take.rate,
        [&](int f) {
          auto p = frame_positions(range.first + f);
          if (progress) progress(++done, 3 * total);
          return p;
        },
        gltf_options);
    if (!gltf) return gltf.error();
    files.push_back("take.glb");
    result.gltf = *gltf;
    manifest["gltf"] = {{"targets", gltf->targets},
                        {"tolerance", options.gltf.tolerance},
                        {"max_error", gltf->max_error},
                        {"rms_error", gltf->rms_error},
                        {"worst_frame", animation.take.first_frame + range.first + gltf->worst_frame},
                        {"file_vertices", gltf->vertices},
                        {"head_motion_on_node", gltf->head_motion}};
  } else if (format == BakeFormat::pc2 || format == BakeFormat::mdd || format == BakeFormat::usda) {
    const CacheFormat cache_format = format == BakeFormat::pc2   ? CacheFormat::pc2
                                     : format == BakeFormat::mdd ? CacheFormat::mdd
                                                                 : CacheFormat::usda;
    CacheInfo info{.frames = total,
                   .first_frame = animation.take.first_frame + range.first,
                   .rate = animation.take.rate,
                   .up_axis = static_cast<char>(std::toupper(to_string(frame.axes.up).back())),
                   .meters_per_unit = meters_per_unit(frame.units)};
    if (cache_format == CacheFormat::usda && frame.axes.up != glm::ivec3(0, 1, 0) &&
        frame.axes.up != glm::ivec3(0, 0, 1))
      return Error{fmt::format("{}: USD's upAxis is Y or Z; bake with --up y or --up z (the scene is {}-up)",
                               folder.string(), to_string(frame.axes.up))};
    auto cache = open_point_cache(cache_format, staging / cache_file_name(cache_format), written, info);
    files.push_back(cache_file_name(cache_format));
    if (!cache) return cache.error();
    for (int f = range.first; f <= last; ++f) {
      if (auto added = (*cache)->add(frame_positions(f)); !added) return added.error();
      if (progress) progress(f - range.first + 1, total);
    }
    if (auto finished = (*cache)->finish(); !finished) return finished.error();
  } else {
    const auto faces = face_corners(mesh);
    for (int f = range.first; f <= last; ++f) {
      const auto& p = frame_positions(f);
      int number = animation.take.first_frame + f;
      const std::string name = fmt::format("frame_{:04d}.{}", number, to_string(format));
      const std::filesystem::path file = staging / name;
      files.push_back(name);
      Expected<bool> saved = true;
      if (format == BakeFormat::obj) {
        written.positions = p;
        saved = write_file_atomically(file, obj_text(written));
      } else {
        saved = write_file_atomically(file, ply_bytes(mesh, faces, p, options.binary));
      }
      if (!saved) return saved.error();
      if (progress) progress(f - range.first + 1, total);
    }
  }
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
