#include "app/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/json_locations.h"
#include "app/name_table.h"
#include "geometry/file_io.h"
#include "geometry/take_formats.h"
#include "geometry/trc.h"

namespace facewarp {

using nlohmann::json;

const char* to_string(ProjectionChoice choice) {
  switch (choice) {
    case ProjectionChoice::automatic:
      return "auto";
    case ProjectionChoice::cylindrical:
      return "cylindrical";
    case ProjectionChoice::ellipsoidal:
      return "ellipsoidal";
    case ProjectionChoice::planar:
      return "planar";
  }
  return "?";
}

std::filesystem::path Scene::resolve(const std::string& relative) const {
  std::filesystem::path p(relative);
  if (p.is_absolute() || path.empty()) return p;
  return path.parent_path() / p;
}

int Scene::marker_index(std::string_view name) const {
  for (size_t i = 0; i < markers.size(); ++i)
    if (markers[i].name == name) return static_cast<int>(i);
  return -1;
}

Expected<std::array<double, 2>> example_gate(const json& value) {
  if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
    return Error{"is [e0, e1], two numbers"};
  const std::array<double, 2> gate = {value[0].get<double>(), value[1].get<double>()};
  if (!(gate[0] >= 0.0 && gate[0] <= gate[1] && gate[1] <= 1.0))
    return Error{fmt::format("[{}, {}] must rise within [0, 1]", gate[0], gate[1])};
  return gate;
}

namespace {

const std::set<std::string> known_keys = {"format",       "version",    "units",     "axes",       "mesh",
                                          "markers",      "boundaries", "mirror",    "projection", "topology",
                                          "edge_offsets", "region",     "animation", "deformer",   "camera",
                                          "textures",     "wrinkles",   "motions",   "pieces",     "examples"};

// Reads typed values out of the parsed document, naming file, line and JSON path on failure.
class Reader {
 public:
  Reader(const std::filesystem::path& path, std::string_view text) : path_(path), locations_(text) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& what) const {
    int line = locations_.line(pointer);
    std::string where = line > 0 ? fmt::format("{}:{}", path_.string(), line) : path_.string();
    std::string key = pointer.empty() ? "" : fmt::format(" ({})", pointer.substr(1));
    throw DataError(fmt::format("{}: {}{}", where, what, key));
  }

  static const char* type_name(const json& j) { return j.type_name(); }

  const json& member(const json& object, const std::string& pointer, const char* key, json::value_t type,
                     bool required) const {
    static const json missing;
    auto found = object.find(key);
    if (found == object.end()) {
      if (required) fail(pointer, fmt::format("missing required key '{}'", key));
      return missing;
    }
    expect(*found, pointer + "/" + key, type);
    return *found;
  }

  void expect(const json& j, const std::string& pointer, json::value_t type) const {
    bool ok = j.type() == type || (type == json::value_t::number_float && j.is_number()) ||
              (type == json::value_t::number_integer && j.is_number_integer());
    if (!ok) {
      const char* wanted = type == json::value_t::object           ? "an object"
                           : type == json::value_t::array          ? "an array"
                           : type == json::value_t::string         ? "a string"
                           : type == json::value_t::boolean        ? "true or false"
                           : type == json::value_t::number_integer ? "an integer"
                                                                   : "a number";
      fail(pointer, fmt::format("expected {}, found {}", wanted, type_name(j)));
    }
  }

  template <class Enum>
  Enum choice(const json& j, const std::string& pointer, const std::map<std::string, Enum>& options) const {
    expect(j, pointer, json::value_t::string);
    auto found = options.find(j.get<std::string>());
    if (found == options.end()) {
      std::string names;
      for (const auto& [name, value] : options) names += (names.empty() ? "" : ", ") + name;
      fail(pointer, fmt::format("unknown value '{}' (expected one of {})", j.get<std::string>(), names));
    }
    return found->second;
  }

 private:
  std::filesystem::path path_;
  JsonLocations locations_;
};

// {"up": "z", "forward": "-y"}: signed axes; forward defaults to the usual one for the up axis.
Axes read_axes(const Reader& reader, const json& axes, const std::string& pointer) {
  reader.expect(axes, pointer, json::value_t::object);
  for (const auto& [key, value] : axes.items())
    if (key != "up" && key != "forward")
      reader.fail(pointer + "/" + key, fmt::format("unknown key '{}' (expected \"up\", \"forward\")", key));
  auto axis = [&](const char* key) -> std::optional<glm::ivec3> {
    const json& value = reader.member(axes, pointer, key, json::value_t::string, false);
    if (value.is_null()) return std::nullopt;
    auto parsed = parse_axis(value.get<std::string>());
    if (!parsed)
      reader.fail(pointer + "/" + key,
                  fmt::format("'{}' is not an axis (x, y, z, with an optional sign: -z)", value.get<std::string>()));
    return parsed;
  };
  Axes result;
  auto up = axis("up");
  if (!up) reader.fail(pointer, "axes need \"up\"");
  result.up = *up;
  result.forward = axis("forward").value_or(default_forward(*up));
  if (glm::abs(result.up) == glm::abs(result.forward)) reader.fail(pointer + "/forward", "forward is parallel to up");
  return result;
}

json axes_json(const Axes& axes) {
  return {{"up", to_string(axes.up)}, {"forward", to_string(axes.forward)}};
}

OrbitCamera read_camera(const Reader& reader, const json& camera) {
  OrbitCamera result;
  auto number = [&](const char* key, double& out, double lo, double hi) {
    const json& value = reader.member(camera, "/camera", key, json::value_t::number_float, false);
    if (value.is_null()) return;
    out = value.get<double>();
    if (!std::isfinite(out) || out < lo || out > hi)
      reader.fail(std::string("/camera/") + key, fmt::format("camera {} {} is outside [{}, {}]", key, out, lo, hi));
  };
  const json& target = reader.member(camera, "/camera", "target", json::value_t::array, false);
  if (!target.is_null()) {
    if (target.size() != 3) reader.fail("/camera/target", "camera target needs three numbers");
    for (int k = 0; k < 3; ++k) {
      reader.expect(target[k], fmt::format("/camera/target/{}", k), json::value_t::number_float);
      result.target[k] = target[k].get<double>();
    }
  }
  number("yaw", result.yaw, -360.0, 360.0);
  number("pitch", result.pitch, -89.9, 89.9);
  number("distance", result.distance, 1e-9, 1e12);
  number("fov", result.fov_y, 1.0, 170.0);
  for (const auto& [key, value] : camera.items())
    if (key != "target" && key != "yaw" && key != "pitch" && key != "distance" && key != "fov")
      reader.fail("/camera/" + key, fmt::format("camera: unknown key '{}'", key));
  return result;
}

const std::map<std::string, BoundaryKind> boundary_kinds = {{"mask", BoundaryKind::mask},
                                                            {"mouth", BoundaryKind::mouth},
                                                            {"eye", BoundaryKind::eye},
                                                            {"midline", BoundaryKind::midline}};
const std::map<std::string, ProjectionChoice> projection_choices = {{"auto", ProjectionChoice::automatic},
                                                                    {"cylindrical", ProjectionChoice::cylindrical},
                                                                    {"ellipsoidal", ProjectionChoice::ellipsoidal},
                                                                    {"planar", ProjectionChoice::planar}};
const std::map<std::string, TopologyMode> topology_modes = {{"conforming", TopologyMode::conforming},
                                                            {"constrained", TopologyMode::constrained}};
const std::map<std::string, DeformerKind> deformer_choices = [] {
  std::map<std::string, DeformerKind> choices;
  for (DeformerKind kind : deformer_kinds) choices[to_string(kind)] = kind;
  return choices;
}();

// "deformer": "NAME", or {"type": "NAME", "stretch": α̂, "weights_per_vertex": k, "fade": f} for the shell's
// parameters.
DeformerSpec read_deformer(const Reader& reader, const json& deformer) {
  DeformerSpec spec;
  if (deformer.is_string()) {
    spec.kind = reader.choice(deformer, "/deformer", deformer_choices);
    return spec;
  }
  reader.expect(deformer, "/deformer", json::value_t::object);
  spec.kind = reader.choice(reader.member(deformer, "/deformer", "type", json::value_t::string, true), "/deformer/type",
                            deformer_choices);
  if (const json& stretch = reader.member(deformer, "/deformer", "stretch", json::value_t::number_float, false);
      !stretch.is_null()) {
    spec.stretch = stretch.get<double>();
    if (!std::isfinite(spec.stretch) || spec.stretch < 0.0 || spec.stretch > 1e6)
      reader.fail("/deformer/stretch", fmt::format("deformer stretch {} is outside [0, 1e6]", spec.stretch));
  }
  if (const json& weights =
          reader.member(deformer, "/deformer", "weights_per_vertex", json::value_t::number_integer, false);
      !weights.is_null()) {
    if (weights.get<long long>() < 0 || weights.get<long long>() > 4096)
      reader.fail("/deformer/weights_per_vertex", "weights_per_vertex is 0 (all) to 4096");
    spec.weights_per_vertex = weights.get<int>();
  }
  if (const json& fade = reader.member(deformer, "/deformer", "fade", json::value_t::number_float, false);
      !fade.is_null()) {
    spec.fade = fade.get<double>();
    if (!std::isfinite(spec.fade) || spec.fade < 0.0 || spec.fade > 1.0)
      reader.fail("/deformer/fade", fmt::format("deformer fade {} is outside [0, 1]", spec.fade));
  }
  for (const auto& [key, value] : deformer.items())
    if (key != "type" && key != "stretch" && key != "weights_per_vertex" && key != "fade")
      reader.fail("/deformer/" + key, fmt::format("deformer: unknown key '{}'", key));
  return spec;
}

// Vertex ranges: each entry a vertex index or a [first, last] pair.
std::vector<std::array<int, 2>> read_ranges(const Reader& reader, const json& list, const std::string& pointer,
                                            const char* what) {
  std::vector<std::array<int, 2>> ranges;
  for (size_t i = 0; i < list.size(); ++i) {
    std::string at = fmt::format("{}/{}", pointer, i);
    std::array<long, 2> range{};
    if (list[i].is_number_integer()) {
      range = {list[i].get<long>(), list[i].get<long>()};
    } else if (list[i].is_array() && list[i].size() == 2 && list[i][0].is_number_integer() &&
               list[i][1].is_number_integer()) {
      range = {list[i][0].get<long>(), list[i][1].get<long>()};
    } else {
      reader.fail(at, fmt::format("a {} entry is a vertex index or a [first, last] pair of vertex indices", what));
    }
    if (range[0] < 0 || range[1] < range[0] || range[1] > std::numeric_limits<int>::max())
      reader.fail(at, fmt::format("{} range [{}, {}] is empty or negative", what, range[0], range[1]));
    ranges.push_back({static_cast<int>(range[0]), static_cast<int>(range[1])});
  }
  return ranges;
}

// The "markers" list of `entry` (at `pointer`): names of the scene's markers; `owner` names the entry in
// errors ("boundary 'mouth'").
std::vector<std::string> read_marker_names(const Reader& reader, const json& entry, const std::string& pointer,
                                           const std::map<std::string, size_t>& marker_at, const std::string& owner) {
  const json& names = reader.member(entry, pointer, "markers", json::value_t::array, true);
  std::vector<std::string> out;
  for (size_t k = 0; k < names.size(); ++k) {
    std::string at = fmt::format("{}/markers/{}", pointer, k);
    reader.expect(names[k], at, json::value_t::string);
    std::string name = names[k].get<std::string>();
    if (!marker_at.count(name)) reader.fail(at, fmt::format("{} names unknown marker '{}'", owner, name));
    if (std::find(out.begin(), out.end(), name) != out.end())
      reader.fail(at, fmt::format("{} names marker '{}' more than once", owner, name));
    out.push_back(name);
  }
  return out;
}

// "motions": [{"name": N, "markers": [...]}]; "pieces": [{"name": N, "vertices": ranges, "groups": [...],
// "motion": M}] (vertices, the mesh file's named groups or both) with M
// "NAME" (rigid; "deformer": follows it, far side the head), ["A", "B"] (a blend), or {"type": "rigid" |
// "blend" | "deformer", "motions": [...], "transition": t, "falloff": f}.
void read_pieces(const Reader& reader, const json& document, const std::map<std::string, size_t>& marker_at,
                 Scene& scene) {
  using type = json::value_t;
  std::set<std::string> motion_names;
  const json& motions = reader.member(document, "", "motions", type::array, false);
  for (size_t i = 0; i < motions.size(); ++i) {
    std::string pointer = fmt::format("/motions/{}", i);
    reader.expect(motions[i], pointer, type::object);
    MotionSpec motion;
    motion.name = reader.member(motions[i], pointer, "name", type::string, true).get<std::string>();
    if (motion.name.empty() || motion.name == "deformer")
      reader.fail(pointer + "/name", fmt::format("a motion can not be called '{}'", motion.name));
    if (!motion_names.insert(motion.name).second)
      reader.fail(pointer + "/name", fmt::format("motion '{}' is given twice", motion.name));
    motion.markers = read_marker_names(reader, motions[i], pointer, marker_at, "motion '" + motion.name + "'");
    if (motion.markers.size() < 3)
      reader.fail(pointer + "/markers",
                  fmt::format("motion '{}' needs at least 3 markers for a rigid motion", motion.name));
    for (const auto& [key, value] : motions[i].items())
      if (key != "name" && key != "markers")
        reader.fail(pointer + "/" + key, fmt::format("motion: unknown key '{}'", key));
    scene.motions.push_back(motion);
  }
  motion_names.insert("head");
  const json& pieces = reader.member(document, "", "pieces", type::array, false);
  std::set<std::string> piece_names;
  for (size_t i = 0; i < pieces.size(); ++i) {
    std::string pointer = fmt::format("/pieces/{}", i);
    reader.expect(pieces[i], pointer, type::object);
    PieceSpec piece;
    piece.name = reader.member(pieces[i], pointer, "name", type::string, true).get<std::string>();
    if (piece.name.empty()) reader.fail(pointer + "/name", "piece name is empty");
    if (!piece_names.insert(piece.name).second)
      reader.fail(pointer + "/name", fmt::format("piece '{}' is given twice", piece.name));
    piece.vertices = read_ranges(reader, reader.member(pieces[i], pointer, "vertices", type::array, false),
                                 pointer + "/vertices", "piece");
    const json& groups = reader.member(pieces[i], pointer, "groups", type::array, false);
    for (size_t k = 0; k < groups.size(); ++k) {
      const std::string where = fmt::format("{}/groups/{}", pointer, k);
      reader.expect(groups[k], where, type::string);
      const std::string group = groups[k].get<std::string>();
      if (group.empty()) reader.fail(where, fmt::format("piece '{}': a group name is empty", piece.name));
      if (std::find(piece.groups.begin(), piece.groups.end(), group) != piece.groups.end())
        reader.fail(where, fmt::format("piece '{}' names group '{}' twice", piece.name, group));
      piece.groups.push_back(group);
    }
    if (piece.vertices.empty() && piece.groups.empty())
      reader.fail(pointer, fmt::format("piece '{}' has no vertices: give \"vertices\" (index ranges) or \"groups\" "
                                       "(the mesh file's object, group or material names)",
                                       piece.name));
    const std::string at = pointer + "/motion";
    auto found = pieces[i].find("motion");
    if (found == pieces[i].end()) reader.fail(pointer, fmt::format("piece '{}' needs a \"motion\"", piece.name));
    const json& motion = *found;
    auto names = [&](const json& list, const std::string& where) {
      std::vector<std::string> out;
      if (list.is_string()) {
        out.push_back(list.get<std::string>());
      } else {
        reader.expect(list, where, type::array);
        for (size_t k = 0; k < list.size(); ++k) {
          reader.expect(list[k], fmt::format("{}/{}", where, k), type::string);
          out.push_back(list[k].get<std::string>());
        }
      }
      for (const auto& name : out)
        if (!motion_names.count(name))
          reader.fail(where, fmt::format("piece '{}' names unknown motion '{}' (the scene's \"motions\" and \"head\")",
                                         piece.name, name));
      return out;
    };
    if (motion.is_string() && motion.get<std::string>() == "deformer") {
      piece.kind = PieceMotion::Kind::deformer;
    } else if (motion.is_string() || motion.is_array()) {
      piece.motions = names(motion, at);
      piece.kind = piece.motions.size() == 2 ? PieceMotion::Kind::blend : PieceMotion::Kind::rigid;
    } else {
      reader.expect(motion, at, type::object);
      static const std::map<std::string, PieceMotion::Kind> kinds = {{"rigid", PieceMotion::Kind::rigid},
                                                                     {"blend", PieceMotion::Kind::blend},
                                                                     {"deformer", PieceMotion::Kind::deformer}};
      piece.kind = reader.choice(reader.member(motion, at, "type", type::string, true), at + "/type", kinds);
      if (auto list = motion.find("motions"); list != motion.end()) piece.motions = names(*list, at + "/motions");
      for (auto [key, value] : {std::pair{"transition", &piece.transition}, std::pair{"falloff", &piece.falloff}})
        if (const json& number = reader.member(motion, at, key, type::number_float, false); !number.is_null()) {
          *value = number.get<double>();
          if (!(*value > 0.0 && *value <= 1.0))
            reader.fail(at + "/" + key,
                        fmt::format("piece '{}': {} must be in (0, 1], not {}", piece.name, key, *value));
        }
      for (const auto& [key, value] : motion.items())
        if (key != "type" && key != "motions" && key != "transition" && key != "falloff")
          reader.fail(at + "/" + key, fmt::format("piece motion: unknown key '{}'", key));
    }
    const size_t wanted = piece.kind == PieceMotion::Kind::blend ? 2 : piece.kind == PieceMotion::Kind::rigid ? 1 : 0;
    if (wanted ? piece.motions.size() != wanted : (piece.motions.empty() || piece.motions.size() > 2))
      reader.fail(at, fmt::format("piece '{}': {} needs {} motion names", piece.name,
                                  piece.kind == PieceMotion::Kind::deformer ? "following the deformer" : "its motion",
                                  wanted == 2   ? "two"
                                  : wanted == 1 ? "one"
                                                : "one or two (its far side's)"));
    if (piece.motions.size() == 2 && piece.motions[0] == piece.motions[1])
      reader.fail(at, fmt::format("piece '{}' blends motion '{}' with itself", piece.name, piece.motions[0]));
    for (const auto& [key, value] : pieces[i].items())
      if (key != "name" && key != "vertices" && key != "groups" && key != "motion")
        reader.fail(pointer + "/" + key, fmt::format("piece: unknown key '{}'", key));
    scene.pieces.push_back(piece);
  }
}

// "examples": "FOLDER" or ["FILE" | "FOLDER", ...], or {"meshes": those, "ridge": λ, "gate": [e0, e1],
// "inside_gate": [e0, e1]}.
ExamplesSpec read_examples(const Reader& reader, const json& examples) {
  using type = json::value_t;
  ExamplesSpec spec;
  auto meshes = [&](const json& list, const std::string& at) {
    if (list.is_string()) {
      spec.meshes.push_back(list.get<std::string>());
    } else {
      reader.expect(list, at, type::array);
      for (size_t i = 0; i < list.size(); ++i) {
        reader.expect(list[i], fmt::format("{}/{}", at, i), type::string);
        spec.meshes.push_back(list[i].get<std::string>());
      }
    }
    for (size_t i = 0; i < spec.meshes.size(); ++i)
      if (spec.meshes[i].empty()) reader.fail(fmt::format("{}/{}", at, i), "an example's path is empty");
    if (spec.meshes.empty()) reader.fail(at, "examples: no meshes given");
  };
  if (!examples.is_object()) {
    meshes(examples, "/examples");
    return spec;
  }
  auto found = examples.find("meshes");
  if (found == examples.end()) reader.fail("/examples", "examples: \"meshes\" is missing");
  meshes(*found, "/examples/meshes");
  if (const json& ridge = reader.member(examples, "/examples", "ridge", type::number_float, false); !ridge.is_null()) {
    spec.ridge = ridge.get<double>();
    if (!(*spec.ridge >= 0.0 && *spec.ridge <= 1e6))
      reader.fail("/examples/ridge", fmt::format("examples: ridge {} is outside [0, 1e6]", *spec.ridge));
  }
  for (auto [key, gate] : {std::pair{"gate", &spec.gate}, std::pair{"inside_gate", &spec.inside_gate}})
    if (const json& value = reader.member(examples, "/examples", key, type::array, false); !value.is_null()) {
      auto read = example_gate(value);
      if (!read)
        reader.fail(std::string("/examples/") + key, std::string("examples: ") + key + " " + read.error().message);
      *gate = *read;
    }
  for (const auto& [key, value] : examples.items())
    if (key != "meshes" && key != "ridge" && key != "gate" && key != "inside_gate")
      reader.fail("/examples/" + key, fmt::format("examples: unknown key '{}'", key));
  return spec;
}

const std::map<std::string, RbfOptions::Kernel> kernel_choices = {{"cubic", RbfOptions::Kernel::cubic},
                                                                  {"linear", RbfOptions::Kernel::linear}};

// The "animation" object: the take (exactly one of trc, c3d, csv) and its clean-up and retargeting.
void parse_animation(const Reader& reader, const json& animation, const std::map<std::string, size_t>& marker_at,
                     Scene& scene) {
  using type = json::value_t;
  int takes = 0;
  for (const TakeFormat& format : take_formats())
    if (const json& file = reader.member(animation, "/animation", format.name, type::string, false); !file.is_null()) {
      scene.animation = file.get<std::string>();
      scene.animation_format = format.name;
      if (scene.animation.empty()) reader.fail(fmt::format("/animation/{}", format.name), "the take's path is empty");
      ++takes;
    }

  AnimationSpec& spec = scene.animation_options;
  auto frame_number = [&](const json& object, const std::string& pointer, const char* key) -> std::optional<int> {
    const json& value = reader.member(object, pointer, key, type::number_integer, false);
    if (value.is_null()) return std::nullopt;
    if (value.get<long>() < std::numeric_limits<int>::min() || value.get<long>() > std::numeric_limits<int>::max())
      reader.fail(pointer + "/" + key, "frame number out of range");
    return value.get<int>();
  };
  auto only_keys = [&](const json& object, const std::string& pointer, std::set<std::string> keys) {
    for (const auto& [key, value] : object.items())
      if (!keys.count(key)) {
        std::string expected;
        for (const auto& known : keys) expected += (expected.empty() ? "\"" : ", \"") + known + "\"";
        reader.fail(pointer + "/" + key,
                    fmt::format("{}: unknown key '{}' (expected {})", pointer.substr(1), key, expected));
      }
  };
  std::set<std::string> animation_keys = {"names", "gaps", "stabilise", "retarget", "axes"};
  for (const TakeFormat& format : take_formats()) animation_keys.insert(format.name);
  only_keys(animation, "/animation", animation_keys);
  if (auto found = animation.find("axes"); found != animation.end())
    spec.axes = read_axes(reader, *found, "/animation/axes");
  if (takes != 1)
    reader.fail("/animation", fmt::format("animation names one take, under one of the keys {}", take_format_names()));

  json names = json::object();
  if (auto given = animation.find("names"); given != animation.end() && given->is_string()) {
    // A table of its own, for every take of this marker set.
    spec.names_file = given->get<std::string>();
    if (spec.names_file.empty()) reader.fail("/animation/names", "the name table's path is empty");
    auto table = load_name_table(scene.resolve(spec.names_file));
    if (!table) reader.fail("/animation/names", "name table: " + table.error().message);
    for (const auto& [take_name, scene_name] : *table) names[take_name] = scene_name;
  } else {
    names = reader.member(animation, "/animation", "names", type::object, false);
  }
  std::map<std::string, std::string> taken_by;
  for (const auto& [take_name, value] : names.items()) {
    std::string pointer = "/animation/names/" + take_name;
    reader.expect(value, pointer, type::string);
    std::string scene_name = value.get<std::string>();
    if (!marker_at.count(scene_name))
      reader.fail(pointer, fmt::format("take marker '{}' is mapped to '{}', which is not a scene marker", take_name,
                                       scene_name));
    if (auto [found, inserted] = taken_by.try_emplace(scene_name, take_name); !inserted)
      reader.fail(pointer, fmt::format("take markers '{}' and '{}' are both mapped to scene marker '{}'", found->second,
                                       take_name, scene_name));
    spec.names.push_back({take_name, scene_name});
  }
  if (const json& gaps = reader.member(animation, "/animation", "gaps", type::object, false); !gaps.is_null()) {
    only_keys(gaps, "/animation/gaps", {"max_spline_gap", "rigid_neighbours"});
    if (const json& n = reader.member(gaps, "/animation/gaps", "max_spline_gap", type::number_integer, false);
        !n.is_null()) {
      if (n.get<long>() < 0 || n.get<long>() > 100000)
        reader.fail("/animation/gaps/max_spline_gap", "max_spline_gap must be 0 to 100000 frames");
      spec.max_spline_gap = n.get<int>();
    }
    if (const json& n = reader.member(gaps, "/animation/gaps", "rigid_neighbours", type::number_integer, false);
        !n.is_null()) {
      if (n.get<long>() < 3 || n.get<long>() > 1000)
        reader.fail("/animation/gaps/rigid_neighbours", "rigid_neighbours must be 3 to 1000");
      spec.rigid_neighbours = n.get<int>();
    }
  }
  if (auto found = animation.find("stabilise"); found != animation.end()) {
    const std::string pointer = "/animation/stabilise";
    if (found->is_boolean()) {
      if (found->get<bool>()) spec.stabilise.emplace();
    } else {
      reader.expect(*found, pointer, type::object);
      only_keys(*found, pointer, {"markers", "reference_frame"});
      AnimationSpec::Stabilise& stabilise = spec.stabilise.emplace();
      const json& markers = reader.member(*found, pointer, "markers", type::array, false);
      std::set<std::string> seen;
      for (size_t k = 0; k < markers.size(); ++k) {
        std::string at = fmt::format("{}/markers/{}", pointer, k);
        reader.expect(markers[k], at, type::string);
        if (!seen.insert(markers[k].get<std::string>()).second)
          reader.fail(at, fmt::format("stable marker '{}' is listed twice", markers[k].get<std::string>()));
        stabilise.markers.push_back(markers[k].get<std::string>());
      }
      if (!markers.is_null() && stabilise.markers.size() < 3)
        reader.fail(pointer + "/markers", "head stabilisation needs at least 3 stable markers");
      stabilise.reference_frame = frame_number(*found, pointer, "reference_frame");
    }
  }
  if (auto found = animation.find("retarget"); found != animation.end()) {
    const std::string pointer = "/animation/retarget";
    if (found->is_boolean()) {
      if (found->get<bool>()) spec.retarget = AnimationSpec::Retarget{};
    } else {
      reader.expect(*found, pointer, type::object);
      only_keys(*found, pointer, {"neutral_frame", "kernel", "regularization"});
      spec.retarget = AnimationSpec::Retarget{};
      AnimationSpec::Retarget& retarget = *spec.retarget;
      retarget.neutral_frame = frame_number(*found, pointer, "neutral_frame");
      if (const json& kernel = reader.member(*found, pointer, "kernel", type::string, false); !kernel.is_null())
        retarget.kernel = reader.choice(kernel, pointer + "/kernel", kernel_choices);
      if (const json& value = reader.member(*found, pointer, "regularization", type::number_float, false);
          !value.is_null()) {
        retarget.regularization = value.get<double>();
        if (!std::isfinite(retarget.regularization) || retarget.regularization < 0.0)
          reader.fail(pointer + "/regularization", "regularization must be a number ≥ 0");
      }
    }
  }
}

json animation_json(const Scene& scene) {
  const AnimationSpec& spec = scene.animation_options;
  json animation = {{scene.animation_format, scene.animation}};
  if (!spec.names_file.empty()) {
    animation["names"] = spec.names_file;
  } else if (!spec.names.empty()) {
    json names = json::object();
    for (const auto& [take_name, scene_name] : spec.names) names[take_name] = scene_name;
    animation["names"] = names;
  }
  const AnimationSpec defaults;
  if (spec.max_spline_gap != defaults.max_spline_gap || spec.rigid_neighbours != defaults.rigid_neighbours)
    animation["gaps"] = {{"max_spline_gap", spec.max_spline_gap}, {"rigid_neighbours", spec.rigid_neighbours}};
  if (spec.stabilise) {
    json stabilise = json::object();
    if (!spec.stabilise->markers.empty()) stabilise["markers"] = spec.stabilise->markers;
    if (spec.stabilise->reference_frame) stabilise["reference_frame"] = *spec.stabilise->reference_frame;
    animation["stabilise"] = stabilise;
  }
  if (spec.axes) animation["axes"] = axes_json(*spec.axes);
  if (spec.retarget) {
    json retarget = {{"kernel", spec.retarget->kernel == RbfOptions::Kernel::cubic ? "cubic" : "linear"},
                     {"regularization", spec.retarget->regularization}};
    if (spec.retarget->neutral_frame) retarget["neutral_frame"] = *spec.retarget->neutral_frame;
    animation["retarget"] = retarget;
  }
  return animation;
}

json parse_json(std::string_view text, const std::filesystem::path& path) {
  if (int line = line_nested_deeper(text))
    throw DataError(fmt::format("{}:{}: values nested more than {} levels deep (a scene has a few)", path.string(),
                                line, max_json_depth));
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Turn the byte offset into line and column.
    size_t offset = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    int line = 1, column = 1;
    for (size_t i = 0; i < offset; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    auto colon = what.rfind(": ");
    throw DataError(fmt::format("{}:{}:{}: invalid JSON: {}", path.string(), line, column,
                                colon == std::string::npos ? what : what.substr(colon + 2)));
  } catch (const json::out_of_range& e) {
    // A number too large for a double ("number overflow parsing '1e400'"): name its line.
    std::string what = e.what();
    size_t open = what.find('\''), close = what.rfind('\'');
    int line = 0;
    if (open != std::string::npos && close > open) {
      size_t at = text.find(what.substr(open + 1, close - open - 1));
      if (at != std::string_view::npos) line = 1 + int(std::count(text.begin(), text.begin() + at, '\n'));
    }
    auto bracket = what.find("] ");
    std::string reason = bracket == std::string::npos ? what : what.substr(bracket + 2);
    if (line > 0) throw DataError(fmt::format("{}:{}: invalid JSON: {}", path.string(), line, reason));
    throw DataError(fmt::format("{}: invalid JSON: {}", path.string(), reason));
  }
}

// One key per line, one marker or boundary per line: diffable and easy to edit by hand.
std::string compact_rows(const json& document) {
  static const std::vector<std::string> order = {"format",       "version",   "units",   "axes",     "mesh",
                                                 "projection",   "topology",  "mirror",  "markers",  "boundaries",
                                                 "edge_offsets", "region",    "motions", "pieces",   "deformer",
                                                 "examples",     "animation", "camera",  "textures", "wrinkles"};
  std::vector<std::string> keys;
  for (const auto& key : order)
    if (document.contains(key)) keys.push_back(key);
  for (const auto& [key, value] : document.items())
    if (std::find(order.begin(), order.end(), key) == order.end()) keys.push_back(key);
  std::string text = "{\n";
  for (size_t i = 0; i < keys.size(); ++i) {
    const json& value = document[keys[i]];
    text += "  " + json(keys[i]).dump() + ": ";
    if (value.is_array() && !value.empty() && (value[0].is_object() || value[0].is_array())) {
      text += "[\n";
      for (size_t k = 0; k < value.size(); ++k)
        text += "    " + value[k].dump() + (k + 1 < value.size() ? ",\n" : "\n");
      text += "  ]";
    } else {
      text += value.dump();
    }
    text += i + 1 < keys.size() ? ",\n" : "\n";
  }
  return text + "}\n";
}

Scene parse_or_throw(std::string_view text, const std::filesystem::path& path) {
  json document = parse_json(text, path);
  Reader reader(path, text);
  using type = json::value_t;
  reader.expect(document, "", type::object);
  Scene scene;
  scene.path = path;

  const json& format = reader.member(document, "", "format", type::string, true);
  if (format != "facewarp-scene") reader.fail("/format", "format must be \"facewarp-scene\"");
  const json& version = reader.member(document, "", "version", type::number_integer, true);
  if (version.get<long>() > Scene::format_version)
    reader.fail("/version", fmt::format("scene version {} is newer than this facewarp understands ({})",
                                        version.get<long>(), Scene::format_version));
  if (version.get<long>() < 1) reader.fail("/version", "version must be 1 or more");
  if (const json& units = reader.member(document, "", "units", type::string, false); !units.is_null()) {
    scene.units = units.get<std::string>();
    if (!millimetres_per_unit(scene.units))
      reader.fail("/units", fmt::format("units '{}' must be one of mm, cm, m, in, or a multiple of one (\"0.29 cm\": "
                                        "one mesh unit is 0.29 cm)",
                                        scene.units));
  }
  if (auto found = document.find("axes"); found != document.end()) scene.axes = read_axes(reader, *found, "/axes");
  scene.mesh = reader.member(document, "", "mesh", type::string, true).get<std::string>();
  if (scene.mesh.empty()) reader.fail("/mesh", "the mesh path is empty");

  const json& markers = reader.member(document, "", "markers", type::array, false);
  std::map<std::string, size_t> marker_at;
  for (size_t i = 0; i < markers.size(); ++i) {
    std::string pointer = fmt::format("/markers/{}", i);
    const json& entry = markers[i];
    reader.expect(entry, pointer, type::object);
    MarkerSpec marker;
    marker.name = reader.member(entry, pointer, "name", type::string, true).get<std::string>();
    if (marker.name.empty()) reader.fail(pointer + "/name", "marker name is empty");
    if (marker_at.count(marker.name))
      reader.fail(pointer + "/name",
                  fmt::format("duplicate marker name '{}' (also marker {})", marker.name, marker_at[marker.name]));
    marker_at[marker.name] = i;
    const json& vertex = reader.member(entry, pointer, "vertex", type::number_integer, false);
    const json& position = reader.member(entry, pointer, "position", type::array, false);
    if (vertex.is_null() == position.is_null())
      reader.fail(pointer, fmt::format("marker '{}' needs exactly one of \"vertex\" or \"position\"", marker.name));
    if (!vertex.is_null()) {
      if (vertex.get<long>() < 0 || vertex.get<long>() > std::numeric_limits<int>::max())
        reader.fail(pointer + "/vertex", fmt::format("marker '{}': vertex index {} is negative or too large",
                                                     marker.name, vertex.get<long>()));
      marker.vertex = vertex.get<int>();
    } else {
      if (position.size() != 3) reader.fail(pointer + "/position", "position needs three numbers");
      glm::dvec3 p;
      for (int k = 0; k < 3; ++k) {
        reader.expect(position[k], fmt::format("{}/position/{}", pointer, k), type::number_float);
        p[k] = position[k].get<double>();
        if (!std::isfinite(p[k])) reader.fail(pointer + "/position", "position is not finite");
      }
      marker.position = p;
    }
    for (const auto& [key, value] : entry.items())
      if (key != "name" && key != "vertex" && key != "position")
        reader.fail(pointer + "/" + key, fmt::format("marker '{}': unknown key '{}'", marker.name, key));
    scene.markers.push_back(marker);
  }

  const json& boundaries = reader.member(document, "", "boundaries", type::array, false);
  std::set<std::string> boundary_names;
  for (size_t i = 0; i < boundaries.size(); ++i) {
    std::string pointer = fmt::format("/boundaries/{}", i);
    const json& entry = boundaries[i];
    reader.expect(entry, pointer, type::object);
    BoundarySpec boundary;
    boundary.name = reader.member(entry, pointer, "name", type::string, true).get<std::string>();
    if (!boundary_names.insert(boundary.name).second)
      reader.fail(pointer + "/name", fmt::format("duplicate boundary name '{}'", boundary.name));
    boundary.kind =
        reader.choice(reader.member(entry, pointer, "kind", type::string, true), pointer + "/kind", boundary_kinds);
    boundary.markers = read_marker_names(reader, entry, pointer, marker_at, "boundary '" + boundary.name + "'");
    size_t minimum = boundary.kind == BoundaryKind::midline ? 2 : 3;
    if (boundary.markers.size() < minimum)
      reader.fail(
          pointer + "/markers",
          fmt::format("boundary '{}' has {} markers; a {} needs at least {}", boundary.name, boundary.markers.size(),
                      boundary.kind == BoundaryKind::midline ? "midline" : "loop", minimum));
    for (const auto& [key, value] : entry.items())
      if (key != "name" && key != "kind" && key != "markers")
        reader.fail(pointer + "/" + key, fmt::format("boundary '{}': unknown key '{}'", boundary.name, key));
    scene.boundaries.push_back(boundary);
  }

  if (const json& mirror = reader.member(document, "", "mirror", type::object, false); !mirror.is_null()) {
    if (const json& enabled = reader.member(mirror, "/mirror", "enabled", type::boolean, false); !enabled.is_null())
      scene.mirror = enabled.get<bool>();
    const json& pairs = reader.member(mirror, "/mirror", "pairs", type::array, false);
    std::set<std::string> paired;
    for (size_t i = 0; i < pairs.size(); ++i) {
      std::string pointer = fmt::format("/mirror/pairs/{}", i);
      reader.expect(pairs[i], pointer, type::array);
      if (pairs[i].size() != 2) reader.fail(pointer, "a mirror pair has two marker names");
      std::array<std::string, 2> pair;
      for (int k = 0; k < 2; ++k) {
        reader.expect(pairs[i][k], fmt::format("{}/{}", pointer, k), type::string);
        pair[k] = pairs[i][k].get<std::string>();
        if (!marker_at.count(pair[k]))
          reader.fail(pointer, fmt::format("mirror pair names unknown marker '{}'", pair[k]));
        if (!paired.insert(pair[k]).second)
          reader.fail(pointer, fmt::format("marker '{}' is in more than one mirror pair", pair[k]));
      }
      if (pair[0] == pair[1]) reader.fail(pointer, fmt::format("marker '{}' is paired with itself", pair[0]));
      scene.mirror_pairs.push_back(pair);
    }
  }
  if (const json& projection = reader.member(document, "", "projection", type::object, false); !projection.is_null()) {
    if (const json& t = reader.member(projection, "/projection", "type", type::string, false); !t.is_null())
      scene.projection = reader.choice(t, "/projection/type", projection_choices);
  }
  if (const json& topology = reader.member(document, "", "topology", type::object, false); !topology.is_null()) {
    if (const json& mode = reader.member(topology, "/topology", "mode", type::string, false); !mode.is_null())
      scene.topology_mode = reader.choice(mode, "/topology/mode", topology_modes);
  }

  const json& offsets = reader.member(document, "", "edge_offsets", type::array, false);
  for (size_t i = 0; i < offsets.size(); ++i) {
    std::string pointer = fmt::format("/edge_offsets/{}", i);
    const json& entry = offsets[i];
    reader.expect(entry, pointer, type::object);
    EdgeOffsetSpec offset;
    offset.from = reader.member(entry, pointer, "from", type::string, true).get<std::string>();
    offset.to = reader.member(entry, pointer, "to", type::string, true).get<std::string>();
    for (const auto& name : {offset.from, offset.to})
      if (!marker_at.count(name)) reader.fail(pointer, fmt::format("edge offset names unknown marker '{}'", name));
    if (const json& along = reader.member(entry, pointer, "along", type::number_float, false); !along.is_null())
      offset.along = along.get<double>();
    if (const json& across = reader.member(entry, pointer, "across", type::number_float, false); !across.is_null())
      offset.across = across.get<double>();
    if (auto wrong = edge_offset_error(offset.along, offset.across)) reader.fail(pointer, *wrong);
    for (const auto& [key, value] : entry.items())
      if (key != "from" && key != "to" && key != "along" && key != "across")
        reader.fail(pointer + "/" + key, fmt::format("edge offset: unknown key '{}'", key));
    scene.edge_offsets.push_back(offset);
  }

  scene.region = read_ranges(reader, reader.member(document, "", "region", type::array, false), "/region", "region");
  read_pieces(reader, document, marker_at, scene);

  if (const json& animation = reader.member(document, "", "animation", type::object, false); !animation.is_null())
    parse_animation(reader, animation, marker_at, scene);
  if (auto deformer = document.find("deformer"); deformer != document.end())
    scene.deformer = read_deformer(reader, *deformer);
  if (auto examples = document.find("examples"); examples != document.end())
    scene.examples = read_examples(reader, *examples);
  scene.deformer.examples = !scene.examples.meshes.empty();
  if (const json& camera = reader.member(document, "", "camera", type::object, false); !camera.is_null())
    scene.camera = read_camera(reader, camera);
  if (const json& textures = reader.member(document, "", "textures", type::object, false); !textures.is_null()) {
    for (const auto& [key, value] : textures.items()) {
      if (key != "diffuse" && key != "normal")
        reader.fail("/textures/" + key, fmt::format("textures: unknown key '{}' (expected diffuse, normal)", key));
      reader.expect(value, "/textures/" + key, type::string);
      (key == "diffuse" ? scene.diffuse_texture : scene.normal_texture) = value.get<std::string>();
    }
  }

  if (const json& wrinkles = reader.member(document, "", "wrinkles", type::string, false); !wrinkles.is_null())
    scene.wrinkle_model = wrinkles.get<std::string>();

  json extra = json::object();
  for (const auto& [key, value] : document.items())
    if (!known_keys.count(key)) extra[key] = value;
  scene.extra_json = extra.dump();
  return scene;
}

}  // namespace

Expected<Scene> parse_scene(std::string_view text, const std::filesystem::path& path) {
  return catch_data_errors([&] { return parse_or_throw(text, path); });
}

Expected<Scene> load_scene(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_scene(*text, path);
}

std::vector<std::string> scene_warnings(std::string_view text, const std::filesystem::path& path) {
  std::vector<std::string> warnings;
  json document;
  if (line_nested_deeper(text)) return warnings;
  try {
    document = json::parse(text);
  } catch (const json::exception&) {
    return warnings;
  }
  if (!document.is_object()) return warnings;
  JsonLocations locations(text);
  for (const auto& [key, value] : document.items())
    if (!known_keys.count(key))
      warnings.push_back(fmt::format("{}:{}: unknown key '{}' is kept but not used by this version", path.string(),
                                     locations.line("/" + key), key));
  // Keys inside the scene's own objects that this version does not read: not kept on save (entries of
  // markers, boundaries and edge offsets refuse unknown keys outright).
  static const std::map<std::string, std::set<std::string>> known_inside = {
      {"mirror", {"enabled", "pairs"}},
      {"projection", {"type"}},
      {"topology", {"mode"}},
  };
  auto unknown_inside = [&](const json& object, const std::string& pointer, const std::set<std::string>& known) {
    if (!object.is_object()) return;
    for (const auto& item : object.items())
      if (!known.count(item.key()))
        warnings.push_back(
            fmt::format("{}:{}: unknown key '{}' in {} is not used, and not kept when the scene is saved",
                        path.string(), locations.line(pointer + "/" + item.key()), item.key(), pointer.substr(1)));
  };
  for (const auto& [key, known] : known_inside)
    if (document.contains(key)) unknown_inside(document[key], "/" + key, known);
  for (const auto& [pointer, line] : locations.duplicate_keys())
    warnings.push_back(fmt::format("{}:{}: key '{}' is given twice; the last one is used", path.string(), line,
                                   pointer.substr(pointer.rfind('/') + 1)));
  return warnings;
}

Expected<bool> save_scene(const Scene& scene, const std::filesystem::path& path) {
  return write_file_atomically(path, scene_json(scene));
}

std::optional<std::string> edge_offset_error(double along, double across) {
  if (!std::isfinite(along) || !std::isfinite(across)) return std::string("offset is not finite");
  if (std::abs(along) > max_edge_offset || std::abs(across) > max_edge_offset)
    return fmt::format("offset along {:.6g}, across {:.6g} is beyond ±{} of the edge's length (the surface folds)",
                       along, across, max_edge_offset);
  return std::nullopt;
}

std::string scene_json(const Scene& scene) {
  json document = json::parse(scene.extra_json);
  document["format"] = "facewarp-scene";
  document["version"] = Scene::format_version;
  document["units"] = scene.units;
  if (scene.axes != Axes{}) document["axes"] = axes_json(scene.axes);
  document["mesh"] = scene.mesh;
  json markers = json::array();
  for (const auto& marker : scene.markers) {
    json entry = {{"name", marker.name}};
    if (marker.position)
      entry["position"] = {marker.position->x, marker.position->y, marker.position->z};
    else
      entry["vertex"] = marker.vertex;
    markers.push_back(entry);
  }
  document["markers"] = markers;
  json boundaries = json::array();
  for (const auto& boundary : scene.boundaries)
    boundaries.push_back({{"name", boundary.name}, {"kind", to_string(boundary.kind)}, {"markers", boundary.markers}});
  document["boundaries"] = boundaries;
  json pairs = json::array();
  for (const auto& pair : scene.mirror_pairs) pairs.push_back({pair[0], pair[1]});
  document["mirror"] = {{"enabled", scene.mirror}, {"pairs", pairs}};
  document["projection"] = {{"type", to_string(scene.projection)}};
  document["topology"] = {{"mode", to_string(scene.topology_mode)}};
  DeformerSpec plain_deformer{scene.deformer.kind};
  plain_deformer.examples = scene.deformer.examples;
  if (scene.deformer == plain_deformer)
    document["deformer"] = to_string(scene.deformer.kind);
  else
    document["deformer"] = {{"type", to_string(scene.deformer.kind)},
                            {"stretch", scene.deformer.stretch},
                            {"weights_per_vertex", scene.deformer.weights_per_vertex},
                            {"fade", scene.deformer.fade}};
  if (scene.camera) {
    const OrbitCamera& c = *scene.camera;
    document["camera"] = {{"target", {c.target.x, c.target.y, c.target.z}},
                          {"yaw", c.yaw},
                          {"pitch", c.pitch},
                          {"distance", c.distance},
                          {"fov", c.fov_y}};
  }
  if (!scene.diffuse_texture.empty()) document["textures"]["diffuse"] = scene.diffuse_texture;
  if (!scene.normal_texture.empty()) document["textures"]["normal"] = scene.normal_texture;
  if (!scene.wrinkle_model.empty()) document["wrinkles"] = scene.wrinkle_model;
  if (!scene.animation.empty()) document["animation"] = animation_json(scene);
  if (!scene.region.empty()) {
    json ranges = json::array();
    for (const auto& range : scene.region) ranges.push_back({range[0], range[1]});
    document["region"] = ranges;
  }
  if (!scene.motions.empty()) {
    json motions = json::array();
    for (const auto& motion : scene.motions) motions.push_back({{"name", motion.name}, {"markers", motion.markers}});
    document["motions"] = motions;
  }
  if (!scene.pieces.empty()) {
    json pieces = json::array();
    for (const auto& piece : scene.pieces) {
      json ranges = json::array();
      for (const auto& range : piece.vertices) ranges.push_back({range[0], range[1]});
      json motion;
      const PieceSpec plain;
      const bool defaults = piece.transition == plain.transition && piece.falloff == plain.falloff;
      if (defaults && piece.kind == PieceMotion::Kind::deformer && piece.motions == std::vector<std::string>{"head"})
        motion = "deformer";
      else if (defaults && piece.kind == PieceMotion::Kind::rigid)
        motion = piece.motions[0];
      else if (defaults && piece.kind == PieceMotion::Kind::blend)
        motion = piece.motions;
      else
        motion = {{"type", piece.kind == PieceMotion::Kind::rigid   ? "rigid"
                           : piece.kind == PieceMotion::Kind::blend ? "blend"
                                                                    : "deformer"},
                  {"motions", piece.motions},
                  {"transition", piece.transition},
                  {"falloff", piece.falloff}};
      json entry = {{"name", piece.name}};
      if (!ranges.empty()) entry["vertices"] = ranges;
      if (!piece.groups.empty()) entry["groups"] = piece.groups;
      entry["motion"] = motion;
      pieces.push_back(entry);
    }
    document["pieces"] = pieces;
  }
  if (!scene.examples.meshes.empty()) {
    const ExamplesSpec& examples = scene.examples;
    json meshes = examples.meshes.size() == 1 ? json(examples.meshes[0]) : json(examples.meshes);
    if (!examples.ridge && !examples.gate && !examples.inside_gate) {
      document["examples"] = meshes;
    } else {
      document["examples"] = {{"meshes", meshes}};
      if (examples.ridge) document["examples"]["ridge"] = *examples.ridge;
      if (examples.gate) document["examples"]["gate"] = {(*examples.gate)[0], (*examples.gate)[1]};
      if (examples.inside_gate)
        document["examples"]["inside_gate"] = {(*examples.inside_gate)[0], (*examples.inside_gate)[1]};
    }
  }
  if (!scene.edge_offsets.empty()) {
    json offsets = json::array();
    for (const auto& offset : scene.edge_offsets)
      offsets.push_back({{"from", offset.from}, {"to", offset.to}, {"along", offset.along}, {"across", offset.across}});
    document["edge_offsets"] = offsets;
  }
  return compact_rows(document);
}

}  // namespace facewarp
