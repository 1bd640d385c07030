#include "app/mesh_caches.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

#include "geometry/file_io.h"

namespace facewarp {
namespace {

template <class T>
void append_little(std::string& bytes, T value) {
  static_assert(std::endian::native == std::endian::little);
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

template <class T>
void append_big(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  for (size_t i = sizeof(T); i-- > 0;) bytes.push_back(raw[i]);
}

// Float x y z per vertex, in either byte order.
template <void (*append)(std::string&, float)>
void append_positions(std::string& bytes, std::span<const glm::dvec3> positions) {
  bytes.reserve(bytes.size() + positions.size() * 12);
  for (const auto& p : positions)
    for (int k = 0; k < 3; ++k) append(bytes, static_cast<float>(p[k]));
}

// What every format shares: the file, the frame count check.
class CacheBase : public PointCacheWriter {
 public:
  CacheBase(const std::filesystem::path& path, size_t vertices, const CacheInfo& info)
      : path_(path), vertices_(vertices), info_(info) {}

  Expected<bool> open(const std::string& header) {
    if (auto opened = file_.open(path_); !opened) return opened;
    return file_.write(header);
  }

  Expected<bool> add(std::span<const glm::dvec3> positions) override {
    if (positions.size() != vertices_)
      return Error{fmt::format("{}: frame {} has {} positions, the mesh {} vertices", path_.string(), added_ + 1,
                               positions.size(), vertices_)};
    if (added_ >= info_.frames)
      return Error{fmt::format("{}: more than the {} frames announced", path_.string(), info_.frames)};
    buffer_.clear();
    encode(positions, buffer_);
    ++added_;
    return file_.write(buffer_);
  }

  Expected<bool> finish() override {
    if (added_ != info_.frames)
      return Error{fmt::format("{}: {} of the {} frames announced were written", path_.string(), added_, info_.frames)};
    buffer_.clear();
    trailer(buffer_);
    if (auto written = file_.write(buffer_); !written) return written;
    return file_.commit();
  }

 protected:
  virtual void encode(std::span<const glm::dvec3> positions, std::string& bytes) = 0;
  virtual void trailer(std::string&) {}
  int added() const { return added_; }
  const CacheInfo& info() const { return info_; }

 private:
  std::filesystem::path path_;
  size_t vertices_;
  CacheInfo info_;
  AtomicFileWriter file_;
  std::string buffer_;
  int added_ = 0;
};

class Pc2Writer : public CacheBase {
 public:
  using CacheBase::CacheBase;
  static std::string header(size_t vertices, const CacheInfo& info) {
    std::string bytes("POINTCACHE2", 11);
    bytes.push_back('\0');
    append_little<int32_t>(bytes, 1);
    append_little<int32_t>(bytes, static_cast<int32_t>(vertices));
    append_little<float>(bytes, static_cast<float>(info.first_frame));
    append_little<float>(bytes, 1.0f);
    append_little<int32_t>(bytes, info.frames);
    return bytes;
  }

 protected:
  void encode(std::span<const glm::dvec3> positions, std::string& bytes) override {
    append_positions<append_little<float>>(bytes, positions);
  }
};

class MddWriter : public CacheBase {
 public:
  using CacheBase::CacheBase;
  static std::string header(size_t vertices, const CacheInfo& info) {
    std::string bytes;
    append_big<int32_t>(bytes, info.frames);
    append_big<int32_t>(bytes, static_cast<int32_t>(vertices));
    for (int f = 0; f < info.frames; ++f) append_big<float>(bytes, static_cast<float>(f / info.rate));
    return bytes;
  }

 protected:
  void encode(std::span<const glm::dvec3> positions, std::string& bytes) override {
    append_positions<append_big<float>>(bytes, positions);
  }
};

void append_points(std::string& text, std::span<const glm::dvec3> positions) {
  text += '[';
  for (size_t i = 0; i < positions.size(); ++i) {
    const auto& p = positions[i];
    text += fmt::format("{}({:.7g}, {:.7g}, {:.7g})", i ? ", " : "", p.x, p.y, p.z);
  }
  text += ']';
}

class UsdaWriter : public CacheBase {
 public:
  using CacheBase::CacheBase;
  static std::string header(const Mesh& mesh, const CacheInfo& info) {
    const int last = info.first_frame + std::max(info.frames, 1) - 1;
    std::string text = fmt::format(
        "#usda 1.0\n(\n    defaultPrim = \"Face\"\n    doc = \"facewarp bake\"\n    endTimeCode = {}\n"
        "    framesPerSecond = {}\n    metersPerUnit = {}\n    startTimeCode = {}\n    timeCodesPerSecond = {}\n"
        "    upAxis = \"{}\"\n)\n\ndef Xform \"Face\" (\n    kind = \"component\"\n)\n{{\n"
        "    def Mesh \"mesh\"\n    {{\n",
        last, info.rate, info.meters_per_unit, info.first_frame, info.rate, info.up_axis);
    const auto faces = face_corners(mesh);
    text += "        int[] faceVertexCounts = [";
    for (size_t f = 0; f < faces.size(); ++f) text += fmt::format("{}{}", f ? ", " : "", faces[f].size());
    text += "]\n        int[] faceVertexIndices = [";
    bool first = true;
    for (const auto& face : faces)
      for (int c : face) {
        text += fmt::format("{}{}", first ? "" : ", ", mesh.triangles[static_cast<size_t>(c) / 3][c % 3]);
        first = false;
      }
    text += "]\n        uniform token orientation = \"rightHanded\"\n        point3f[] points = ";
    append_points(text, mesh.positions);
    text += "\n";
    if (mesh.has_uvs()) {
      text += "        texCoord2f[] primvars:st = [";
      first = true;
      for (const auto& face : faces)
        for (int c : face) {
          const auto& uv = mesh.corner_uvs[static_cast<size_t>(c)];
          text += fmt::format("{}({:.7g}, {:.7g})", first ? "" : ", ", uv.x, uv.y);
          first = false;
        }
      text += "] (\n            interpolation = \"faceVarying\"\n        )\n";
    }
    text += "        uniform token subdivisionScheme = \"none\"\n";
    text += material_subsets(mesh, faces);
    text += "        point3f[] points.timeSamples = {\n";
    return text;
  }

  // The input's materials (OBJ usemtl) as GeomSubsets of the mesh's faces in the materialBind family,
  // each named after its material (made a valid, unique prim name), so that shading is assigned per part.
  static std::string material_subsets(const Mesh& mesh, const std::vector<std::vector<int>>& faces) {
    if (mesh.triangle_polygon.size() != mesh.triangles.size()) return "";
    std::string text;
    std::vector<std::string> names;
    const std::vector<std::array<int, 3>> of_polygon = polygon_groups(mesh);
    const auto material = static_cast<size_t>(FaceGroup::Kind::material);
    for (size_t g = 0; g < mesh.face_groups.size(); ++g) {
      const FaceGroup& group = mesh.face_groups[g];
      if (group.kind != FaceGroup::Kind::material) continue;
      std::string name;
      for (char c : group.name) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) name = "_" + name;
      for (int k = 2; std::find(names.begin(), names.end(), name) != names.end() || name == "mesh"; ++k)
        name = fmt::format("{}_{}", name, k);
      names.push_back(name);
      if (text.empty()) text += "        uniform token subsetFamily:materialBind:familyType = \"nonOverlapping\"\n";
      text += fmt::format(
          "\n        def GeomSubset \"{}\" (\n            doc = \"{}\"\n        )\n        {{\n"
          "            uniform token elementType = \"face\"\n            uniform token familyName = \"materialBind\"\n"
          "            int[] indices = [",
          name, usd_escaped(group.name));
      bool first = true;
      for (size_t f = 0; f < faces.size(); ++f)
        if (of_polygon[mesh.triangle_polygon[static_cast<size_t>(faces[f][0]) / 3]][material] == static_cast<int>(g)) {
          text += fmt::format("{}{}", first ? "" : ", ", f);
          first = false;
        }
      text += "]\n        }\n\n";
    }
    return text;
  }

  static std::string usd_escaped(const std::string& text) {
    std::string out;
    for (char c : text) {
      if (c == '"' || c == '\\') out += '\\';
      if (static_cast<unsigned char>(c) >= 0x20) out += c;
    }
    return out;
  }

 protected:
  void encode(std::span<const glm::dvec3> positions, std::string& text) override {
    text += fmt::format("            {}: ", info().first_frame + added());
    append_points(text, positions);
    text += ",\n";
  }
  void trailer(std::string& text) override { text += "        }\n    }\n}\n"; }
};

}  // namespace

const char* cache_file_name(CacheFormat format) {
  switch (format) {
    case CacheFormat::pc2:
      return "take.pc2";
    case CacheFormat::mdd:
      return "take.mdd";
    case CacheFormat::usda:
      return "take.usda";
  }
  return "take";
}

Expected<std::unique_ptr<PointCacheWriter>> open_point_cache(CacheFormat format, const std::filesystem::path& path,
                                                             const Mesh& mesh, const CacheInfo& info) {
  if (info.frames < 1) return Error{path.string() + ": a point cache needs at least one frame"};
  if (!(info.rate > 0.0)) return Error{fmt::format("{}: the frame rate {} is not positive", path.string(), info.rate)};
  const size_t vertices = mesh.positions.size();
  std::unique_ptr<CacheBase> writer;
  std::string header;
  switch (format) {
    case CacheFormat::pc2:
      writer = std::make_unique<Pc2Writer>(path, vertices, info);
      header = Pc2Writer::header(vertices, info);
      break;
    case CacheFormat::mdd:
      writer = std::make_unique<MddWriter>(path, vertices, info);
      header = MddWriter::header(vertices, info);
      break;
    case CacheFormat::usda:
      writer = std::make_unique<UsdaWriter>(path, vertices, info);
      header = UsdaWriter::header(mesh, info);
      break;
  }
  if (auto opened = writer->open(header); !opened) return opened.error();
  return std::unique_ptr<PointCacheWriter>(std::move(writer));
}

}  // namespace facewarp
