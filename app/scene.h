// The scene document: which mesh, which markers, which boundaries, and how to build the control
// topology. Read from and written to versioned JSON (docs/scene-format.md); paths inside are relative
// to the scene file. Keys this version does not know are kept and written back on save.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "geometry/axes.h"
#include "geometry/camera.h"
#include "geometry/control_topology.h"
#include "geometry/expected.h"
#include "geometry/mesh_deformer.h"
#include "geometry/piece_motions.h"
#include "geometry/rbf_deformer.h"

namespace facewarp {

enum class ProjectionChoice { automatic, cylindrical, ellipsoidal, planar };
const char* to_string(ProjectionChoice choice);

struct MarkerSpec {
  std::string name;
  int vertex = -1;                     // a mesh vertex, or
  std::optional<glm::dvec3> position;  // a point that snaps to the closest point of the surface
  bool operator==(const MarkerSpec&) const = default;
};

struct BoundarySpec {
  std::string name;
  BoundaryKind kind = BoundaryKind::mask;
  std::vector<std::string> markers;
  bool operator==(const BoundarySpec&) const = default;
};

// Offset of the edge curve from marker `from` to marker `to`, at the `from` end (see ControlSurface).
struct EdgeOffsetSpec {
  std::string from, to;
  double along = 0.0, across = 0.0;
  bool operator==(const EdgeOffsetSpec&) const = default;
};

// How the scene's take is cleaned up and retargeted (docs/scene-format.md, docs/MOCAP.md).
struct AnimationSpec {
  std::vector<std::array<std::string, 2>> names;  // (take marker, scene marker), by take marker
  // "names" given as a file (app/name_table.h), as written (relative to the scene): `names` was read from
  // it and the scene names the file again when saved; empty: the table is inline.
  std::string names_file;
  int max_spline_gap = 10;  // gaps up to this many frames: cubic spline, longer: rigid
  int rigid_neighbours = 4;
  struct Stabilise {
    std::vector<std::string> markers;    // take markers; empty = by name (forehead, temple, nose bridge)
    std::optional<int> reference_frame;  // a take frame number; default its first frame
    bool operator==(const Stabilise&) const = default;
  };
  std::optional<Stabilise> stabilise;
  struct Retarget {
    std::optional<int> neutral_frame;  // a take frame number; default its first frame
    RbfOptions::Kernel kernel = RbfOptions::Kernel::cubic;
    double regularization = 0.0;
    bool operator==(const Retarget&) const = default;
  };
  std::optional<Retarget> retarget;
  // The take's coordinate convention ("axes": {"up": "z", "forward": "-y"}); none: the scene's. A take in
  // another convention is rotated into the scene's as it is read.
  std::optional<Axes> axes;
  bool operator==(const AnimationSpec&) const = default;
};

// Which deformer plays the scene, with the shell's parameters (geometry/shell_deformer.h: ShellOptions).
struct DeformerSpec {
  DeformerKind kind = DeformerKind::shell;  // the most accurate (docs/ACCURACY.md)
  double stretch = 0.1;                     // shell only
  int weights_per_vertex = 16;              // shell only
  // Shell only: the band beyond the region over which the field fades to the head's rigid motion
  // (geometry/region_fade.h), as a share of the markers' bounding diagonal; 0: none (a step at the border).
  double fade = 0.0;
  // Whether the scene's example shapes correct the deformer (set when the scene has any; `--examples off`).
  bool examples = false;
  bool operator==(const DeformerSpec&) const = default;
};

// Sculpted expressions of the scene's mesh that correct the deformer (geometry/example_shapes.h): files or
// folders of meshes with the scene mesh's vertices in its order; the ridge λ and the gate are chosen by
// cross-validation unless given.
struct ExamplesSpec {
  std::vector<std::string> meshes;  // as written in the file
  std::optional<double> ridge;
  std::optional<std::array<double, 2>> gate;
  std::optional<std::array<double, 2>> inside_gate;  // the scene's pieces'; none: chosen (or `gate`, if given)
  bool operator==(const ExamplesSpec&) const = default;
};

// A rigid motion named after what it moves: the best rigid motion of its markers ("motions"). "head" is
// built in, every marker's; a motion called "head" replaces it (the stable markers: forehead, temples,
// nose bridge), and then moves everything outside the region that no piece names.
struct MotionSpec {
  std::string name;
  std::vector<std::string> markers;
  bool operator==(const MotionSpec&) const = default;
};

// A piece of the mesh and how it moves (geometry/piece_motions.h): `motions` names one motion (rigid), two
// (blend: the first near what moves with it), or, for `kind` deformer, the far side's one or two.
struct PieceSpec {
  std::string name;
  std::vector<std::array<int, 2>> vertices;  // ranges [first, last], inclusive
  std::vector<std::string> groups;           // the mesh file's named groups (OBJ o, g, usemtl) it also takes
  PieceMotion::Kind kind = PieceMotion::Kind::rigid;
  std::vector<std::string> motions = {"head"};
  double transition = 0.25;
  double falloff = 0.1;
  bool operator==(const PieceSpec&) const = default;
};

struct Scene {
  static constexpr int format_version = 1;

  std::filesystem::path path;  // the scene file; empty for a scene not yet saved
  std::string units = "cm";
  Axes axes;         // the mesh's coordinate convention ("axes": {"up": "y", "forward": "z"}, the default)
  std::string mesh;  // as written in the file
  std::vector<MarkerSpec> markers;
  std::vector<BoundarySpec> boundaries;
  bool mirror = false;
  std::vector<std::array<std::string, 2>> mirror_pairs;  // explicit (left, right); _L/_R pair implicitly
  ProjectionChoice projection = ProjectionChoice::automatic;
  TopologyMode topology_mode = TopologyMode::conforming;
  std::vector<EdgeOffsetSpec> edge_offsets;
  // Vertex ranges [first, last] (inclusive) to bind; empty = every vertex. Others move rigidly.
  std::vector<std::array<int, 2>> region;
  // Named rigid motions and the pieces that move by them (outside the region, or overriding it); vertices of
  // no piece move as before: the deformer's inside the region, rigid with the head outside it.
  std::vector<MotionSpec> motions;
  std::vector<PieceSpec> pieces;
  // A take (a TRC, C3D or CSV file, by `animation_format`); empty = none. Its markers drive the scene's
  // markers of the same name, or of the name `animation_names` maps them to.
  std::string animation;
  std::string animation_format = "trc";
  AnimationSpec animation_options;
  DeformerSpec deformer;
  ExamplesSpec examples;
  std::optional<OrbitCamera> camera;            // the renderer's and the studio's view; none: framed front view
  std::string diffuse_texture, normal_texture;  // image files for the renderer; empty = none
  std::string wrinkle_model;                    // the folder (or wrinkle_model.json) of `wrinkles fit`; empty = none
  std::string extra_json = "{}";                // unknown top-level keys, as a JSON object

  bool operator==(const Scene&) const = default;
  std::filesystem::path resolve(const std::string& relative) const;
  int marker_index(std::string_view name) const;  // -1 when absent
};

// An example-shapes gate as the scene and the commands write it: [e0, e1], rising within [0, 1].
Expected<std::array<double, 2>> example_gate(const nlohmann::json& value);

Expected<Scene> parse_scene(std::string_view text, const std::filesystem::path& path);
Expected<Scene> load_scene(const std::filesystem::path& path);
std::string scene_json(const Scene& scene);
// Why an edge offset (along, across: shares of the edge's length) is refused: not finite, or beyond
// ±max_edge_offset, where the control surface folds; nullopt when it is fine.
constexpr double max_edge_offset = 0.5;
std::optional<std::string> edge_offset_error(double along, double across);
Expected<bool> save_scene(const Scene& scene, const std::filesystem::path& path);  // atomic

// Unknown keys found while parsing, as "file:line: unknown key 'x'" lines.
std::vector<std::string> scene_warnings(std::string_view text, const std::filesystem::path& path);

}  // namespace facewarp
