#include "app/scene_bake.h"

#include <cctype>
#include <cstring>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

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

namespace {

// The input's faces (polygons kept, geometry/mesh.h: face_corners).
std::string ply_text(const Mesh& mesh, const std::vector<glm::dvec3>& positions) {
  const auto faces = face_corners(mesh);
  std::string text = fmt::format(
      "ply\nformat ascii 1.0\ncomment facewarp bake\nelement vertex {}\nproperty float x\nproperty float y\n"
      "property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
      positions.size(), faces.size());
  for (const auto& p : positions) text += fmt::format("{:.7g} {:.7g} {:.7g}\n", p.x, p.y, p.z);
  for (const auto& face : faces) {
    text += fmt::format("{}", face.size());
    for (int c : face)
      text += fmt::format(" {}", mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3]);
    text += "\n";
  }
  return text;
}

template <class T>
void append(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

// Files an earlier bake wrote: frame_NNNN.obj|ply, take.pc2, the manifest, the take report, and the
// temporary files of writes a kill interrupted (NAME.tmp-PID).
bool written_by_a_bake(const std::string& name) {
  if (name.find(".tmp-") != std::string::npos) return true;
  if (name == "take.pc2" || name == bake_manifest_name || name == "take_report.json") return true;
  if (!name.starts_with("frame_")) return false;
  size_t dot = name.find('.');
  if (dot == std::string::npos || dot == 6) return false;
  for (size_t i = 6; i < dot; ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
  std::string extension = name.substr(dot);
  return extension == ".obj" || extension == ".ply";
}

}  // namespace

Expected<int> bake(const Mesh& mesh, const SceneAnimation& animation, const FrameDeform& deform,
                   const std::filesystem::path& folder, BakeFormat format, BakeRange range,
                   const std::function<void(int, int)>& progress, const std::string& about) {
  int last = range.last < 0 ? animation.frame_count() - 1 : range.last;
  int total = last - range.first + 1;
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) return Error{fmt::format("{}: cannot create the folder: {}", folder.string(), error.message())};
  // The manifest first, incomplete: a bake that dies says so.
  nlohmann::json manifest = nlohmann::json::parse(about, nullptr, false);
  if (!manifest.is_object()) manifest = nlohmann::json::object();
  manifest["format"] = "facewarp-bake";
  manifest["version"] = 1;
  manifest["complete"] = false;
  manifest["mesh_format"] = format == BakeFormat::obj ? "obj" : format == BakeFormat::ply ? "ply" : "pc2";
  manifest["frames"] = {animation.take.first_frame + range.first, animation.take.first_frame + last};
  manifest["count"] = total;
  manifest["vertices"] = mesh.positions.size();
  // What reading the take left out (frames declared but absent, a row cut short): the bake is complete for
  // the take as read, and says so.
  manifest["take_warnings"] = animation.performer.warnings;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error))
    if (entry.is_regular_file() && written_by_a_bake(entry.path().filename().string()))
      std::filesystem::remove(entry.path(), error);
  if (auto saved = write_file_atomically(folder / bake_manifest_name, manifest.dump(2) + "\n"); !saved)
    return saved.error();
  std::string cache;
  if (format == BakeFormat::pc2) {
    // PC2: "POINTCACHE2\0", version, points, start frame, sample rate (frames between samples), samples.
    cache.append("POINTCACHE2", 11);
    cache.push_back('\0');
    append<int32_t>(cache, 1);
    append<int32_t>(cache, static_cast<int32_t>(mesh.positions.size()));
    append<float>(cache, static_cast<float>(animation.take.first_frame + range.first));
    append<float>(cache, 1.0f);
    append<int32_t>(cache, total);
    cache.reserve(cache.size() + static_cast<size_t>(total) * mesh.positions.size() * 12);
  }
  Mesh frame_mesh = mesh;
  for (int f = range.first; f <= last; ++f) {
    const auto& positions = deform(animation.take.frames[f]);
    int number = animation.take.first_frame + f;
    if (format == BakeFormat::pc2) {
      for (const auto& p : positions) {
        append<float>(cache, static_cast<float>(p.x));
        append<float>(cache, static_cast<float>(p.y));
        append<float>(cache, static_cast<float>(p.z));
      }
    } else {
      std::filesystem::path file =
          folder / fmt::format("frame_{:04d}.{}", number, format == BakeFormat::obj ? "obj" : "ply");
      Expected<bool> saved = true;
      if (format == BakeFormat::obj) {
        frame_mesh.positions = positions;
        saved = write_file_atomically(file, obj_text(frame_mesh));
      } else {
        saved = write_file_atomically(file, ply_text(mesh, positions));
      }
      if (!saved) return saved.error();
    }
    if (progress) progress(f - range.first + 1, total);
  }
  if (format == BakeFormat::pc2)
    if (auto saved = write_file_atomically(folder / "take.pc2", cache); !saved) return saved.error();
  manifest["complete"] = true;
  if (auto saved = write_file_atomically(folder / bake_manifest_name, manifest.dump(2) + "\n"); !saved)
    return saved.error();
  return total;
}

}  // namespace facewarp
