#include "geometry/mesh_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "geometry/file_io.h"

namespace facewarp {
namespace {

using OpenMeshPoly = OpenMesh::PolyMesh_ArrayKernelT<>;

[[noreturn]] void fail(const std::filesystem::path& path, size_t line, const std::string& what) {
  if (line == 0) throw DataError(fmt::format("{}: {}", path.string(), what));
  throw DataError(fmt::format("{}:{}: {}", path.string(), line, what));
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

bool parse_finite(std::string_view word, double& value) {
  std::string text(word);
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  // Beyond ±1e9 a coordinate is a mistake in any unit (and single-precision readers overflow).
  return end == text.c_str() + text.size() && std::isfinite(value) && std::abs(value) <= 1e9;
}

bool parse_int(std::string_view word, long& value) {
  auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
  return ec == std::errc() && end == word.data() + word.size();
}

// Splits into lines, remembering 1-based line numbers.
std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

// What a scan found: the vertices and faces the file declares (0 vertices: numbered as read, STL),
// and whether every face has texture coordinates.
struct Scan {
  size_t vertices = 0, faces = 0;
  bool uvs = false;
  // The faces' corners in file order (CSR), where the format numbers its vertices (not STL): what the
  // mesh's triangles are made of, whatever OpenMesh does to keep its own structure manifold.
  std::vector<int> face_start{0}, corners;
  // For OBJ: the file as OpenMesh is given it, exactly what was checked (see scan_obj).
  std::string checked;
  // For OBJ: its named groups, and the ones the next face goes into (one per kind; -1: none).
  std::vector<FaceGroup> groups;
  std::array<int, 3> current_group{-1, -1, -1};
  void add_face(const std::vector<long>& face) {
    for (int g : current_group)
      if (g >= 0) groups[g].polygons.push_back(static_cast<int>(face_start.size()) - 1);
    for (long v : face) corners.push_back(static_cast<int>(v));
    face_start.push_back(static_cast<int>(corners.size()));
  }
  // `o NAME`, `g NAME` or `usemtl NAME`: the faces that follow are in that group (an empty name: in none
  // of that kind). A name given again continues its group.
  void start_group(FaceGroup::Kind kind, std::string name) {
    int& current = current_group[static_cast<size_t>(kind)];
    current = -1;
    if (name.empty()) return;
    for (size_t g = 0; g < groups.size(); ++g)
      if (groups[g].kind == kind && groups[g].name == name) current = static_cast<int>(g);
    if (current < 0) {
      current = static_cast<int>(groups.size());
      groups.push_back({kind, std::move(name), {}});
    }
  }
};

// Fails when a face names one vertex twice (OpenMesh would drop it without a word).
void check_distinct(const std::filesystem::path& path, size_t line, const std::vector<long>& corners,
                    const std::string& face, long shown_offset) {
  for (size_t a = 0; a < corners.size(); ++a)
    for (size_t b = a + 1; b < corners.size(); ++b)
      if (corners[a] == corners[b])
        fail(path, line, fmt::format("{} repeats vertex {} (a degenerate face)", face, corners[a] + shown_offset));
}

// The file is checked line by line, and OpenMesh is handed exactly what was checked (Scan::checked): its
// reader tokenises lines its own way (control characters, a bare `mtllib`, a keyword run into junk) and,
// where it then counts vertices or texture coordinates otherwise, wrote past its arrays on a fuzzed file.
// Only `v x y z`, `vt u v` and `f` with resolved 1-based indices (`v` or `v/vt`) reach it; the faces'
// objects, groups and materials are kept by the scan (Mesh::face_groups), normals and anything else dropped.
Scan scan_obj(const std::filesystem::path& path, std::string_view text) {
  auto lines = split_lines(text);
  size_t vertices = 0, texcoords = 0, faces = 0;
  size_t line_with_uvs = 0, line_without_uvs = 0;
  Scan scan;
  std::vector<long> corners;
  for (size_t i = 0; i < lines.size(); ++i) {
    auto words = split_words(lines[i]);
    if (words.empty() || words[0][0] == '#') continue;
    size_t line = i + 1;
    if (words[0] == "o" || words[0] == "g" || words[0] == "usemtl") {
      std::string name;
      for (size_t k = 1; k < words.size(); ++k) name += (k > 1 ? " " : "") + std::string(words[k]);
      if (name.size() > 256) fail(path, line, fmt::format("'{}' name is longer than 256 characters", words[0]));
      scan.start_group(words[0] == "o"   ? FaceGroup::Kind::object
                       : words[0] == "g" ? FaceGroup::Kind::group
                                         : FaceGroup::Kind::material,
                       std::move(name));
    } else if (words[0] == "v") {
      if (words.size() < 4) fail(path, line, "vertex needs three coordinates");
      double value[3];
      for (int k = 1; k <= 3; ++k)
        if (!parse_finite(words[k], value[k - 1]))
          fail(path, line, fmt::format("vertex coordinate '{}' is not a finite number within \u00b11e9", words[k]));
      ++vertices;
      scan.checked += fmt::format("v {} {} {}\n", value[0], value[1], value[2]);
    } else if (words[0] == "vt") {
      double u, v;
      if (words.size() < 3 || !parse_finite(words[1], u) || !parse_finite(words[2], v))
        fail(path, line, "texture coordinate needs two finite numbers");
      ++texcoords;
      scan.checked += fmt::format("vt {} {}\n", u, v);
    } else if (words[0] == "f") {
      if (words.size() < 4) fail(path, line, "face needs at least three corners");
      corners.clear();
      std::vector<long> uv_corners;
      bool every_corner_uv = true;
      for (size_t k = 1; k < words.size(); ++k) {
        std::string_view corner = words[k];
        size_t slash = corner.find('/');
        long index;
        if (!parse_int(corner.substr(0, slash), index))
          fail(path, line, fmt::format("face corner '{}' is not a vertex index", corner));
        long resolved = index < 0 ? static_cast<long>(vertices) + index : index - 1;
        if (index == 0 || resolved < 0 || resolved >= static_cast<long>(vertices))
          fail(path, line,
               fmt::format("face refers to vertex {} but only {} vertices are defined so far", index, vertices));
        corners.push_back(resolved);
        every_corner_uv = every_corner_uv && slash != std::string_view::npos &&
                          !corner.substr(slash + 1, corner.find('/', slash + 1) - slash - 1).empty();
        if (slash != std::string_view::npos) {
          std::string_view rest = corner.substr(slash + 1);
          std::string_view uv = rest.substr(0, rest.find('/'));
          long t;
          if (!uv.empty() && (!parse_int(uv, t) || t == 0 ||
                              (t < 0 ? static_cast<long>(texcoords) + t : t - 1) >= static_cast<long>(texcoords) ||
                              (t < 0 && static_cast<long>(texcoords) + t < 0)))
            fail(path, line, fmt::format("face corner '{}' refers to a missing texture coordinate", corner));
          if (!uv.empty()) uv_corners.push_back(t < 0 ? static_cast<long>(texcoords) + t : t - 1);
        }
      }
      scan.checked += "f";
      for (size_t k = 0; k < corners.size(); ++k)
        scan.checked += every_corner_uv ? fmt::format(" {}/{}", corners[k] + 1, uv_corners[k] + 1)
                                        : fmt::format(" {}", corners[k] + 1);
      scan.checked += "\n";
      check_distinct(path, line, corners, "face", 1);
      scan.add_face(corners);
      size_t& first = every_corner_uv ? line_with_uvs : line_without_uvs;
      if (first == 0) first = line;
      if (line_with_uvs && line_without_uvs)
        fail(path, std::max(line_with_uvs, line_without_uvs),
             line_without_uvs > line_with_uvs
                 ? fmt::format("face has no texture coordinates while the face on line {} has; give every face "
                               "texture coordinates or none",
                               line_with_uvs)
                 : fmt::format("face has texture coordinates while the face on line {} has none; give every face "
                               "texture coordinates or none",
                               line_without_uvs));
      ++faces;
    }
  }
  if (vertices == 0) fail(path, 0, "no vertices (is this an OBJ file?)");
  if (faces == 0) fail(path, 0, "no faces");
  scan.vertices = vertices;
  scan.faces = faces;
  scan.uvs = line_with_uvs > 0;
  return scan;
}

// OpenMesh reads OFF from a stream as text whatever its header says, takes the counts from the tokens
// after the first line and one face's indices straight after another's. So the file is checked here
// and handed to OpenMesh rewritten as exactly what was checked: "OFF", the counts on their own line,
// three coordinates per vertex line and "n i1 .. in" per face (counts on the header line, per-vertex
// extras and face colours are allowed in the file and dropped).
std::string canonical_off(const std::filesystem::path& path, std::string_view text, Scan& scan) {
  auto lines = split_lines(text);
  size_t i = 0;
  auto next_content = [&]() -> std::vector<std::string_view> {
    while (i < lines.size()) {
      auto words = split_words(lines[i++]);  // OpenMesh's OFF reader takes no comments
      if (!words.empty()) return words;
    }
    return {};
  };
  auto header = next_content();
  // [ST][C][N][4][n]OFF
  auto is_off_keyword = [](std::string_view word) {
    if (!word.ends_with("OFF")) return false;
    word.remove_suffix(3);
    for (std::string_view prefix : {"ST", "C", "N", "4", "n"})
      if (word.starts_with(prefix)) word.remove_prefix(prefix.size());
    return word.empty();
  };
  if (header.empty() || !is_off_keyword(header[0])) fail(path, 1, "missing OFF header");
  if (header.size() > 1 && header[1] == "BINARY")
    fail(path, i, "binary OFF is not supported: write the mesh as text OFF, OBJ or PLY");
  std::vector<std::string_view> counts(header.begin() + 1, header.end());
  if (counts.empty()) counts = next_content();
  long vertices, faces;
  if (counts.size() < 2 || !parse_int(counts[0], vertices) || !parse_int(counts[1], faces) || vertices <= 0 ||
      faces <= 0)
    fail(path, i, "expected 'vertex_count face_count edge_count'");
  std::string out = fmt::format("OFF\n{} {} 0\n", vertices, faces);
  out.reserve(text.size() + out.size());
  for (long v = 0; v < vertices; ++v) {
    auto words = next_content();
    if (words.size() < 3) fail(path, i, fmt::format("vertex {} of {} missing or short", v, vertices));
    for (int k = 0; k < 3; ++k) {
      double value;
      if (!parse_finite(words[k], value))
        fail(path, i, fmt::format("vertex coordinate '{}' is not a finite number within \u00b11e9", words[k]));
      out.append(words[k]).push_back(k < 2 ? ' ' : '\n');
    }
  }
  for (long f = 0; f < faces; ++f) {
    auto words = next_content();
    long n;
    if (words.empty() || !parse_int(words[0], n)) fail(path, i, fmt::format("face {} of {} missing", f, faces));
    if (n < 3 || static_cast<long>(words.size()) < n + 1)
      fail(path, i, fmt::format("face {} needs at least three vertex indices", f));
    std::vector<long> corners;
    for (long k = 1; k <= n; ++k) {
      long index;
      if (!parse_int(words[k], index) || index < 0 || index >= vertices)
        fail(path, i, fmt::format("face {} refers to vertex '{}' (file has {} vertices)", f, words[k], vertices));
      corners.push_back(index);
    }
    check_distinct(path, i, corners, fmt::format("face {}", f), 0);
    scan.add_face(corners);
    for (long k = 0; k <= n; ++k) out.append(words[k]).push_back(k < n ? ' ' : '\n');
  }
  scan.vertices = static_cast<size_t>(vertices);
  scan.faces = static_cast<size_t>(faces);
  return out;
}

size_t ply_type_size(std::string_view type) {
  static const std::map<std::string_view, size_t> sizes = {{"char", 1},  {"int8", 1},    {"uchar", 1},  {"uint8", 1},
                                                           {"short", 2}, {"int16", 2},   {"ushort", 2}, {"uint16", 2},
                                                           {"int", 4},   {"int32", 4},   {"uint", 4},   {"uint32", 4},
                                                           {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  auto found = sizes.find(type);
  return found == sizes.end() ? 0 : found->second;
}

// One binary PLY scalar of `type` at `at` (bounds checked by the caller).
double ply_scalar(std::string_view type, const char* at, bool big_endian) {
  const size_t size = ply_type_size(type);
  unsigned char bytes[8];
  std::memcpy(bytes, at, size);
  if (big_endian) std::reverse(bytes, bytes + size);
  auto as = [&]<typename T>(T) {
    T value;
    std::memcpy(&value, bytes, sizeof value);
    return static_cast<double>(value);
  };
  if (type == "char" || type == "int8") return as(int8_t{});
  if (type == "uchar" || type == "uint8") return as(uint8_t{});
  if (type == "short" || type == "int16") return as(int16_t{});
  if (type == "ushort" || type == "uint16") return as(uint16_t{});
  if (type == "int" || type == "int32") return as(int32_t{});
  if (type == "uint" || type == "uint32") return as(uint32_t{});
  if (type == "float" || type == "float32") return as(float{});
  return as(double{});
}

Scan scan_ply(const std::filesystem::path& path, std::string_view text) {
  auto lines = split_lines(text);
  if (lines.empty() || lines[0] != "ply") fail(path, 1, "missing 'ply' magic line");
  struct Element {
    std::string name;
    long count = 0;
    std::vector<std::vector<std::string_view>> properties;
  };
  std::vector<Element> elements;
  std::string format;
  size_t header_bytes = 0, end_line = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    // OpenMesh's header parser can loop forever on malformed headers: only well-formed ones pass.
    if (std::any_of(lines[i].begin(), lines[i].end(),
                    [](char c) { return (static_cast<unsigned char>(c) < 32 && c != '\t' && c != '\r') || c == 127; }))
      fail(path, i + 1, "header line has control characters");
    auto words = split_words(lines[i]);
    if (words.empty()) continue;
    if (words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "format") {
      if (words.size() != 3 || words[2] != "1.0") fail(path, i + 1, "format line must be 'format TYPE 1.0'");
      format = words[1];
    } else if (words[0] == "element") {
      long count;
      if (words.size() != 3 || !parse_int(words[2], count) || count < 0)
        fail(path, i + 1, "element line must be 'element NAME COUNT'");
      for (const Element& e : elements)
        if (e.name == words[1]) fail(path, i + 1, fmt::format("element '{}' is declared twice", words[1]));
      // (OpenMesh's header parser takes time and memory exponential in the header's length on some
      // malformed headers: real files have a handful of elements and properties.)
      if (elements.size() == 16) fail(path, i + 1, "more than 16 elements");
      elements.push_back({std::string(words[1]), count, {}});
    } else if (words[0] == "property") {
      if (elements.empty()) fail(path, i + 1, "property before any element");
      const bool is_list = words.size() >= 2 && words[1] == "list";
      if (words.size() != (is_list ? 5u : 3u) || ply_type_size(words[1 + (is_list ? 1 : 0)]) == 0 ||
          (is_list && ply_type_size(words[3]) == 0))
        fail(path, i + 1,
             "malformed property line (expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME')");
      for (const auto& property : elements.back().properties)
        if (property.back() == words.back())
          fail(path, i + 1, fmt::format("element '{}' has property '{}' twice", elements.back().name, words.back()));
      if (elements.back().properties.size() == 64)
        fail(path, i + 1, fmt::format("element '{}' has more than 64 properties", elements.back().name));
      elements.back().properties.push_back(words);
    } else if (words[0] == "end_header") {
      if (words.size() != 1) fail(path, i + 1, "malformed end_header line");
      end_line = i + 1;
      header_bytes = static_cast<size_t>(lines[i].data() + lines[i].size() - text.data());
      header_bytes = text.find('\n', header_bytes) + 1;
      break;
    } else {
      fail(path, i + 1, fmt::format("unknown header line '{}'", words[0]));
    }
  }
  if (end_line == 0) fail(path, 0, "header has no end_header");
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    fail(path, 2, "unknown format '" + format + "'");
  auto vertex = std::find_if(elements.begin(), elements.end(), [](const Element& e) { return e.name == "vertex"; });
  if (vertex == elements.end() || vertex->count == 0) fail(path, 0, "no vertex element");
  for (const char* axis : {"x", "y", "z"}) {
    if (std::none_of(vertex->properties.begin(), vertex->properties.end(),
                     [&](const auto& p) { return p.back() == axis; }))
      fail(path, 0, fmt::format("vertex element has no '{}' property", axis));
  }
  Scan scan;
  scan.vertices = static_cast<size_t>(vertex->count);
  auto has_property = [](const Element& element, std::initializer_list<std::string_view> names) {
    return std::all_of(names.begin(), names.end(), [&](std::string_view name) {
      return std::any_of(element.properties.begin(), element.properties.end(),
                         [&](const auto& p) { return p.back() == name; });
    });
  };
  auto face = std::find_if(elements.begin(), elements.end(), [](const Element& e) { return e.name == "face"; });
  if (face != elements.end()) scan.faces = static_cast<size_t>(face->count);
  scan.uvs = has_property(*vertex, {"u", "v"}) || has_property(*vertex, {"s", "t"}) ||
             has_property(*vertex, {"texture_u", "texture_v"}) ||
             (face != elements.end() && has_property(*face, {"texcoord"}));
  auto is_index_list = [](const std::vector<std::string_view>& property) {
    return property[1] == "list" && (property.back() == "vertex_indices" || property.back() == "vertex_index");
  };
  if (format == "ascii") {
    size_t line = end_line;
    for (const auto& element : elements) {
      for (long k = 0; k < element.count; ++k) {
        while (line < lines.size() && split_words(lines[line]).empty()) ++line;
        if (line >= lines.size())
          fail(path, line, fmt::format("file ends inside element '{}' ({} of {})", element.name, k, element.count));
        auto words = split_words(lines[line]);
        ++line;
        size_t w = 0;
        for (const auto& property : element.properties) {
          if (w >= words.size()) fail(path, line, "too few values");
          if (property[1] == "list") {
            long n;
            if (!parse_int(words[w++], n) || n < 0 || w + n > words.size()) fail(path, line, "malformed list");
            std::vector<long> corners;
            for (long j = 0; j < n; ++j, ++w) {
              long index;
              if (element.name == "face" && is_index_list(property) &&
                  (!parse_int(words[w], index) || index < 0 || index >= vertex->count))
                fail(path, line,
                     fmt::format("face refers to vertex '{}' (file has {} vertices)", words[w], vertex->count));
              if (element.name == "face" && is_index_list(property)) corners.push_back(index);
            }
            check_distinct(path, line, corners, "face", 0);
            if (element.name == "face" && is_index_list(property)) scan.add_face(corners);
          } else {
            double value;
            if (!parse_finite(words[w++], value)) fail(path, line, "value is not a finite number");
          }
        }
      }
    }
    return scan;
  }
  // Binary: every element walked as the header declares it, so that a short body and a face pointing
  // past the vertices or repeating one are named.
  const bool big_endian = format == "binary_big_endian";
  size_t at = header_bytes;
  auto need = [&](size_t bytes, const Element& element, long k) {
    if (at + bytes > text.size())
      fail(path, 0,
           fmt::format("binary body is truncated in element '{}' ({} of {}; {} bytes)", element.name, k, element.count,
                       text.size()));
  };
  std::vector<long> corners;
  for (const auto& element : elements) {
    for (long k = 0; k < element.count; ++k) {
      for (const auto& property : element.properties) {
        if (property[1] != "list") {
          const size_t size = ply_type_size(property[1]);
          need(size, element, k);
          at += size;
          continue;
        }
        const size_t count_size = ply_type_size(property[2]), item_size = ply_type_size(property[3]);
        need(count_size, element, k);
        const double n = ply_scalar(property[2], text.data() + at, big_endian);
        at += count_size;
        if (!(n >= 0.0) || n > 1e9)
          fail(path, 0, fmt::format("element '{}' {} has a list of {} items", element.name, k, n));
        need(static_cast<size_t>(n) * item_size, element, k);
        if (&element == &*face && is_index_list(property)) {
          corners.clear();
          for (size_t j = 0; j < static_cast<size_t>(n); ++j) {
            const double index = ply_scalar(property[3], text.data() + at + j * item_size, big_endian);
            if (!(index >= 0.0) || index >= static_cast<double>(vertex->count))
              fail(path, 0, fmt::format("face {} refers to vertex {} (file has {} vertices)", k, index, vertex->count));
            corners.push_back(static_cast<long>(index));
          }
          check_distinct(path, 0, corners, fmt::format("face {}", k), 0);
          scan.add_face(corners);
        }
        at += static_cast<size_t>(n) * item_size;
      }
    }
  }
  return scan;
}

// ASCII STL starts with "solid" and has facets; a binary one has an 80-byte header (which may start
// with "solid" too) and no "facet" keyword.
bool is_ascii_stl(std::string_view text) {
  return text.substr(0, 5) == "solid" && text.find("facet", 0) != std::string_view::npos;
}

Scan scan_stl(const std::filesystem::path& path, std::string_view text) {
  bool ascii = is_ascii_stl(text);
  Scan scan;
  if (!ascii) {
    if (text.size() < 84) fail(path, 0, "too short for a binary STL file");
    uint32_t triangles;
    std::memcpy(&triangles, text.data() + 80, 4);
    if (text.size() < 84 + 50 * static_cast<size_t>(triangles))
      fail(path, 0, fmt::format("binary STL declares {} triangles but is only {} bytes", triangles, text.size()));
    if (triangles == 0) fail(path, 0, "no triangles");
    // Every corner's raw floats, before OpenMesh welds corners by position (a NaN corner would become
    // another vertex's copy and the triangle come apart).
    for (uint32_t t = 0; t < triangles; ++t)
      for (int corner = 0; corner < 3; ++corner)
        for (int k = 0; k < 3; ++k) {
          float value;
          std::memcpy(&value, text.data() + 84 + 50 * static_cast<size_t>(t) + 12 + 12 * corner + 4 * k, 4);
          if (!std::isfinite(value) || std::abs(value) > 1e9f)
            fail(path, 0,
                 fmt::format("triangle {} corner {} has the coordinate {} (not a finite number within \u00b11e9)", t,
                             corner, value));
        }
    scan.faces = triangles;
  } else {
    // Every "vertex x y z" line has three finite numbers (OpenMesh would keep a NaN as a vertex).
    size_t line = 1;
    for (size_t start = 0; start < text.size(); ++line) {
      size_t end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      std::string_view row = text.substr(start, end - start);
      start = end + 1;
      size_t first = row.find_first_not_of(" \t\r");
      if (first != std::string_view::npos && row.substr(first, 6) == "facet ") ++scan.faces;
      if (first == std::string_view::npos || row.substr(first, 7) != "vertex ") continue;
      std::istringstream words{std::string(row.substr(first + 7))};
      std::string word;
      for (int k = 0; k < 3; ++k) {
        double value;
        if (!(words >> word) || !parse_finite(word, value))
          fail(path, line, fmt::format("vertex coordinate '{}' is not a finite number within \u00b11e9", word));
      }
    }
  }
  return scan;  // no vertex count: STL vertices are numbered by first appearance
}

std::string lowercase_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

Mesh load_mesh_or_throw(const std::filesystem::path& path) {
  auto content = read_input_file(path);
  if (!content) throw DataError(content.error().message);
  const std::string extension = lowercase_extension(without_gz(path));
  Scan scan;
  if (extension == ".obj") {
    scan = scan_obj(path, *content);
    *content = std::move(scan.checked);
  } else if (extension == ".off")
    *content = canonical_off(path, *content, scan);
  else if (extension == ".ply")
    scan = scan_ply(path, *content);
  else if (extension == ".stl")
    scan = scan_stl(path, *content);
  else
    fail(path, 0, "unknown mesh format '" + extension + "' (expected .obj, .ply, .off or .stl)");

  OpenMeshPoly source;
  source.request_vertex_texcoords2D();
  source.request_halfedge_texcoords2D();
  OpenMesh::IO::Options options;
  options += OpenMesh::IO::Options::VertexTexCoord;
  options += OpenMesh::IO::Options::FaceTexCoord;
  // From a stream OpenMesh cannot tell a binary STL from an ASCII one: it must be told.
  if (extension == ".stl" && !is_ascii_stl(*content)) options += OpenMesh::IO::Options::Binary;
  std::ostringstream discarded;  // OpenMesh's own chatter; our scan reports what matters
  auto* previous = std::cerr.rdbuf(discarded.rdbuf());
  std::istringstream stream(*content, std::ios::binary);
  bool read = OpenMesh::IO::read_mesh(source, stream, extension.substr(1), options);
  std::cerr.rdbuf(previous);
  if (!read) fail(path, 0, "OpenMesh could not read the file");
  size_t declared_vertices = scan.vertices;
  if (declared_vertices == 0) declared_vertices = source.n_vertices();
  // Every face the file has must have been read: OpenMesh drops degenerate ones (an STL facet with two
  // corners at one point; the other formats' were refused above).
  if (scan.faces > 0 && source.n_faces() != scan.faces)
    fail(path, 0,
         fmt::format("{} of the file's {} faces could be read; the others are degenerate (two corners at one "
                     "point) or repeat a face",
                     source.n_faces(), scan.faces));
  if (source.n_vertices() < declared_vertices)
    fail(path, 0, fmt::format("read {} vertices, file declares {}", source.n_vertices(), declared_vertices));

  Mesh mesh;
  mesh.positions.resize(declared_vertices);
  for (size_t v = 0; v < declared_vertices; ++v) {
    auto p = source.point(OpenMeshPoly::VertexHandle(static_cast<int>(v)));
    mesh.positions[v] = {p[0], p[1], p[2]};
    // Binary PLY and STL carry raw floats that no text scan checked: a NaN or an overflowing value
    // would later break every distance.
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(mesh.positions[v][k]) || std::abs(mesh.positions[v][k]) > 1e9)
        fail(path, 0,
             fmt::format("vertex {} has the coordinate {} (not a finite number within \u00b11e9)", v,
                         mesh.positions[v][k]));
  }
  // OpenMesh duplicates the vertices of faces that would make the mesh non-manifold and appends the
  // copies. Where the scan has the faces' corners (every format but STL), they are the triangles' vertices;
  // for STL, whose vertices are their positions, each copy maps back to the vertex at its position.
  const bool scanned_corners = scan.face_start.size() == source.n_faces() + 1;
  std::vector<int> original(source.n_vertices());
  for (size_t v = 0; v < declared_vertices; ++v) original[v] = static_cast<int>(v);
  if (!scanned_corners && source.n_vertices() > declared_vertices) {
    std::map<std::array<float, 3>, int> by_position;
    for (size_t v = declared_vertices; v-- > 0;) {
      auto p = source.point(OpenMeshPoly::VertexHandle(static_cast<int>(v)));
      by_position[{p[0], p[1], p[2]}] = static_cast<int>(v);
    }
    for (size_t v = declared_vertices; v < source.n_vertices(); ++v) {
      auto p = source.point(OpenMeshPoly::VertexHandle(static_cast<int>(v)));
      auto found = by_position.find({p[0], p[1], p[2]});
      if (found == by_position.end()) fail(path, 0, "internal: unmatched duplicated vertex");
      original[v] = found->second;
    }
  }

  bool halfedge_uvs = scan.uvs && options.face_has_texcoord();
  bool vertex_uvs = scan.uvs && !halfedge_uvs && options.vertex_has_texcoord();
  for (auto face : source.faces()) {
    std::vector<int> corners;
    std::vector<glm::dvec2> uvs;
    for (auto halfedge : source.fh_range(face)) {
      int v = source.to_vertex_handle(halfedge).idx();
      const size_t k = corners.size(), f = static_cast<size_t>(face.idx());
      if (scanned_corners && scan.face_start[f] + static_cast<int>(k) >= scan.face_start[f + 1])
        fail(path, 0, fmt::format("internal: face {} has more corners than the file gives it", f));
      corners.push_back(scanned_corners ? scan.corners[scan.face_start[f] + k] : original[v]);
      OpenMesh::Vec2f uv(0.0f, 0.0f);
      if (halfedge_uvs)
        uv = source.texcoord2D(halfedge);
      else if (vertex_uvs)
        uv = source.texcoord2D(source.to_vertex_handle(halfedge));
      uvs.push_back({uv[0], uv[1]});
    }
    // A face's halfedge points at its first corner in file order, so the fan starts there. A polygon
    // that is not convex in its plane is cut into ears instead (a fan would flip triangles over); its
    // triangles are then written back as triangles.
    std::vector<glm::dvec3> points;
    for (int c : corners) points.push_back(mesh.positions[static_cast<size_t>(c)]);
    for (const auto& [a, b, c] : polygon_triangles(points)) {
      mesh.triangles.push_back({corners[a], corners[b], corners[c]});
      mesh.triangle_polygon.push_back(mesh.polygon_count);
      if (halfedge_uvs || vertex_uvs) {
        mesh.corner_uvs.push_back(uvs[a]);
        mesh.corner_uvs.push_back(uvs[b]);
        mesh.corner_uvs.push_back(uvs[c]);
      }
    }
    ++mesh.polygon_count;
  }
  if (mesh.triangles.empty()) fail(path, 0, "no faces could be read");
  for (FaceGroup& group : scan.groups)
    if (!group.polygons.empty()) mesh.face_groups.push_back(std::move(group));
  return mesh;
}

}  // namespace

std::vector<std::array<int, 3>> polygon_triangles(std::span<const glm::dvec3> points) {
  const int n = static_cast<int>(points.size());
  std::vector<std::array<int, 3>> triangles;
  if (n < 3) return triangles;
  // The polygon's plane (Newell's normal) and its corners in it.
  glm::dvec3 normal(0.0);
  for (int k = 0; k < n; ++k) {
    const glm::dvec3 &p = points[k], &q = points[(k + 1) % n];
    normal += glm::dvec3((p.y - q.y) * (p.z + q.z), (p.z - q.z) * (p.x + q.x), (p.x - q.x) * (p.y + q.y));
  }
  const double length = glm::length(normal);
  auto fan = [&] {
    for (int k = 1; k + 1 < n; ++k) triangles.push_back({0, k, k + 1});
    return triangles;
  };
  // A triangle, a quad (the shapes of a blendshape rig must share their triangles, and a quad folds only
  // where the rig moves it so), a polygon with no area: as the file has it.
  if (n <= 4 || !(length > 0.0)) return fan();
  normal /= length;
  const glm::dvec3 u = glm::normalize(std::abs(normal.x) < 0.9 ? glm::cross(normal, glm::dvec3(1, 0, 0))
                                                               : glm::cross(normal, glm::dvec3(0, 1, 0)));
  const glm::dvec3 v = glm::cross(normal, u);
  std::vector<glm::dvec2> flat(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) flat[static_cast<size_t>(k)] = {glm::dot(points[k], u), glm::dot(points[k], v)};
  auto turn = [&](int a, int b, int c) {
    const glm::dvec2 ab = flat[static_cast<size_t>(b)] - flat[static_cast<size_t>(a)],
                     ac = flat[static_cast<size_t>(c)] - flat[static_cast<size_t>(a)];
    return ab.x * ac.y - ab.y * ac.x;
  };
  // Two edges that are not neighbours crossing: no triangles follow such a polygon.
  auto crosses = [&](int a, int b, int c, int d) {
    const double t1 = turn(a, b, c), t2 = turn(a, b, d), t3 = turn(c, d, a), t4 = turn(c, d, b);
    return ((t1 > 0.0 && t2 < 0.0) || (t1 < 0.0 && t2 > 0.0)) && ((t3 > 0.0 && t4 < 0.0) || (t3 < 0.0 && t4 > 0.0));
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 2; j < n; ++j)
      if ((j + 1) % n != i && crosses(i, (i + 1) % n, j, (j + 1) % n)) return fan();
  bool convex = true;
  for (int k = 0; k < n && convex; ++k) convex = turn(k, (k + 1) % n, (k + 2) % n) >= 0.0;
  if (convex) return fan();
  // Ear clipping: a corner whose triangle turns the polygon's way and holds no other corner.
  std::vector<int> left(static_cast<size_t>(n));
  std::iota(left.begin(), left.end(), 0);
  auto inside = [&](int p, int a, int b, int c) {
    return turn(a, b, p) > 0.0 && turn(b, c, p) > 0.0 && turn(c, a, p) > 0.0;
  };
  while (left.size() > 3) {
    const size_t m = left.size();
    bool clipped = false;
    for (size_t k = 0; k < m && !clipped; ++k) {
      const int a = left[(k + m - 1) % m], b = left[k], c = left[(k + 1) % m];
      if (!(turn(a, b, c) > 0.0)) continue;
      bool empty = true;
      for (int p : left)
        if (p != a && p != b && p != c && inside(p, a, b, c)) empty = false;
      if (!empty) continue;
      triangles.push_back({a, b, c});
      left.erase(left.begin() + static_cast<long>(k));
      clipped = true;
    }
    if (!clipped) {  // only rounding leaves no ear: the rest as a fan
      for (size_t k = 1; k + 1 < left.size(); ++k) triangles.push_back({left[0], left[k], left[k + 1]});
      return triangles;
    }
  }
  triangles.push_back({left[0], left[1], left[2]});
  return triangles;
}

bool is_mesh_file(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  if (name.ends_with(".gz")) name.resize(name.size() - 3);
  for (const char* extension : {".obj", ".ply", ".off", ".stl"})
    if (name.ends_with(extension)) return true;
  return false;
}

std::string mesh_file_stem(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  if (name.ends_with(".gz") || name.ends_with(".GZ")) name.resize(name.size() - 3);
  return std::filesystem::path(name).stem().string();
}

Expected<Mesh> load_mesh(const std::filesystem::path& path) {
  return catch_data_errors([&] { return load_mesh_or_throw(path); });
}

std::string obj_text(const Mesh& mesh) {
  std::string text = "# facewarp mesh\n";
  for (const auto& p : mesh.positions) text += fmt::format("v {:.9g} {:.9g} {:.9g}\n", p.x, p.y, p.z);
  // Corner UVs are written once per distinct value.
  std::map<std::pair<double, double>, size_t> uv_index;
  std::vector<size_t> corner_uv(mesh.corner_uvs.size());
  for (size_t c = 0; c < mesh.corner_uvs.size(); ++c) {
    auto [it, inserted] = uv_index.try_emplace({mesh.corner_uvs[c].x, mesh.corner_uvs[c].y}, uv_index.size() + 1);
    if (inserted) text += fmt::format("vt {:.9g} {:.9g}\n", mesh.corner_uvs[c].x, mesh.corner_uvs[c].y);
    corner_uv[c] = it->second;
  }
  // The file's objects, groups and materials again, each line where its kind's group changes.
  const std::vector<std::array<int, 3>> polygon_group = polygon_groups(mesh);
  std::array<int, 3> written_group{-1, -1, -1};
  const bool grouped = !mesh.face_groups.empty() && mesh.triangle_polygon.size() == mesh.triangles.size();
  for (const auto& face : face_corners(mesh)) {
    if (grouped)
      for (size_t kind = 0; kind < 3; ++kind) {
        const int g = polygon_group[mesh.triangle_polygon[static_cast<size_t>(face[0]) / 3]][kind];
        if (g == written_group[kind]) continue;
        written_group[kind] = g;
        const char* keyword = face_group_keyword(static_cast<FaceGroup::Kind>(kind));
        if (g >= 0)
          text += fmt::format("{} {}\n", keyword, mesh.face_groups[g].name);
        else
          text += fmt::format("{}\n", keyword);  // the faces that follow are in no group of this kind
      }
    text += "f";
    for (int c : face) {
      const int vertex = mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3] + 1;
      text += mesh.has_uvs() ? fmt::format(" {}/{}", vertex, corner_uv[c]) : fmt::format(" {}", vertex);
    }
    text += "\n";
  }
  return text;
}

Expected<bool> save_obj(const std::filesystem::path& path, const Mesh& mesh) {
  return write_file_atomically(path, obj_text(mesh));
}

namespace {

template <class T>
void append_binary(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

}  // namespace

std::string ply_bytes(const PlyContent& content, bool binary) {
  const size_t n = content.positions.size();
  std::string bytes = fmt::format("ply\nformat {} 1.0\n", binary ? "binary_little_endian" : "ascii");
  if (!content.comment.empty()) bytes += "comment " + content.comment + "\n";
  bytes += fmt::format("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n", n);
  const bool colours = content.colours.size() == n && n > 0;
  if (colours) bytes += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, values] : content.values) bytes += fmt::format("property float {}\n", name);
  if (!content.faces.empty())
    bytes += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", content.faces.size());
  bytes += "end_header\n";
  if (binary) {
    for (size_t v = 0; v < n; ++v) {
      for (int k = 0; k < 3; ++k) append_binary<float>(bytes, static_cast<float>(content.positions[v][k]));
      if (colours)
        for (uint8_t c : content.colours[v]) append_binary<uint8_t>(bytes, c);
      for (const auto& [name, values] : content.values) append_binary<float>(bytes, static_cast<float>(values[v]));
    }
    for (const auto& face : content.faces) {
      append_binary<uint8_t>(bytes, static_cast<uint8_t>(face.size()));
      for (int i : face) append_binary<int32_t>(bytes, i);
    }
    return bytes;
  }
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec3& p = content.positions[v];
    bytes += fmt::format("{:.7g} {:.7g} {:.7g}", p.x, p.y, p.z);
    if (colours) bytes += fmt::format(" {} {} {}", content.colours[v][0], content.colours[v][1], content.colours[v][2]);
    for (const auto& [name, values] : content.values) bytes += fmt::format(" {:.6g}", values[v]);
    bytes += "\n";
  }
  for (const auto& face : content.faces) {
    bytes += fmt::format("{}", face.size());
    for (int i : face) bytes += fmt::format(" {}", i);
    bytes += "\n";
  }
  return bytes;
}

}  // namespace facewarp
