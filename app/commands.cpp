#include "app/commands.h"

#include <span>

#include "app/command_arguments.h"
#include "app/name_table.h"
#include "geometry/take_formats.h"
#include "geometry/trc.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace facewarp {
namespace {

using json = nlohmann::json;

using Arguments = CommandArguments;

template <class Enum>
Enum parse_choice(const Arguments& a, const char* key, std::span<const Enum> values) {
  std::string text = a.text(key);
  std::string names;
  for (Enum value : values) {
    if (text == to_string(value)) return value;
    names += (names.empty() ? "" : ", ") + std::string(to_string(value));
  }
  a.fail(fmt::format("unknown {} '{}' (expected one of {})", key, text, names));
}

template <class Enum>
Enum parse_choice(const Arguments& a, const char* key, std::initializer_list<Enum> values) {
  return parse_choice(a, key, std::span<const Enum>(values.begin(), values.size()));
}

int find_marker(const Scene& scene, const Arguments& a, const std::string& name) {
  int index = scene.marker_index(name);
  if (index < 0) a.fail(fmt::format("no marker named '{}'", name));
  return index;
}

BoundarySpec& find_boundary(Scene& scene, const Arguments& a, const std::string& name) {
  for (auto& boundary : scene.boundaries)
    if (boundary.name == name) return boundary;
  a.fail(fmt::format("no boundary named '{}'", name));
}

void check_new_marker_name(const Scene& scene, const Arguments& a, const std::string& name) {
  if (scene.marker_index(name) >= 0) a.fail(fmt::format("a marker named '{}' already exists", name));
}

void check_boundary_markers(const Scene& scene, const Arguments& a, const std::vector<std::string>& markers) {
  for (size_t k = 0; k < markers.size(); ++k) {
    find_marker(scene, a, markers[k]);
    if (std::find(markers.begin(), markers.begin() + static_cast<long>(k), markers[k]) !=
        markers.begin() + static_cast<long>(k))
      a.fail(fmt::format("marker '{}' is given more than once", markers[k]));
  }
}

// A marker's place: {"vertex": i} or {"position": [x, y, z]}.
void read_place(const Arguments& a, MarkerSpec& marker) {
  if (a.has("vertex") == a.has("position")) a.fail("give exactly one of \"vertex\" and \"position\"");
  if (a.has("vertex")) {
    marker.vertex = a.integer("vertex");
    if (marker.vertex < 0) a.fail("\"vertex\" must not be negative");
    marker.position.reset();
  } else {
    marker.position = a.point("position");
    marker.vertex = -1;
  }
}

void rename_everywhere(Scene& scene, const std::string& from, const std::string& to) {
  scene.markers[scene.marker_index(from)].name = to;
  for (auto& boundary : scene.boundaries)
    for (auto& name : boundary.markers)
      if (name == from) name = to;
  for (auto& pair : scene.mirror_pairs)
    for (auto& name : pair)
      if (name == from) name = to;
  for (auto& offset : scene.edge_offsets) {
    if (offset.from == from) offset.from = to;
    if (offset.to == from) offset.to = to;
  }
  for (auto& motion : scene.motions)
    for (auto& name : motion.markers)
      if (name == from) name = to;
  for (auto& pair : scene.animation_options.names)
    if (pair[1] == from) {
      pair[1] = to;
      scene.animation_options.names_file.clear();  // the table now differs from its file: it is inline
    }
}

// The motions and the take's name table keep only the markers the scene has; a motion left with fewer
// than a rigid motion needs is an error that names it (change or remove the motion first).
void keep_known_markers(Scene& scene, const Arguments& a) {
  if (std::erase_if(scene.animation_options.names, [&](const auto& pair) { return scene.marker_index(pair[1]) < 0; }))
    scene.animation_options.names_file.clear();
  for (auto& motion : scene.motions) {
    const size_t had = motion.markers.size();
    std::erase_if(motion.markers, [&](const std::string& name) { return scene.marker_index(name) < 0; });
    if (motion.markers.size() < had && motion.markers.size() < 3)
      a.fail(
          fmt::format("motion '{}' would keep {} of its {} markers and a rigid motion needs 3: change it "
                      "(set_motion) or remove it (remove_motion) first",
                      motion.name, motion.markers.size(), had));
  }
}

void remove_everywhere(Scene& scene, const std::string& name, const Arguments& a) {
  scene.markers.erase(scene.markers.begin() + scene.marker_index(name));
  for (auto& boundary : scene.boundaries) std::erase(boundary.markers, name);
  std::erase_if(scene.mirror_pairs, [&](const auto& pair) { return pair[0] == name || pair[1] == name; });
  std::erase_if(scene.edge_offsets, [&](const auto& offset) { return offset.from == name || offset.to == name; });
  keep_known_markers(scene, a);
}

// The region as a sorted vertex list (empty: every vertex), and back to the scene's ranges.
std::vector<int> region_vertex_list(const Scene& scene) {
  std::vector<int> vertices;
  for (const auto& range : scene.region)
    for (int v = range[0]; v <= range[1]; ++v) vertices.push_back(v);
  return vertices;
}

// The scene with its "motions" and "pieces" replaced by these JSON values (null keeps the scene's),
// checked as a scene file checks them; the message names the command.
void replace_pieces(Scene& scene, const Arguments& a, const nlohmann::json* motions, const nlohmann::json* pieces) {
  nlohmann::json document = nlohmann::json::parse(scene_json(scene));
  if (motions) document["motions"] = *motions;
  if (pieces) document["pieces"] = *pieces;
  auto parsed = parse_scene(document.dump(), a.command());
  if (!parsed) a.fail(parsed.error().message);
  scene.motions = parsed->motions;
  scene.pieces = parsed->pieces;
}

nlohmann::json pieces_json(const Scene& scene, const char* key) {
  nlohmann::json document = nlohmann::json::parse(scene_json(scene));
  return document.contains(key) ? document[key] : nlohmann::json::array();
}

void set_region_vertices(Scene& scene, std::vector<int> vertices, const Arguments& a) {
  for (int v : vertices)
    if (v < 0) a.fail(fmt::format("vertex {} is negative", v));
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  scene.region.clear();
  for (int v : vertices) {
    if (!scene.region.empty() && scene.region.back()[1] + 1 == v)
      scene.region.back()[1] = v;
    else
      scene.region.push_back({v, v});
  }
}

using Apply = void (*)(Scene&, const Arguments&);

struct Definition {
  CommandInfo info;
  Apply apply;
};

const std::vector<Definition>& definitions() {
  static const std::vector<Definition> list = {
      {{"add_marker",
        R"({"name": string, "vertex": int or "position": [x, y, z], "mirror": {"name": string, "point": [x, y, z], "normal": [x, y, z]}?})",
        "adds a marker on a vertex or at a point (snapped to the surface); with \"mirror\", also its partner "
        "reflected across the plane through point with that normal, and pairs them"},
       [](Scene& scene, const Arguments& a) {
         MarkerSpec marker;
         marker.name = a.text("name");
         check_new_marker_name(scene, a, marker.name);
         read_place(a, marker);
         scene.markers.push_back(marker);
         if (!a.has("mirror")) return;
         Arguments mirror = a.nested("mirror");
         if (!marker.position) a.fail("\"mirror\" needs a \"position\"");
         MarkerSpec partner;
         partner.name = mirror.text("name");
         check_new_marker_name(scene, a, partner.name);
         glm::dvec3 point = mirror.point("point"), normal = mirror.point("normal");
         if (glm::length(normal) == 0.0) a.fail("the mirror plane's normal is zero");
         normal = glm::normalize(normal);
         partner.position = *marker.position - 2.0 * glm::dot(*marker.position - point, normal) * normal;
         scene.markers.push_back(partner);
         scene.mirror_pairs.push_back({marker.name, partner.name});
       }},
      {{"add_markers",
        R"({"markers": [{"name": string, "vertex": int or "position": [x, y, z], "take": string?}, ...]})",
        "adds several markers at once (one undo step); \"take\" names the take marker that drives one, in the "
        "take's name table"},
       [](Scene& scene, const Arguments& a) {
         const auto& given = a.raw("markers");
         if (!given.is_array() || given.empty()) a.fail("\"markers\" must be a non-empty array");
         for (const auto& value : given) {
           if (!value.is_object()) a.fail("\"markers\" must be an array of objects");
           auto item = CommandArguments::parse(Command{a.command(), value.dump()});
           if (!item) a.fail(item.error().message);
           item->check_keys(R"({"name": s, "vertex": i, "position": p, "take": s})");
           MarkerSpec marker;
           marker.name = item->text("name");
           check_new_marker_name(scene, a, marker.name);
           read_place(*item, marker);
           scene.markers.push_back(marker);
           if (item->has("take") && item->text("take") != marker.name) {
             std::erase_if(scene.animation_options.names,
                           [&](const auto& entry) { return entry[0] == item->text("take"); });
             scene.animation_options.names.push_back({item->text("take"), marker.name});
             scene.animation_options.names_file.clear();
           }
         }
       }},
      {{"move_marker", R"({"name": string, "vertex": int or "position": [x, y, z]})",
        "moves a marker to a vertex or to a point (snapped to the surface)"},
       [](Scene& scene, const Arguments& a) { read_place(a, scene.markers[find_marker(scene, a, a.text("name"))]); }},
      {{"rename_marker", R"({"name": string, "to": string})",
        "renames a marker, in the boundaries, pairs, edge offsets, motions and the take's name table too"},
       [](Scene& scene, const Arguments& a) {
         std::string from = a.text("name"), to = a.text("to");
         find_marker(scene, a, from);
         if (from != to) check_new_marker_name(scene, a, to);
         rename_everywhere(scene, from, to);
       }},
      {{"delete_marker", R"({"name": string})",
        "deletes a marker and removes it from boundaries, pairs, edge offsets, motions and the take's name table"},
       [](Scene& scene, const Arguments& a) {
         std::string name = a.text("name");
         find_marker(scene, a, name);
         remove_everywhere(scene, name, a);
       }},
      {{"pair_markers", R"({"left": string, "right": string})", "makes two markers mirror partners"},
       [](Scene& scene, const Arguments& a) {
         std::string left = a.text("left"), right = a.text("right");
         find_marker(scene, a, left);
         find_marker(scene, a, right);
         if (left == right) a.fail("a marker cannot be its own partner");
         std::erase_if(scene.mirror_pairs, [&](const auto& pair) {
           return pair[0] == left || pair[1] == left || pair[0] == right || pair[1] == right;
         });
         scene.mirror_pairs.push_back({left, right});
       }},
      {{"unpair_marker", R"({"name": string})", "removes the explicit pair a marker is in"},
       [](Scene& scene, const Arguments& a) {
         std::string name = a.text("name");
         find_marker(scene, a, name);
         if (!std::erase_if(scene.mirror_pairs, [&](const auto& pair) { return pair[0] == name || pair[1] == name; }))
           a.fail(fmt::format("marker '{}' is in no explicit pair", name));
       }},
      {{"add_boundary",
        R"({"name": string, "kind": "mask" or "mouth" or "eye" or "midline", "markers": [string, ...]})",
        "adds a boundary polyline (loops close implicitly)"},
       [](Scene& scene, const Arguments& a) {
         BoundarySpec boundary;
         boundary.name = a.text("name");
         for (const auto& existing : scene.boundaries)
           if (existing.name == boundary.name)
             a.fail(fmt::format("a boundary named '{}' already exists", boundary.name));
         boundary.kind = parse_choice(
             a, "kind", {BoundaryKind::mask, BoundaryKind::mouth, BoundaryKind::eye, BoundaryKind::midline});
         boundary.markers = a.has("markers") ? a.names("markers") : std::vector<std::string>{};
         check_boundary_markers(scene, a, boundary.markers);
         scene.boundaries.push_back(boundary);
       }},
      {{"delete_boundary", R"({"name": string})", "deletes a boundary"},
       [](Scene& scene, const Arguments& a) {
         BoundarySpec& boundary = find_boundary(scene, a, a.text("name"));
         scene.boundaries.erase(scene.boundaries.begin() + (&boundary - scene.boundaries.data()));
       }},
      {{"set_boundary", R"({"name": string, "kind": string?, "markers": [string, ...]?})",
        "changes a boundary's kind or its whole marker list"},
       [](Scene& scene, const Arguments& a) {
         BoundarySpec& boundary = find_boundary(scene, a, a.text("name"));
         if (a.has("kind"))
           boundary.kind = parse_choice(
               a, "kind", {BoundaryKind::mask, BoundaryKind::mouth, BoundaryKind::eye, BoundaryKind::midline});
         if (a.has("markers")) {
           std::vector<std::string> markers = a.names("markers");
           check_boundary_markers(scene, a, markers);
           boundary.markers = markers;
         }
       }},
      {{"insert_boundary_marker", R"({"boundary": string, "marker": string, "index": int?})",
        "inserts a marker into a boundary before position index (default: at the end)"},
       [](Scene& scene, const Arguments& a) {
         std::string marker = a.text("marker");
         find_marker(scene, a, marker);
         BoundarySpec& boundary = find_boundary(scene, a, a.text("boundary"));
         int index = a.has("index") ? a.integer("index") : static_cast<int>(boundary.markers.size());
         if (index < 0 || index > static_cast<int>(boundary.markers.size()))
           a.fail(fmt::format("index {} is outside 0..{}", index, boundary.markers.size()));
         if (std::find(boundary.markers.begin(), boundary.markers.end(), marker) != boundary.markers.end())
           a.fail(fmt::format("marker '{}' is already in boundary '{}'", marker, boundary.name));
         boundary.markers.insert(boundary.markers.begin() + index, marker);
       }},
      {{"remove_boundary_marker", R"({"boundary": string, "marker": string})", "removes a marker from a boundary"},
       [](Scene& scene, const Arguments& a) {
         BoundarySpec& boundary = find_boundary(scene, a, a.text("boundary"));
         std::string marker = a.text("marker");
         if (!std::erase(boundary.markers, marker))
           a.fail(fmt::format("marker '{}' is not in boundary '{}'", marker, boundary.name));
       }},
      {{"reverse_boundary", R"({"name": string})", "reverses the order of a boundary's markers"},
       [](Scene& scene, const Arguments& a) {
         BoundarySpec& boundary = find_boundary(scene, a, a.text("name"));
         std::reverse(boundary.markers.begin(), boundary.markers.end());
       }},
      {{"set_projection", R"({"type": "auto" or "cylindrical" or "ellipsoidal" or "planar"})",
        "chooses the projection"},
       [](Scene& scene, const Arguments& a) {
         scene.projection = parse_choice(a, "type",
                                         {ProjectionChoice::automatic, ProjectionChoice::cylindrical,
                                          ProjectionChoice::ellipsoidal, ProjectionChoice::planar});
       }},
      {{"set_topology_mode", R"({"mode": "conforming" or "constrained"})", "chooses the triangulation"},
       [](Scene& scene, const Arguments& a) {
         scene.topology_mode = parse_choice(a, "mode", {TopologyMode::conforming, TopologyMode::constrained});
       }},
      {{"mirror", R"({"enabled": bool})", "turns mirrored triangulation on or off"},
       [](Scene& scene, const Arguments& a) { scene.mirror = a.flag("enabled"); }},
      {{"set_edge_offset", R"({"from": string, "to": string, "along": number, "across": number})",
        "offsets the edge curve from marker `from` to `to` at the `from` end (units of the edge length)"},
       [](Scene& scene, const Arguments& a) {
         EdgeOffsetSpec offset{a.text("from"), a.text("to"), a.number("along"), a.number("across")};
         if (auto wrong = edge_offset_error(offset.along, offset.across)) a.fail(*wrong);
         find_marker(scene, a, offset.from);
         find_marker(scene, a, offset.to);
         std::erase_if(scene.edge_offsets, [&](const auto& o) { return o.from == offset.from && o.to == offset.to; });
         if (offset.along != 0.0 || offset.across != 0.0) scene.edge_offsets.push_back(offset);
       }},
      {{"reset_edge_offsets", R"({"from": string?, "to": string?})",
        "removes the offsets of one edge end, or all of them"},
       [](Scene& scene, const Arguments& a) {
         if (!a.has("from")) {
           scene.edge_offsets.clear();
           return;
         }
         std::string from = a.text("from"), to = a.text("to");
         std::erase_if(scene.edge_offsets, [&](const auto& o) { return o.from == from && o.to == to; });
       }},
      {{"set_units", R"({"units": "mm" or "cm" or "m" or "in" or "F U", "scale": number?})",
        "declares the mesh's length unit (the take is converted to it); with \"scale\", one mesh unit is that "
        "many of them (a head modelled at no standard scale: {\"units\": \"cm\", \"scale\": 0.29})"},
       [](Scene& scene, const Arguments& a) {
         std::string units = a.text("units");
         if (!millimetres_per_unit(units))
           a.fail(fmt::format("unknown units '{}' (expected one of mm, cm, m, in, or a multiple of one: \"0.29 cm\")",
                              units));
         if (a.has("scale")) {
           const double scale = a.number("scale");
           if (units != "mm" && units != "cm" && units != "m" && units != "in")
             a.fail(fmt::format("\"scale\" multiplies one of mm, cm, m, in, not '{}'", units));
           if (!std::isfinite(scale) || !(scale > 0.0)) a.fail(fmt::format("scale {} is not a positive number", scale));
           units = scaled_unit(scale, units);
         }
         scene.units = units;
       }},
      {{"set_mesh", R"({"path": path, "region": [int, ...]?})",
        "uses another mesh file (relative to the scene file), e.g. one with its openings cut, with \"region\" the "
        "vertices to bind on it"},
       [](Scene& scene, const Arguments& a) {
         scene.mesh = a.text("path");
         if (a.has("region")) set_region_vertices(scene, a.integers("region"), a);
       }},
      {{"place_markers",
        R"({"markers": [{"name": string, "position": [x, y, z]}, ...], "boundaries": [{"name", "kind", "markers"}, ...]?, "pairs": [[left, right], ...]?, "region": [int, ...]?})",
        "replaces every marker (and the boundaries, pairs and edge offsets that named them; the motions keep the "
        "markers that remain) at once, e.g. a template placed from landmarks, and with \"region\" the vertices to "
        "bind"},
       [](Scene& scene, const Arguments& a) {
         const auto& given = a.raw("markers");
         if (!given.is_array()) a.fail("\"markers\" must be an array");
         std::vector<MarkerSpec> markers;
         for (size_t k = 0; k < given.size(); ++k) {
           if (!given[k].is_object()) a.fail("\"markers\" must be an array of objects");
           Command entry{a.command(), given[k].dump()};
           auto item = CommandArguments::parse(entry);
           if (!item) a.fail(item.error().message);
           MarkerSpec marker;
           marker.name = item->text("name");
           read_place(*item, marker);
           for (const auto& other : markers)
             if (other.name == marker.name) a.fail(fmt::format("marker '{}' is given twice", marker.name));
           markers.push_back(marker);
         }
         scene.markers = markers;
         keep_known_markers(scene, a);
         scene.edge_offsets.clear();
         scene.mirror_pairs.clear();
         scene.boundaries.clear();
         if (a.has("boundaries")) {
           const auto& boundaries = a.raw("boundaries");
           if (!boundaries.is_array()) a.fail("\"boundaries\" must be an array");
           for (const auto& value : boundaries) {
             auto item = CommandArguments::parse(Command{a.command(), value.dump()});
             if (!item) a.fail(item.error().message);
             BoundarySpec boundary;
             boundary.name = item->text("name");
             boundary.kind = parse_choice(
                 *item, "kind", {BoundaryKind::mask, BoundaryKind::mouth, BoundaryKind::eye, BoundaryKind::midline});
             boundary.markers = item->names("markers");
             check_boundary_markers(scene, *item, boundary.markers);
             scene.boundaries.push_back(boundary);
           }
         }
         if (a.has("pairs")) {
           const auto& pairs = a.raw("pairs");
           if (!pairs.is_array()) a.fail("\"pairs\" must be an array of [left, right]");
           for (const auto& pair : pairs) {
             if (!pair.is_array() || pair.size() != 2 || !pair[0].is_string() || !pair[1].is_string())
               a.fail("\"pairs\" must be an array of [left, right]");
             std::array<std::string, 2> names{pair[0].get<std::string>(), pair[1].get<std::string>()};
             for (const auto& name : names) find_marker(scene, a, name);
             scene.mirror_pairs.push_back(names);
           }
         }
         if (a.has("region")) set_region_vertices(scene, a.integers("region"), a);
       }},
      {{"set_region", R"({"vertices": [int, ...]})",
        "the vertices to bind (a vertex set; the others move rigidly); [] binds every vertex"},
       [](Scene& scene, const Arguments& a) { set_region_vertices(scene, a.integers("vertices"), a); }},
      {{"paint_region", R"({"add": [int, ...]?, "remove": [int, ...]?})",
        "adds vertices to the region to bind, or removes them (a brush stroke)"},
       [](Scene& scene, const Arguments& a) {
         std::vector<int> vertices = region_vertex_list(scene);
         std::set<int> set(vertices.begin(), vertices.end());
         if (a.has("add"))
           for (int v : a.integers("add")) set.insert(v);
         if (a.has("remove"))
           for (int v : a.integers("remove")) set.erase(v);
         if (set.empty() && a.has("remove") && !vertices.empty())
           a.fail("the stroke would remove every vertex of the region (set_region {\"vertices\": []} binds all)");
         set_region_vertices(scene, std::vector<int>(set.begin(), set.end()), a);
       }},
      {{"set_deformer",
        R"({"deformer": "bids" or "shell" or "rbf", "stretch": number?, "weights_per_vertex": int?, "fade": number?, "examples": bool?})",
        "chooses the deformer (the shell's parameters, and whether the scene's example shapes correct it: omitted "
        "keep their value)"},
       [](Scene& scene, const Arguments& a) {
         scene.deformer.kind = parse_choice(a, "deformer", std::span<const DeformerKind>(deformer_kinds));
         if (a.has("stretch")) {
           double stretch = a.number("stretch");
           if (stretch < 0.0 || stretch > 1e6) a.fail(fmt::format("stretch {} is outside [0, 1e6]", stretch));
           scene.deformer.stretch = stretch;
         }
         if (a.has("weights_per_vertex")) {
           int weights = a.integer("weights_per_vertex");
           if (weights < 0 || weights > 4096) a.fail("weights_per_vertex is 0 (all) to 4096");
           scene.deformer.weights_per_vertex = weights;
         }
         if (a.has("fade")) {
           double fade = a.number("fade");
           if (fade < 0.0 || fade > 1.0) a.fail(fmt::format("fade {} is outside [0, 1]", fade));
           scene.deformer.fade = fade;
         }
         if (a.has("examples")) {
           if (a.flag("examples") && scene.examples.meshes.empty())
             a.fail("the scene has no example shapes (its \"examples\" key)");
           scene.deformer.examples = a.flag("examples");
         }
       }},
      {{"set_animation",
        R"({"trc" or "c3d" or "csv": path, "names": [[take marker, scene marker], ...] or path?, "stabilise": {"markers": [take marker, ...]?, "reference_frame": int?} or false?, "retarget": {"neutral_frame": int?, "regularization": number?} or false?})",
        "sets the take, relative to the scene file, with its name table and clean-up (omitted keys keep their value)"},
       [](Scene& scene, const Arguments& a) {
         bool found = false;
         for (const TakeFormat& format : take_formats())
           if (a.has(format.name)) {
             if (found) a.fail("give only one of " + take_format_names());
             scene.animation = a.text(format.name);
             scene.animation_format = format.name;
             found = true;
           }
         if (!found) a.fail("give one of " + take_format_names());
         AnimationSpec& options = scene.animation_options;
         if (a.has("names") && a.raw("names").is_string()) {
           // A table file of the marker set's (app/name_table.h), relative to the scene.
           auto table = load_name_table(scene.resolve(a.text("names")));
           if (!table) a.fail(table.error().message);
           for (const auto& [take_name, scene_name] : *table) find_marker(scene, a, scene_name);
           options.names = *table;
           options.names_file = a.text("names");
         } else if (a.has("names")) {
           const auto& names = a.raw("names");
           if (!names.is_array())
             a.fail("\"names\" must be an array of [take marker, scene marker] or a name table file");
           options.names.clear();
           options.names_file.clear();
           for (const auto& pair : names) {
             if (!pair.is_array() || pair.size() != 2 || !pair[0].is_string() || !pair[1].is_string())
               a.fail("\"names\" must be an array of [take marker, scene marker]");
             find_marker(scene, a, pair[1].get<std::string>());
             options.names.push_back({pair[0].get<std::string>(), pair[1].get<std::string>()});
           }
         }
         if (a.has("stabilise")) {
           if (a.raw("stabilise").is_boolean()) {
             if (a.flag("stabilise"))
               options.stabilise.emplace();
             else
               options.stabilise.reset();
           } else {
             Arguments stabilise = a.nested("stabilise");
             AnimationSpec::Stabilise value;
             if (stabilise.has("markers")) value.markers = stabilise.names("markers");
             if (stabilise.has("reference_frame")) value.reference_frame = stabilise.integer("reference_frame");
             options.stabilise = value;
           }
         }
         if (a.has("retarget")) {
           if (a.raw("retarget").is_boolean()) {
             if (a.flag("retarget"))
               options.retarget = AnimationSpec::Retarget{};
             else
               options.retarget.reset();
           } else {
             Arguments retarget = a.nested("retarget");
             AnimationSpec::Retarget value = options.retarget.value_or(AnimationSpec::Retarget{});
             if (retarget.has("neutral_frame")) value.neutral_frame = retarget.integer("neutral_frame");
             if (retarget.has("regularization")) {
               value.regularization = retarget.number("regularization");
               if (value.regularization < 0.0) a.fail("\"regularization\" must be >= 0");
             }
             options.retarget = value;
           }
         }
       }},
      {{"set_pieces",
        R"({"motions": [{"name": string, "markers": [marker, ...]}, ...]?, "pieces": [{"name": string, "vertices": [int or [first, last], ...]?, "groups": [group, ...]?, "motion": motion}, ...]?})",
        "replaces the scene's motions and pieces (docs/scene-format.md, Pieces and motions)"},
       [](Scene& scene, const Arguments& a) {
         if (!a.has("motions") && !a.has("pieces")) a.fail("give \"motions\" or \"pieces\"");
         replace_pieces(scene, a, a.has("motions") ? &a.raw("motions") : nullptr,
                        a.has("pieces") ? &a.raw("pieces") : nullptr);
       }},
      {{"set_piece",
        R"({"name": string, "vertices": [int or [first, last], ...]?, "groups": [group, ...]?, "motion": "NAME" or ["A", "B"] or "deformer" or {"type": ..., "motions": [...], "transition": number?, "falloff": number?}})",
        "adds a piece, or changes the one of that name (its vertices and groups kept unless given; groups are the "
        "mesh file's object, group or material names)"},
       [](Scene& scene, const Arguments& a) {
         const std::string name = a.text("name");
         nlohmann::json pieces = pieces_json(scene, "pieces");
         nlohmann::json* piece = nullptr;
         for (auto& entry : pieces)
           if (entry["name"] == name) piece = &entry;
         if (!piece) {
           if (!a.has("vertices") && !a.has("groups"))
             a.fail(fmt::format("a new piece '{}' needs \"vertices\" or \"groups\"", name));
           pieces.push_back({{"name", name}});
           piece = &pieces.back();
         }
         if (a.has("vertices")) (*piece)["vertices"] = a.raw("vertices");
         if (a.has("groups")) (*piece)["groups"] = a.raw("groups");
         if (a.has("motion")) (*piece)["motion"] = a.raw("motion");
         if (!piece->contains("motion")) a.fail(fmt::format("a new piece '{}' needs a \"motion\"", name));
         replace_pieces(scene, a, nullptr, &pieces);
       }},
      {{"remove_piece", R"({"name": string})", "removes a piece: its vertices move as they would without it"},
       [](Scene& scene, const Arguments& a) {
         const std::string name = a.text("name");
         auto found =
             std::find_if(scene.pieces.begin(), scene.pieces.end(), [&](const PieceSpec& p) { return p.name == name; });
         if (found == scene.pieces.end()) a.fail(fmt::format("no piece '{}'", name));
         scene.pieces.erase(found);
       }},
      {{"set_motion", R"({"name": string, "markers": [marker, ...]})",
        "adds a rigid motion of these markers, or changes the one of that name (\"head\" replaces the built-in)"},
       [](Scene& scene, const Arguments& a) {
         const std::string name = a.text("name");
         nlohmann::json motions = pieces_json(scene, "motions");
         nlohmann::json entry = {{"name", name}, {"markers", a.raw("markers")}};
         auto found =
             std::find_if(motions.begin(), motions.end(), [&](const nlohmann::json& m) { return m["name"] == name; });
         if (found != motions.end())
           *found = entry;
         else
           motions.push_back(entry);
         replace_pieces(scene, a, &motions, nullptr);
       }},
      {{"remove_motion", R"({"name": string})", "removes a motion that no piece uses (\"head\": back to every marker)"},
       [](Scene& scene, const Arguments& a) {
         const std::string name = a.text("name");
         auto found = std::find_if(scene.motions.begin(), scene.motions.end(),
                                   [&](const MotionSpec& m) { return m.name == name; });
         if (found == scene.motions.end()) a.fail(fmt::format("no motion '{}'", name));
         for (const PieceSpec& piece : scene.pieces)
           if (name != "head" && std::find(piece.motions.begin(), piece.motions.end(), name) != piece.motions.end())
             a.fail(fmt::format("piece '{}' moves by '{}'", piece.name, name));
         scene.motions.erase(found);
       }},
      {{"set_examples",
        R"({"meshes": [path, ...], "ridge": number?, "gate": [number, number]?, "inside_gate": [number, number]?})",
        "sets the example shapes (mesh files or folders, relative to the scene file; [] removes them) and turns "
        "them on; ridge and gates omitted: chosen by leave-one-out (the pieces' inside_gate: gate, if given)"},
       [](Scene& scene, const Arguments& a) {
         if (!a.has("meshes")) a.fail("missing argument \"meshes\"");
         ExamplesSpec examples;
         examples.meshes = a.names("meshes");
         for (const auto& mesh : examples.meshes)
           if (mesh.empty()) a.fail("an example's path is empty");
         if (a.has("ridge")) {
           examples.ridge = a.number("ridge");
           if (*examples.ridge < 0.0 || *examples.ridge > 1e6)
             a.fail(fmt::format("ridge {} is outside [0, 1e6]", *examples.ridge));
         }
         for (auto [key, gate] : {std::pair{"gate", &examples.gate}, std::pair{"inside_gate", &examples.inside_gate}})
           if (a.has(key)) {
             auto read = example_gate(a.raw(key));
             if (!read) a.fail(fmt::format("\"{}\" {}", key, read.error().message));
             *gate = *read;
           }
         if (examples.meshes.empty()) examples = {};
         scene.examples = examples;
         scene.deformer.examples = !examples.meshes.empty();
       }},
      {{"set_wrinkle_model", R"({"path": path})",
        "sets the wrinkle model (a `wrinkles fit` folder), relative to the scene file; \"\" removes it"},
       [](Scene& scene, const Arguments& a) {
         if (!a.has("path")) a.fail("missing argument \"path\"");
         scene.wrinkle_model = a.text_or("path", "");
       }},
      {{"set_camera", R"({"target": [x, y, z], "yaw": number, "pitch": number, "distance": number, "fov": number})",
        "stores the view in the scene"},
       [](Scene& scene, const Arguments& a) {
         OrbitCamera camera = scene.camera.value_or(OrbitCamera{});
         if (a.has("target")) camera.target = a.point("target");
         // Orbiting turns the yaw past a full turn; the scene keeps it within one ([-180, 180]).
         if (a.has("yaw")) camera.yaw = std::remainder(a.number("yaw"), 360.0);
         if (a.has("pitch")) camera.pitch = std::clamp(a.number("pitch"), -89.9, 89.9);
         if (a.has("distance")) camera.distance = a.number("distance");
         if (a.has("fov")) camera.fov_y = std::clamp(a.number("fov"), 1.0, 170.0);
         if (!(camera.distance > 0.0 && camera.distance <= 1e12)) a.fail("\"distance\" must be positive, at most 1e12");
         scene.camera = camera;
       }},
  };
  return list;
}

}  // namespace

std::string Command::describe() const {
  return arguments.empty() || arguments == "{}" ? name : name + " " + arguments;
}

const std::vector<CommandInfo>& scene_commands() {
  static const std::vector<CommandInfo> infos = [] {
    std::vector<CommandInfo> result;
    for (const auto& definition : definitions()) result.push_back(definition.info);
    return result;
  }();
  return infos;
}

bool is_scene_command(const std::string& name) {
  for (const auto& definition : definitions())
    if (definition.info.name == name) return true;
  return false;
}

Expected<Scene> apply_command(const Scene& scene, const Command& command) {
  for (const auto& definition : definitions()) {
    if (definition.info.name != command.name) continue;
    return run_with_arguments(command, [&](const CommandArguments& arguments) -> Expected<Scene> {
      arguments.check_keys(definition.info.arguments);
      Scene result = scene;
      definition.apply(result, arguments);
      return result;
    });
  }
  return Error{fmt::format("unknown command '{}'", command.name)};
}

Expected<Scene> CommandStack::checked(const Scene& before, const Command& command) const {
  auto next = apply_command(before, command);
  if (!next || !check_) return next;
  if (auto refused = check_(before, *next)) return Error{fmt::format("{}: {}", command.name, refused->message)};
  return next;
}

Expected<bool> CommandStack::run(const Command& command) {
  cancel_preview();
  auto next = checked(scene_, command);
  if (!next) return next.error();
  steps_.resize(position_);
  steps_.push_back({command, scene_, *next});
  ++position_;
  scene_ = std::move(*next);
  committed_ = scene_;
  ++revision_;
  return true;
}

Expected<bool> CommandStack::preview(const Command& command) {
  auto next = checked(committed_, command);
  if (!next) return next.error();
  scene_ = std::move(*next);
  previewing_ = command;
  ++revision_;
  return true;
}

void CommandStack::commit() {
  if (!previewing_) return;
  steps_.resize(position_);
  steps_.push_back({*previewing_, committed_, scene_});
  ++position_;
  committed_ = scene_;
  previewing_.reset();
}

void CommandStack::cancel_preview() {
  if (!previewing_) return;
  scene_ = committed_;
  previewing_.reset();
  ++revision_;
}

void CommandStack::replace(const Command& command, Scene scene) {
  cancel_preview();
  steps_.resize(position_);
  steps_.push_back({command, scene_, scene});
  ++position_;
  scene_ = std::move(scene);
  committed_ = scene_;
  ++revision_;
}

bool CommandStack::undo() {
  cancel_preview();
  if (position_ == 0) return false;
  scene_ = steps_[--position_].before;
  committed_ = scene_;
  ++revision_;
  return true;
}

bool CommandStack::redo() {
  cancel_preview();
  if (position_ == steps_.size()) return false;
  scene_ = steps_[position_++].after;
  committed_ = scene_;
  ++revision_;
  return true;
}

void CommandStack::reset(Scene scene) {
  scene_ = std::move(scene);
  committed_ = scene_;
  previewing_.reset();
  steps_.clear();
  position_ = 0;
  ++revision_;
}

}  // namespace facewarp
