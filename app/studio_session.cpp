#include "app/studio_session.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/default_scene.h"
#include "app/markers.h"
#include "app/name_table.h"
#include "app/scene_deformer.h"
#include "app/scene_pieces.h"
#include "geometry/bvh.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/openings.h"
#include "geometry/procedural_head.h"
#include "geometry/take_formats.h"
#include "geometry/template_fit.h"
#include "geometry/trc.h"

namespace facewarp {
namespace {

using json = nlohmann::json;

// The triangles of one piece of a mesh (its vertices kept as they are), for putting points on that piece
// alone: markers clicked on the skin must not land on an eyeball or the teeth behind it.
struct PieceSurface {
  std::unique_ptr<Mesh> mesh;
  std::unique_ptr<TriangleBvh> bvh;
};
PieceSurface piece_surface(const Mesh& mesh, const std::vector<int>& piece_of, int piece) {
  PieceSurface surface{std::make_unique<Mesh>(), nullptr};
  surface.mesh->positions = mesh.positions;
  for (const auto& t : mesh.triangles)
    if (piece_of[t[0]] == piece) surface.mesh->triangles.push_back(t);
  for (size_t t = 0; t < surface.mesh->triangles.size(); ++t)
    surface.mesh->triangle_polygon.push_back(static_cast<int>(t));
  surface.mesh->polygon_count = static_cast<int>(surface.mesh->triangles.size());
  surface.bvh = std::make_unique<TriangleBvh>(*surface.mesh);
  return surface;
}

// The piece most of `points` are nearest to.
int nearest_piece(const TriangleBvh& bvh, const Mesh& mesh, const std::vector<int>& piece_of,
                  std::span<const glm::dvec3> points) {
  std::map<int, int> votes;
  for (const auto& p : points) {
    const ClosestPoint closest = bvh.closest_point(p);
    if (closest.point.triangle >= 0) ++votes[piece_of[mesh.triangles[closest.point.triangle][0]]];
  }
  int best = 0, most = -1;
  for (const auto& [piece, count] : votes)
    if (count > most) {
      best = piece;
      most = count;
    }
  return best;
}

// The skin: the piece most of `points` (landmark clicks, the scene's markers) are nearest to, as a surface
// of its own.
struct Skin {
  int piece = 0;
  PieceSurface surface;
};
Skin skin_near(const ScenePipeline& pipeline, const std::vector<int>& piece_of, std::span<const glm::dvec3> points) {
  const int piece = nearest_piece(*pipeline.bvh, pipeline.mesh, piece_of, points);
  return {piece, piece_surface(pipeline.mesh, piece_of, piece)};
}

// `base`, or `base_2`, `base_3` … where the scene has a marker of that name.
std::string unused_marker_name(const Scene& scene, const std::string& base) {
  std::string name = base;
  for (int suffix = 2; scene.marker_index(name) >= 0; ++suffix) name = fmt::format("{}_{}", base, suffix);
  return name;
}

// A boundary that is still being drawn: too few markers for a loop (or a midline) yet.
bool incomplete(const BoundarySpec& boundary) {
  return boundary.markers.size() < (boundary.kind == BoundaryKind::midline ? 2u : 3u);
}

// A path as the scene writes it: relative to the scene's folder (the working folder for a scene not
// saved yet).
std::string relative_to_scene(const Scene& scene, const std::filesystem::path& path) {
  std::filesystem::path base =
      scene.path.empty() ? std::filesystem::current_path() : std::filesystem::absolute(scene.path).parent_path();
  return std::filesystem::relative(std::filesystem::absolute(path), base).string();
}

}  // namespace

const std::vector<CommandInfo>& session_actions() {
  static const std::vector<CommandInfo> actions = {
      {"undo", "", "one step back"},
      {"redo", "", "one step forward"},
      {"rebuild_topology", "", "builds the topology and the control surface now (and reports their figures)"},
      {"bind", "", "binds the mesh, and keeps the binding current after later edits"},
      {"load_animation", "", "reads the scene's take"},
      {"set_frame", R"({"frame": int})", "the take's frame to show (from 0)"},
      {"save", R"({"path": string}?)", "saves the scene (atomically), to its own file or to `path`"},
      {"export_obj", R"({"path": string})", "writes the mesh deformed at the current frame"},
      {"place_template", R"({"landmarks": [[x, y, z], ...], "template": path?, "smoothness": number?})",
       "places a template's markers, boundaries and pairs on this mesh from the landmarks clicked on it (in the "
       "order template_landmarks gives; the default scene's layout when no template is named): similarity plus a "
       "smooth non-rigid fit, then every marker onto the surface; one undo step"},
      {"cut_opening", R"({"boundary": string, "path": string?})",
       "splits the mesh along the middle of a closed mouth or eye loop, writes it (default MESH_open.obj beside "
       "the scene: the original vertices first, in order, new ones appended) and uses it (set_mesh)"},
      {"attach_take", R"({"path": string, "stabilise": bool?, "retarget": bool?})",
       "sets the take with its name table matched automatically: by name (case and subject prefix ignored), then "
       "by place (the take's neutral layout aligned to the scene's markers, each pair's distance reported, pairs "
       "too far apart left out and listed); stabilisation and retargeting on or off (default: as the scene has "
       "them, and retargeting on when a pair is by place; stable markers by their pairs when the take's names "
       "give none)"},
      {"add_take_markers", "",
       "adds the take's unpaired markers as scene markers at their aligned places on the surface (one undo step)"},
      {"save_name_table", R"({"path": string})",
       "writes the take's name table to a file of its own (relative to the scene), for every take of this marker "
       "set, and has the scene name it"},
      {"markers_from_take", "",
       "makes the scene's markers the take's own: each paired scene marker moved to where its take marker is on "
       "this head (the take's neutral layout fitted to the skin), the unpaired take markers added there, the "
       "loops kept through the moved markers (one undo step)"},
      {"region_from_mask", "", "the region to bind: the mesh inside the mask loop (set_region)"},
      {"suggest_pieces", "",
       "motions (jaw, head) and pieces suggested from the geometry and the markers (set_pieces): what meets the "
       "skin follows the deformer, what is by an eye moves with the head, by the mouth with the jaw, the head or "
       "both"},
      {"paint", R"({"centre": [x, y, z], "radius": number, "remove": bool?})",
       "adds the mesh vertices within radius of centre to the region (or removes them): one paint_region step"},
  };
  return actions;
}

const TemplateHead& default_template() {
  static const TemplateHead head = [] {
    ProceduralHead procedural = make_procedural_head();
    return TemplateHead{default_scene(procedural), procedural.mesh};
  }();
  return head;
}

std::vector<std::string> template_landmarks(const Scene& template_scene) {
  std::vector<std::string> names;
  for (const char* name : {"eye_outer_R", "eye_inner_R", "eye_inner_L", "eye_outer_L", "nose_tip", "lip_corner_R",
                           "lip_corner_L", "chin", "forehead_mid"})
    if (template_scene.marker_index(name) >= 0) names.push_back(name);
  return names;
}

Expected<std::unique_ptr<StudioSession>> StudioSession::open(const std::filesystem::path& path) {
  Scene scene;
  std::vector<std::string> warnings;
  bool from_mesh = is_mesh_file(path);
  if (from_mesh) {
    std::filesystem::path absolute = std::filesystem::absolute(path);
    scene.path = absolute.parent_path() / (mesh_file_stem(absolute) + ".json");
    scene.mesh = absolute.filename().string();
  } else {
    auto text = read_file(path);
    if (!text) return text.error();
    auto parsed = parse_scene(*text, path);
    if (!parsed) return parsed.error();
    scene = std::move(*parsed);
    warnings = scene_warnings(*text, path);
  }
  std::unique_ptr<StudioSession> session(new StudioSession(scene));
  if (auto loaded = session->load_scene_mesh(); !loaded) return loaded.error();
  session->stages_.pipeline().warnings = warnings;
  if (from_mesh) {
    // A new scene: the guessed units, as the scene's first state (confirmed or changed with set_units).
    Scene guessed = scene;
    guessed.units = to_string(session->mesh_check_.units.unit);
    session->stack_.reset(guessed);
    session->units_unconfirmed_ = true;
  } else {
    session->saved_scene_ = scene;
  }
  session->opened_revision_ = session->stack_.revision();
  return session;
}

// The scene's mesh in the stage cache, and what import finds in a mesh it has not seen yet.
Expected<bool> StudioSession::load_scene_mesh() {
  if (auto loaded = stages_.load_mesh(stack_.scene()); !loaded) return loaded.error();
  if (checked_mesh_revision_ == stages_.mesh_revision()) return true;
  checked_mesh_revision_ = stages_.mesh_revision();
  const Mesh& mesh = stages_.pipeline().mesh;
  WeldMap weld = weld_uv_seams(mesh);
  mesh_check_ = {guess_units(mesh), weld.duplicates(), mesh_pieces(mesh, weld), {}, vertex_groups(mesh), {}, {}};
  mesh_check_.piece_of.assign(mesh.positions.size(), -1);
  for (size_t p = 0; p < mesh_check_.pieces.size(); ++p)
    for (int v : mesh_check_.pieces[p].vertices) mesh_check_.piece_of[v] = static_cast<int>(p);
  mesh_check_.groups_of_piece.resize(mesh_check_.pieces.size());
  for (size_t g = 0; g < mesh_check_.groups.size(); ++g)
    for (int v : mesh_check_.groups[g].vertices) {
      const int p = mesh_check_.piece_of[v];
      if (p >= 0 &&
          (mesh_check_.groups_of_piece[p].empty() || mesh_check_.groups_of_piece[p].back() != static_cast<int>(g)))
        mesh_check_.groups_of_piece[p].push_back(static_cast<int>(g));
    }
  for (size_t g = 0; g < mesh_check_.groups.size(); ++g) {
    auto same = std::find_if(mesh_check_.group_sets.begin(), mesh_check_.group_sets.end(), [&](const auto& set) {
      return mesh_check_.groups[set.front()].vertices == mesh_check_.groups[g].vertices;
    });
    if (same == mesh_check_.group_sets.end())
      mesh_check_.group_sets.push_back({static_cast<int>(g)});
    else
      same->push_back(static_cast<int>(g));
  }
  symmetry_.reset();
  placed_key_.reset();
  animation_.reset();
  return true;
}

void StudioSession::update(bool with_binding) {
  // Nothing changed since the last update (the usual case: one call per drawn frame).
  if (updated_revision_ == stack_.revision() && (!with_binding || keep_bound_)) return;
  updated_revision_ = stack_.revision();
  keep_bound_ = keep_bound_ || with_binding;
  stage_error_.reset();
  if (auto loaded = load_scene_mesh(); !loaded) {
    stage_error_ = loaded.error();
    return;
  }
  // Boundaries still being drawn are left out of the topology (and said so), not an error.
  Scene scene = stack_.scene();
  notes_.clear();
  for (const auto& boundary : scene.boundaries)
    if (incomplete(boundary))
      notes_.push_back(fmt::format("boundary '{}' has {} marker{}: it is left out until it has {}", boundary.name,
                                   boundary.markers.size(), boundary.markers.size() == 1 ? "" : "s",
                                   boundary.kind == BoundaryKind::midline ? 2 : 3));
  std::erase_if(scene.boundaries, incomplete);
  if (std::erase_if(scene.boundaries, [&](const BoundarySpec& b) { return b.name == drawn_boundary_; }))
    notes_.push_back(
        fmt::format("boundary '{}' is being drawn: it joins the topology when it is closed", drawn_boundary_));

  // The markers on the mesh, for the viewport, whatever becomes of the topology.
  const ScenePipeline& pipeline = stages_.pipeline();
  if (placed_key_ != scene.markers) {
    placed_key_ = scene.markers;
    marker_error_.reset();
    marker_positions_.clear();
    marker_points_.clear();
    if (auto placed = place_markers(scene, pipeline.mesh, *pipeline.bvh)) {
      marker_positions_ = placed->positions;
      marker_points_ = placed->points;
    } else {
      marker_error_ = placed.error();
    }
  }
  if (scene.markers.size() < 3) {
    stages_.clear();
    stages_.pipeline().scene = scene;
    stage_error_ =
        Error{fmt::format("{} marker{}: a control topology needs at least 3 (Markers: add on click, or "
                          "Setup: place a template)",
                          scene.markers.size(), scene.markers.size() == 1 ? "" : "s")};
    return;
  }
  bind_progress_ = 0;
  BindOptions options;
  options.progress = &bind_progress_;
  unsigned long bound = stages_.binding_revision();
  stage_error_ = stages_.update(scene, keep_bound_ ? Stage::binding : Stage::surface, options);
  if (stages_.binding_revision() != bound) {
    bind_progress_ = static_cast<int>(pipeline.mesh.positions.size());
    last_bind_seconds_ = pipeline.binding->seconds;
  }
}

void StudioSession::set_drawn_boundary(const std::string& name) {
  if (name == drawn_boundary_) return;
  drawn_boundary_ = name;
  updated_revision_ = ~0ul;
}

double StudioSession::bind_progress() const {
  double total = static_cast<double>(std::max<size_t>(pipeline().mesh.positions.size(), 1));
  return std::min(1.0, bind_progress_.load(std::memory_order_relaxed) / total);
}

Expected<bool> StudioSession::load_animation() {
  const Scene& scene = stack_.scene();
  Scene key = scene;
  key.boundaries.clear();
  key.edge_offsets.clear();
  key.region.clear();
  key.camera.reset();
  if (animation_ && animation_key_ == key) return true;
  animation_.reset();
  if (scene.animation.empty()) return Error{"the scene has no animation"};
  update();
  auto animation =
      marker_positions_.empty() ? load_scene_animation(scene) : load_scene_animation(scene, marker_positions_);
  if (!animation) return animation.error();
  animation_ = std::move(*animation);
  animation_key_ = key;
  frame_ = std::clamp(frame_, 0, animation_->frame_count() - 1);
  return true;
}

std::string StudioSession::animation_warnings() const {
  std::string text;
  if (animation_)
    for (const auto& warning : animation_->warnings) text += "; warning: " + warning;
  return text;
}

void StudioSession::set_frame(int frame) {
  frame_ = animation_ ? std::clamp(frame, 0, animation_->frame_count() - 1) : 0;
}

std::vector<glm::dvec3> StudioSession::frame_markers() const {
  if (live_ && live_markers_.size() == marker_positions_.size() && !live_markers_.empty()) return live_markers_;
  if (animation_ && animation_->take.frames.size() > static_cast<size_t>(frame_) &&
      animation_->take.frames[frame_].size() == marker_positions_.size())
    return animation_->take.frames[frame_];
  return marker_positions_;
}

Expected<std::string> StudioSession::listen(const std::string& url) {
  auto input = LiveInput::listen(url);
  if (!input) return input.error();
  live_ = std::move(*input);
  live_neutral_.reset();
  live_markers_.clear();
  live_status_ = {};
  live_status_.url = url;
  return fmt::format("listening on osc.udp://:{}", live_->figures().port);
}

std::string StudioSession::stop_listening() {
  std::string said = "stopped listening";
  if (live_ && live_->recording()) {
    auto written = stop_live_recording();
    said += "; " + (written ? *written : written.error().message);
  }
  live_.reset();
  live_markers_.clear();
  return said;
}

Expected<bool> StudioSession::update_live() {
  if (!live_) return false;
  auto arrival = live_->take_newest();
  if (!arrival) return false;
  update();
  if (marker_positions_.empty())
    return marker_error_ ? *marker_error_ : Error{"live: the scene's markers are not placed on the mesh"};
  const LiveFrame& frame = arrival->frame;
  // The neutral: the stream's first frame, or after take_live_neutral() the next one taken.
  if (!live_neutral_) live_neutral_ = live_status_.neutral < 0 ? live_->first_frame().value_or(frame) : frame;
  // The neutral and this frame as a take of two frames (numbered 0 and 1), the neutral first:
  // retargeting's neutral and stabilisation's reference; in this frame's units and rate.
  TakeRecorder two_frames;
  for (const LiveFrame* source : {static_cast<const LiveFrame*>(&*live_neutral_), &frame}) {
    LiveFrame renumbered = *source;
    renumbered.number = static_cast<int>(two_frames.frames());
    renumbered.session = 0;
    two_frames.add(renumbered);
  }
  MarkerTake take = two_frames.take();
  take.rate = frame.rate;
  take.units = frame.units;
  Scene scene = stack_.scene();
  if (scene.animation_options.retarget) scene.animation_options.retarget->neutral_frame.reset();
  if (scene.animation_options.stabilise) scene.animation_options.stabilise->reference_frame.reset();
  live_status_.neutral = live_neutral_->number;
  live_status_.arrived = arrival->at;
  auto prepared = prepare_animation(scene, take, live_->url(), marker_positions_);
  if (!prepared) {
    live_status_.problem = prepared.error().message;
    return false;
  }
  live_status_.problem.clear();
  live_status_.shown = frame.number;
  live_status_.unused = prepared->unused;
  live_status_.warnings = prepared->warnings;
  live_status_.missing.clear();
  for (size_t s = 0; s < prepared->source.size(); ++s) {
    const int m = prepared->source[s];
    if (m >= 0 && !std::any_of(frame.markers.begin(), frame.markers.end(),
                               [&](const auto& marker) { return marker.first == take.names[static_cast<size_t>(m)]; }))
      live_status_.missing.push_back(scene.markers[s].name);
  }
  live_markers_ = prepared->take.frames.back();
  return true;
}

Expected<std::string> StudioSession::start_live_recording(const std::string& path) {
  if (!live_) return Error{"record: not listening to a live stream (listen first)"};
  const std::filesystem::path out = stack_.scene().resolve(path);
  if (!take_format_to_write(out))
    return Error{fmt::format("record: {}: the take must be {}", out.string(), take_format_names(true))};
  live_->start_recording();
  live_recording_ = out;
  return fmt::format("recording the stream to {}", out.string());
}

Expected<std::string> StudioSession::stop_live_recording() {
  auto take = live_ ? live_->stop_recording() : std::nullopt;
  if (!take) return Error{"stop_recording: not recording"};
  const std::filesystem::path out = std::exchange(live_recording_, {});
  if (take->frames.empty()) return Error{fmt::format("stop_recording: no frame arrived; {} not written", out.string())};
  if (auto saved = take_format_to_write(out)->save(out, *take); !saved) return saved.error();
  return fmt::format("wrote {}: {} frames of {} markers from frame {}", out.string(), take->frames.size(),
                     take->names.size(), take->first_frame);
}

std::optional<StudioSession::LiveStatus> StudioSession::live_status() const {
  if (!live_) return std::nullopt;
  LiveStatus status = live_status_;
  const LiveInput::Figures figures = live_->figures();
  status.port = figures.port;
  status.rate = figures.rate;
  status.skipped = figures.skipped;
  status.frames = figures.stats.frames;
  status.malformed = figures.stats.malformed;
  status.out_of_order = figures.stats.out_of_order;
  status.restarts = figures.stats.restarts;
  status.unknown_addresses = figures.stats.unknown_addresses;
  if (live_->recording()) {
    status.recording = live_recording_.string();
    status.recorded = live_->recorded_frames();
  }
  return status;
}

Expected<MeshDeformer*> StudioSession::ready_deformer() {
  update(true);
  if (stage_error_) return *stage_error_;
  std::erase_if(abandoned_, [](const std::future<DeformerResult>& build) {
    return build.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
  });
  const DeformerSpec& spec = scene().deformer;
  // Reloaded when the scene's examples change; held, so that a new one is never at an old one's address.
  const std::shared_ptr<const ExampleMeshes>& examples = pipeline().examples;
  if (deformer_.deformer && deformer_revision_ == binding_revision() && deformer_spec_ == spec &&
      deformer_examples_ == examples)
    return deformer_.deformer.get();
  const bool same =
      building_revision_ == binding_revision() && building_spec_ == spec && building_examples_ == examples;
  if (same && building_error_) return *building_error_;
  if (same && building_.valid()) {
    if (building_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return nullptr;
    DeformerResult made = building_.get();
    if (!made) {
      building_error_ = made.error();
      return made.error();
    }
    deformer_ = std::move(*made);
    deformer_revision_ = building_revision_;
    deformer_spec_ = spec;
    deformer_examples_ = building_examples_;
    ++deformer_generation_;
    return deformer_.deformer.get();
  }
  if (building_.valid()) abandoned_.push_back(std::move(building_));
  // The inputs copied: the session's stages change under later edits while this runs.
  struct Inputs {
    Scene scene;
    Mesh mesh;
    SceneTopology topology;
    SceneSurface surface;
    Binding binding;
    std::shared_ptr<const ExampleMeshes> examples;
  };
  const ScenePipeline& p = pipeline();
  if (!p.surface || !p.binding) return Error{"the scene's binding is not built"};
  auto inputs =
      std::make_shared<const Inputs>(Inputs{p.scene, p.mesh, p.topology, *p.surface, p.binding->binding, p.examples});
  building_ = std::async(std::launch::async, [inputs, spec]() -> DeformerResult {
    return make_wrinkle_warp(spec, {inputs->scene, inputs->mesh, inputs->topology, &inputs->surface, &inputs->binding,
                                    nullptr, inputs->examples.get()});
  });
  building_revision_ = binding_revision();
  building_spec_ = spec;
  building_examples_ = examples;
  building_error_.reset();
  return nullptr;
}

Expected<MeshDeformer*> StudioSession::deform_frame() {
  auto deformer = ready_deformer();
  if (deformer && !*deformer) {
    building_.wait();
    deformer = ready_deformer();
  }
  if (!deformer) return deformer.error();
  (*deformer)->deform(frame_markers());
  return *deformer;
}

Expected<Mesh> StudioSession::deformed_mesh() {
  auto deformer = deform_frame();
  if (!deformer) return deformer.error();
  Mesh mesh = pipeline().mesh;
  mesh.positions = (*deformer)->positions();
  return mesh;
}

Expected<bool> StudioSession::save(const std::filesystem::path& path) {
  Scene scene = stack_.scene();
  std::filesystem::path target = path.empty() ? scene.path : path;
  if (target.empty()) return Error{"the scene has no file yet: save it under a name"};
  // Paths inside the scene are relative to its file: keep them pointing at the same files.
  if (!scene.path.empty() &&
      std::filesystem::absolute(target).parent_path() != std::filesystem::absolute(scene.path).parent_path()) {
    auto relocate = [&](std::string& relative) {
      if (relative.empty()) return;
      relative = std::filesystem::relative(std::filesystem::absolute(scene.resolve(relative)),
                                           std::filesystem::absolute(target).parent_path())
                     .string();
    };
    relocate(scene.mesh);
    relocate(scene.animation);
    relocate(scene.diffuse_texture);
    relocate(scene.normal_texture);
    relocate(scene.wrinkle_model);
    for (auto& file : scene.examples.meshes) relocate(file);
  }
  // What killed saves of this file left (their process gone) goes with this one.
  remove_stale_temporaries(target);
  if (auto saved = save_scene(scene, target); !saved) return saved.error();
  // This session's autosave is now out of date; one that another session left (offered for
  // recovery, or not seen by a script) is that session's work and stays.
  if (wrote_autosave_) {
    std::error_code ignored;
    std::filesystem::remove(autosave_path(), ignored);
    wrote_autosave_ = false;
  }
  scene.path = target;
  if (scene.path != stack_.scene().path || scene.mesh != stack_.scene().mesh) {
    // The scene now lives elsewhere: the history keeps working on the relocated scene.
    stack_.reset(scene);
  }
  saved_scene_ = stack_.scene();
  units_unconfirmed_ = false;
  return true;
}

std::optional<Error> StudioSession::refused_on_mesh(const Scene& before, const Scene& after) const {
  if (!stages_.pipeline().bvh) return std::nullopt;  // no mesh yet: opening checks it
  // Against the scene's mesh, or the one the command names.
  const Mesh* mesh = &stages_.pipeline().mesh;
  const TriangleBvh* bvh = stages_.pipeline().bvh.get();
  std::optional<Mesh> other;
  std::optional<TriangleBvh> other_bvh;
  if (after.resolve(after.mesh) != before.resolve(before.mesh)) {
    auto loaded = load_mesh(after.resolve(after.mesh));
    if (!loaded) return Error{fmt::format("mesh: {}", loaded.error().message)};
    other = std::move(*loaded);
    other_bvh.emplace(*other);
    mesh = &*other;
    bvh = &*other_bvh;
  }
  // Only what the command brings: a scene that already has the problem stays editable.
  const size_t n = mesh->positions.size();
  if (auto refused = region_error(after, n); refused && after.region != before.region && !region_error(before, n))
    return refused;
  if (after.markers != before.markers || other)
    if (auto placed = place_markers(after, *mesh, *bvh); !placed && place_markers(before, *mesh, *bvh))
      return placed.error();
  return std::nullopt;
}

std::filesystem::path StudioSession::autosave_path() const {
  std::filesystem::path path = stack_.scene().path;
  if (path.empty()) return "untitled.autosave.json";
  return path.parent_path() / (path.stem().string() + ".autosave.json");
}

Expected<bool> StudioSession::autosave() {
  if (!has_edits_to_keep() || autosaved_revision_ == stack_.revision()) return true;
  remove_stale_temporaries(autosave_path());
  if (auto saved = save_scene(stack_.scene(), autosave_path()); !saved) return saved.error();
  wrote_autosave_ = true;
  autosaved_revision_ = stack_.revision();
  return true;
}

const std::vector<OpeningCheck>& StudioSession::opening_checks() {
  update();
  if (openings_revision_ == stack_.revision()) return opening_checks_;
  openings_revision_ = stack_.revision();
  opening_checks_.clear();
  const Scene& scene = stack_.scene();
  if (marker_positions_.size() != scene.markers.size()) return opening_checks_;
  for (const auto& boundary : scene.boundaries) {
    if ((boundary.kind != BoundaryKind::mouth && boundary.kind != BoundaryKind::eye) || incomplete(boundary)) continue;
    opening_checks_.push_back({boundary.name, opening_inside(pipeline().mesh, loop_positions(boundary)).has_value()});
  }
  return opening_checks_;
}

const SymmetryPlane& StudioSession::symmetry_plane() {
  if (!symmetry_) symmetry_ = fit_symmetry_plane(pipeline().mesh);
  return *symmetry_;
}

std::vector<int> StudioSession::vertices_near(const glm::dvec3& centre, double radius) const {
  std::vector<int> vertices;
  for (size_t v = 0; v < pipeline().mesh.positions.size(); ++v)
    if (glm::distance(pipeline().mesh.positions[v], centre) <= radius) vertices.push_back(static_cast<int>(v));
  return vertices;
}

std::vector<glm::dvec3> StudioSession::loop_positions(const BoundarySpec& boundary) const {
  std::vector<glm::dvec3> loop;
  for (const auto& name : boundary.markers) loop.push_back(marker_positions_[stack_.scene().marker_index(name)]);
  return loop;
}

const std::vector<bool>& StudioSession::region() {
  std::pair<unsigned long, unsigned long> key{stack_.revision(), stages_.mesh_revision()};
  if (region_key_ != key) {
    region_ = region_mask(stack_.scene(), pipeline().mesh.positions.size());
    region_key_ = key;
  }
  return region_;
}

Command StudioSession::region_stroke(const std::vector<int>& stroke, bool remove) {
  if (!stack_.scene().region.empty()) return {"paint_region", json({{remove ? "remove" : "add", stroke}}).dump()};
  std::vector<bool> in(pipeline().mesh.positions.size(), remove);
  for (int v : stroke) in[v] = !remove;
  std::vector<int> vertices;
  for (size_t v = 0; v < in.size(); ++v)
    if (in[v]) vertices.push_back(static_cast<int>(v));
  return {"set_region", json({{"vertices", vertices}}).dump()};
}

namespace {

// The unit that gives the clicked face the template's size, as a multiple of the scene's own base unit
// (`scale`: the template-to-mesh similarity's); nullopt where the scene's unit is within 1.5× of it or
// either unit is unknown.
std::optional<std::string> units_from_landmarks(const std::string& template_units, const std::string& scene_units,
                                                double scale) {
  const auto template_mm = millimetres_per_unit(template_units), scene_mm = millimetres_per_unit(scene_units);
  if (!template_mm || !scene_mm || !(scale > 0.0) || !std::isfinite(scale)) return std::nullopt;
  const double implied_mm = *template_mm / scale;
  if (implied_mm < 1.5 * *scene_mm && implied_mm > *scene_mm / 1.5) return std::nullopt;
  const std::string_view base = base_unit(scene_units);
  return scaled_unit(implied_mm / *millimetres_per_unit(base), base);
}

}  // namespace

Expected<std::string> StudioSession::place_template(const CommandArguments& a) {
  // The template: a scene file with its mesh, or the default scene's layout on the procedural head.
  Scene template_scene;
  Mesh template_mesh;
  std::string template_name = a.text_or("template", "");
  if (template_name.empty()) {
    template_scene = default_template().scene;
    template_mesh = default_template().mesh;
    template_name = "the default layout";
  } else {
    auto loaded = load_scene(stack_.scene().resolve(template_name));
    if (!loaded) return loaded.error();
    template_scene = std::move(*loaded);
    auto mesh = load_mesh(template_scene.resolve(template_scene.mesh));
    if (!mesh) return Error{fmt::format("{}: mesh: {}", template_scene.path.string(), mesh.error().message)};
    template_mesh = std::move(*mesh);
  }
  TriangleBvh template_bvh(template_mesh);
  auto placed = place_markers(template_scene, template_mesh, template_bvh);
  if (!placed) return placed.error();
  std::vector<std::string> landmarks = template_landmarks(template_scene);
  std::vector<glm::dvec3> clicked = a.points("landmarks");
  if (landmarks.size() < 4)
    a.fail(fmt::format("{} has too few landmark markers ({})", template_name, landmarks.size()));
  if (clicked.size() != landmarks.size())
    a.fail(fmt::format("{} landmarks given; {} needs {} ({})", clicked.size(), template_name, landmarks.size(),
                       fmt::join(landmarks, ", ")));
  std::vector<glm::dvec3> from;
  for (const auto& name : landmarks) from.push_back(placed->positions[template_scene.marker_index(name)]);
  TemplateFitOptions options;
  options.smoothness = a.number_or("smoothness", options.smoothness);
  auto fit = fit_template(from, clicked, placed->positions, options);
  if (!fit) return Error{"place_template: " + fit.error().message};
  // The template goes on the piece the landmarks were clicked on (the skin), and so does the region.
  if (auto loaded = load_scene_mesh(); !loaded) return loaded.error();
  const Skin skin = skin_near(pipeline(), mesh_check_.piece_of, clicked);
  std::vector<glm::dvec3> on_surface = project_onto_surface(*skin.surface.bvh, fit->markers);
  json markers = json::array(), boundaries = json::array(), pairs = json::array();
  for (size_t m = 0; m < on_surface.size(); ++m)
    markers.push_back(
        {{"name", template_scene.markers[m].name}, {"position", {on_surface[m].x, on_surface[m].y, on_surface[m].z}}});
  for (const auto& boundary : template_scene.boundaries)
    boundaries.push_back({{"name", boundary.name}, {"kind", to_string(boundary.kind)}, {"markers", boundary.markers}});
  for (const auto& pair : template_scene.mirror_pairs) pairs.push_back({pair[0], pair[1]});
  json arguments = {{"markers", markers}, {"boundaries", boundaries}, {"pairs", pairs}};
  // A scene without a region gets the mesh inside the template's mask, in the same step.
  if (stack_.scene().region.empty()) {
    auto placed_scene = apply_command(stack_.scene(), {"place_markers", arguments.dump()});
    if (!placed_scene) return placed_scene.error();
    if (auto topology = build_scene_topology(*placed_scene, pipeline().mesh, *pipeline().bvh)) {
      std::vector<int> inside = vertices_inside_mask(*placed_scene, pipeline().mesh, *topology);
      std::erase_if(inside, [&](int v) { return mesh_check_.piece_of[v] != skin.piece; });
      arguments["region"] = inside;
    }
  }
  Command command{"place_markers", arguments.dump()};
  auto placed_scene = apply_command(stack_.scene(), command);
  if (!placed_scene) return placed_scene.error();
  // The region ends at the template's mask: the shell's field fades beyond it instead of stopping there.
  if (placed_scene->deformer.fade == 0.0) placed_scene->deformer.fade = template_fade;
  // The template's face is a person's size: where the mesh's size says nothing of its unit, or the unit
  // was never confirmed, the landmarks set it.
  std::string scale_note;
  if (auto units = units_from_landmarks(template_scene.units, placed_scene->units, fit->similarity.scale)) {
    if (units_unconfirmed_ || !mesh_check_.units.plausible) {
      scale_note = fmt::format(
          "; the landmarks make this face a person's size with one mesh unit {}, so the "
          "scene's units are now '{}' (set_units changes them)",
          *units, *units);
      placed_scene->units = *units;
      units_unconfirmed_ = false;
    } else {
      scale_note = fmt::format(
          "; the landmarks make this face a person's size with one mesh unit {}, not 1 {} "
          "(set_units {{\"units\": \"{}\"}} if the mesh is at no standard scale)",
          *units, placed_scene->units, *units);
    }
  }
  stack_.replace(command, std::move(*placed_scene));
  template_review_.clear();
  for (size_t m = 0; m < on_surface.size(); ++m)
    template_review_.emplace_back(template_scene.markers[m].name, glm::distance(on_surface[m], fit->markers[m]));
  std::stable_sort(template_review_.begin(), template_review_.end(),
                   [](const auto& x, const auto& y) { return x.second > y.second; });
  return fmt::format(
      "placed {} markers and {} boundaries of {} (landmarks {} RMS after the similarity, {:.3g} after the "
      "fit){}",
      on_surface.size(), template_scene.boundaries.size(), template_name,
      length_text(fit->landmark_rms_similarity, stack_.scene().units), fit->landmark_rms, scale_note);
}

Expected<std::string> StudioSession::cut_opening(const CommandArguments& a) {
  update();
  const Scene& scene = stack_.scene();
  std::string name = a.text("boundary");
  const BoundarySpec* boundary = nullptr;
  for (const auto& b : scene.boundaries)
    if (b.name == name) boundary = &b;
  if (!boundary) a.fail(fmt::format("no boundary named '{}'", name));
  if (boundary->kind != BoundaryKind::mouth && boundary->kind != BoundaryKind::eye)
    a.fail(fmt::format("boundary '{}' is a {} loop: only mouth and eye loops are cut open", name,
                       to_string(boundary->kind)));
  if (marker_error_) return *marker_error_;
  auto cut = facewarp::cut_opening(pipeline().mesh, loop_positions(*boundary));
  if (!cut) return Error{fmt::format("cut_opening: boundary '{}': {}", name, cut.error().message)};
  std::filesystem::path mesh_path = scene.resolve(scene.mesh);
  std::filesystem::path out = a.has("path") ? scene.resolve(a.text("path"))
                                            : mesh_path.parent_path() / (mesh_file_stem(mesh_path) + "_open.obj");
  if (auto saved = save_obj(out, cut->mesh); !saved) return saved.error();
  json arguments = {{"path", relative_to_scene(scene, out)}};
  if (!scene.region.empty()) {
    // The copies bind where their originals do.
    const std::vector<bool>& in = region();
    std::vector<int> vertices;
    for (size_t v = 0; v < in.size(); ++v)
      if (in[v]) vertices.push_back(static_cast<int>(v));
    for (size_t k = 0; k < cut->duplicated_from.size(); ++k)
      if (in[cut->duplicated_from[k]]) vertices.push_back(static_cast<int>(in.size() + k));
    arguments["region"] = vertices;
  }
  if (auto ran = stack_.run({"set_mesh", arguments.dump()}); !ran) return ran.error();
  update();
  return fmt::format("cut boundary '{}' open along {} vertices ({} new vertices appended): {}", name,
                     cut->cut_path.size(), cut->duplicated_from.size(), out.string());
}

Expected<std::string> StudioSession::attach_take(const CommandArguments& a) {
  std::filesystem::path path = a.text("path");
  std::string format = take_format(path);
  if (format.empty()) a.fail(fmt::format("'{}' is not a TRC, C3D or CSV take", path.string()));
  std::filesystem::path absolute = stack_.scene().resolve(path.string());
  auto take = load_take(absolute, format);
  if (!take) return take.error();
  update();
  if (marker_positions_.empty())
    return marker_error_ ? *marker_error_ : Error{"attach_take: the scene's markers are not placed on the mesh"};
  const Scene& scene = stack_.scene();
  // An inline table was made for the take the scene had, and a new take is matched afresh; a table file is
  // the marker set's, and holds for every take of it.
  Scene fresh = scene;
  if (fresh.resolve(fresh.animation) != absolute && fresh.animation_options.names_file.empty())
    fresh.animation_options.names.clear();
  auto matched = match_take(fresh, *take, marker_positions_);
  if (!matched) return Error{absolute.string() + ": " + matched.error().message};
  take_match_ = *matched;
  const NameTable table = matched->name_table();
  json names = json::array();
  for (const auto& [take_name, scene_name] : table) names.push_back({take_name, scene_name});
  // The table file stays when every pair is its own.
  const bool file_holds =
      !scene.animation_options.names_file.empty() && std::all_of(table.begin(), table.end(), [&](const auto& pair) {
        return std::find(fresh.animation_options.names.begin(), fresh.animation_options.names.end(), pair) !=
               fresh.animation_options.names.end();
      });
  json arguments = {{format, relative_to_scene(scene, absolute)}};
  arguments["names"] = file_holds ? json(scene.animation_options.names_file) : names;
  // Markers paired by place are another face's: retargeting carries their motion onto this one.
  const bool by_place = matched->paired > matched->by_name;
  const bool retarget = a.has("retarget") ? a.flag("retarget") : (scene.animation_options.retarget || by_place);
  if (retarget && by_place) {
    // The pairs are only near each other: a map that interpolated them would carry each pair's offset into
    // the motion. Smoothed, in the RBF's cubic units (λ scales with the layout's size cubed).
    arguments["retarget"] = {{"regularization", by_place_smoothing * std::pow(matched->layout_size, 3.0)}};
  } else {
    arguments["retarget"] = retarget;
  }
  const bool stabilise = a.has("stabilise") ? a.flag("stabilise") : scene.animation_options.stabilise.has_value();
  if (stabilise && !matched->stable_markers.empty())
    arguments["stabilise"] = {{"markers", matched->stable_markers}};
  else
    arguments["stabilise"] = stabilise;
  if (auto ran = stack_.run({"set_animation", arguments.dump()}); !ran) return ran.error();
  if (auto loaded = load_animation(); !loaded) return loaded.error();
  const int completed = static_cast<int>(std::count(animation_->source.begin(), animation_->source.end(), -1));
  return fmt::format("take {}: {}; {} scene markers {}{}", path.filename().string(), matched->summary(scene.units),
                     completed, retarget ? "completed by retargeting" : "not driven", animation_warnings());
}

Expected<TakeMatch> StudioSession::match_scene_take(const std::string& action) {
  const Scene& scene = stack_.scene();
  if (scene.animation.empty()) return Error{action + ": the scene has no take (attach_take first)"};
  auto take = load_take(scene.resolve(scene.animation), scene.animation_format);
  if (!take) return take.error();
  update();
  if (marker_positions_.empty())
    return marker_error_ ? *marker_error_ : Error{action + ": the scene's markers are not placed on the mesh"};
  if (auto loaded = load_scene_mesh(); !loaded) return loaded.error();
  auto matched = match_take(scene, *take, marker_positions_);
  if (!matched) return Error{action + ": " + matched.error().message};
  return matched;
}

TakePlacement StudioSession::take_on_skin(const TakeMatch& matched) {
  return place_take_on_surface(matched, *skin_near(pipeline(), mesh_check_.piece_of, marker_positions_).surface.bvh);
}

Expected<std::string> StudioSession::markers_from_take() {
  auto matched = match_scene_take("markers_from_take");
  if (!matched) return matched.error();
  const Scene& scene = stack_.scene();
  const TakePlacement placement = take_on_skin(*matched);
  const std::vector<glm::dvec3>& places = placement.places;
  Scene moved = scene;
  std::vector<std::string> added;
  int relocated = 0;
  double moved_sum = 0.0;
  // The loops (mask, mouth, eyes) keep their shape: a loop marker moves only where its take marker is close
  // to it; otherwise the take marker becomes a marker of its own beside the loop, which the field
  // completes.
  std::set<std::string> in_loops;
  for (const auto& boundary : scene.boundaries)
    if (boundary.kind != BoundaryKind::midline) in_loops.insert(boundary.markers.begin(), boundary.markers.end());
  const double loop_tolerance = 0.3 * matched->max_distance;
  int kept_loops = 0;
  for (size_t m = 0; m < matched->rows.size(); ++m) {
    const TakeMatchRow& row = matched->rows[m];
    if (!row.measured) continue;
    const glm::dvec3 at = places[m];
    if (!row.scene.empty()) {
      const double shift = glm::distance(marker_positions_[static_cast<size_t>(scene.marker_index(row.scene))], at);
      if (!in_loops.count(row.scene) || shift <= loop_tolerance) {
        MarkerSpec& marker = moved.markers[static_cast<size_t>(moved.marker_index(row.scene))];
        moved_sum += shift;
        marker.position = at;
        marker.vertex = -1;
        ++relocated;
        continue;
      }
      ++kept_loops;
    }
    const std::string name = unused_marker_name(moved, row.take);
    MarkerSpec marker;
    marker.name = name;
    marker.position = at;
    moved.markers.push_back(marker);
    auto& table = moved.animation_options.names;
    const size_t entries = table.size();
    std::erase_if(table, [&](const auto& entry) { return entry[0] == row.take; });
    if (name != row.take) table.push_back({row.take, name});
    if (table.size() != entries || name != row.take) moved.animation_options.names_file.clear();
    added.push_back(name);
  }
  stack_.replace({"markers_from_take", "{}"}, std::move(moved));
  take_match_.reset();
  if (auto loaded = load_animation(); !loaded) return loaded.error();
  return fmt::format(
      "the take's layout on this head ({}: {} off the skin once turned and scaled): {} scene markers moved to "
      "their take markers' places ({} on average){}{}",
      placement.own_face ? "a capture of this face, each marker where it was"
                         : "another performer's face, carried by the alignment to the scene's markers",
      length_text(placement.residual, scene.units), relocated,
      length_text(relocated ? moved_sum / relocated : 0.0, scene.units),
      added.empty() ? std::string() : fmt::format(", {} added: {}", added.size(), fmt::join(added, ", ")),
      kept_loops ? fmt::format(" ({} beside loop markers, which keep their places)", kept_loops) : std::string());
}

Expected<std::vector<StudioSession::TakeTableRow>> StudioSession::take_table() {
  const Scene& scene = stack_.scene();
  if (scene.animation.empty()) return Error{"the scene has no take"};
  if (take_table_ && take_table_revision_ == stack_.revision()) return *take_table_;
  const std::filesystem::path path = scene.resolve(scene.animation);
  if (!take_file_ || take_file_path_ != path) {
    take_file_ = load_take(path, scene.animation_format);
    take_file_path_ = path;
  }
  take_table_revision_ = stack_.revision();
  take_table_ = [&]() -> Expected<std::vector<TakeTableRow>> {
    if (!*take_file_) return take_file_->error();
    const MarkerTake& take = **take_file_;
    auto sources = take_sources(scene, take.names, path);
    if (!sources) return sources.error();
    std::vector<TakeTableRow> rows;
    for (const auto& name : take.names) rows.push_back({name, "", std::numeric_limits<double>::quiet_NaN()});
    update();
    std::optional<TakeMatch> aligned;
    if (!marker_positions_.empty())
      if (auto matched = match_take(scene, take, marker_positions_)) aligned = std::move(*matched);
    for (size_t s = 0; s < sources->source.size(); ++s) {
      const int t = sources->source[s];
      if (t < 0) continue;
      rows[static_cast<size_t>(t)].scene = scene.markers[s].name;
      if (aligned && is_measured(aligned->aligned[static_cast<size_t>(t)]))
        rows[static_cast<size_t>(t)].distance =
            glm::distance(aligned->aligned[static_cast<size_t>(t)], marker_positions_[s]);
    }
    return rows;
  }();
  return *take_table_;
}

Expected<std::string> StudioSession::save_take_names(const CommandArguments& a) {
  const Scene& scene = stack_.scene();
  if (scene.animation.empty()) return Error{"save_name_table: the scene has no take"};
  const std::string path = a.text("path");
  if (auto saved = save_name_table(scene.resolve(path), scene.animation_options.names); !saved) return saved.error();
  json arguments = {{scene.animation_format, scene.animation}, {"names", path}};
  if (auto ran = stack_.run({"set_animation", arguments.dump()}); !ran) return ran.error();
  return fmt::format("name table ({} entries) saved to {}; the scene names it", scene.animation_options.names.size(),
                     path);
}

Expected<std::string> StudioSession::add_take_markers() {
  auto matched = match_scene_take("add_take_markers");
  if (!matched) return matched.error();
  const Scene& scene = stack_.scene();
  const TakePlacement placement = take_on_skin(*matched);
  std::vector<glm::dvec3> places;
  std::vector<std::string> names;
  for (size_t m = 0; m < matched->rows.size(); ++m) {
    const TakeMatchRow& row = matched->rows[m];
    if (!row.scene.empty() || !row.measured) continue;
    places.push_back(placement.places[m]);
    names.push_back(row.take);
  }
  if (places.empty()) return std::string("add_take_markers: every take marker drives a scene marker already");
  json markers = json::array();
  for (size_t k = 0; k < places.size(); ++k) {
    // A take marker drives the scene marker of its own name; a name the scene uses already gets a suffix
    // and a name table entry.
    const std::string name = unused_marker_name(scene, names[k]);
    markers.push_back({{"name", name}, {"position", {places[k].x, places[k].y, places[k].z}}, {"take", names[k]}});
  }
  if (auto ran = stack_.run({"add_markers", json({{"markers", markers}}).dump()}); !ran) return ran.error();
  take_match_.reset();
  if (auto loaded = load_animation(); !loaded) return loaded.error();
  std::vector<std::string> added;
  for (const auto& marker : markers) added.push_back(marker["name"].get<std::string>());
  return fmt::format("added {} scene markers where the take's unpaired markers are: {}{}", added.size(),
                     fmt::join(added, ", "), animation_warnings());
}

Expected<std::string> StudioSession::region_from_mask() {
  update();
  if (!has_topology()) return stage_error_ ? *stage_error_ : Error{"region_from_mask: no control topology"};
  const Scene& scene = pipeline().scene;
  std::vector<int> inside = vertices_inside_mask(scene, pipeline().mesh, pipeline().topology);
  auto mask = std::find_if(scene.boundaries.begin(), scene.boundaries.end(),
                           [](const BoundarySpec& b) { return b.kind == BoundaryKind::mask; });
  if (mask == scene.boundaries.end()) return Error{"region_from_mask: the scene has no mask boundary"};
  if (inside.empty()) return Error{"region_from_mask: no vertex lies inside the mask loop"};
  if (auto ran = stack_.run({"set_region", json({{"vertices", inside}}).dump()}); !ran) return ran.error();
  return fmt::format("region: {} of {} vertices, inside boundary '{}'", inside.size(), pipeline().mesh.positions.size(),
                     mask->name);
}

Expected<std::string> StudioSession::suggest_scene_pieces() {
  update();
  if (!has_topology()) return stage_error_ ? *stage_error_ : Error{"suggest_pieces: no control topology"};
  const PieceSuggestion suggestion = suggest_pieces(pipeline().scene, pipeline().mesh, pipeline().topology);
  Scene suggested = pipeline().scene;
  suggested.motions = suggestion.motions;
  suggested.pieces = suggestion.pieces;
  json document = json::parse(scene_json(suggested));
  json arguments = {{"motions", document.value("motions", json::array())},
                    {"pieces", document.value("pieces", json::array())}};
  if (auto ran = stack_.run({"set_pieces", arguments.dump()}); !ran) return ran.error();
  if (suggestion.reasons.empty()) return std::string("pieces: every piece is the skin's; nothing to suggest");
  return fmt::format("pieces suggested:\n  {}", fmt::join(suggestion.reasons, "\n  "));
}

Expected<std::string> StudioSession::paint(const CommandArguments& a) {
  double radius = a.number("radius");
  if (radius <= 0.0) a.fail("\"radius\" must be positive");
  std::vector<int> stroke = vertices_near(a.point("centre"), radius);
  bool remove = a.flag_or("remove", false);
  if (stroke.empty()) return std::string("paint: no vertex within the brush");
  if (auto ran = stack_.run(region_stroke(stroke, remove)); !ran) return ran.error();
  return fmt::format("{} {} vertices {} the region", remove ? "removed" : "added", stroke.size(),
                     remove ? "from" : "to");
}

Expected<std::string> StudioSession::run(const Command& command, const Host& host) {
  if (is_scene_command(command.name)) {
    if (auto ran = stack_.run(command); !ran) return ran.error();
    if (command.name == "set_units") units_unconfirmed_ = false;
    return command.describe();
  }
  const CommandInfo* info = nullptr;
  for (const auto& action : session_actions())
    if (action.name == command.name) info = &action;
  if (!info) {
    if (host) return host(command);
    return Error{fmt::format("unknown command '{}'", command.name)};
  }
  return run_with_arguments(command, [&](const CommandArguments& a) -> Expected<std::string> {
    a.check_keys(info->arguments);
    const std::string& name = command.name;
    if (name == "undo") return std::string(stack_.undo() ? "undone" : "nothing to undo");
    if (name == "redo") return std::string(stack_.redo() ? "redone" : "nothing to redo");
    if (name == "rebuild_topology" || name == "bind") {
      update(name == "bind");
      if (stage_error_) return *stage_error_;
      const auto& t = pipeline().topology.topology;
      if (name == "rebuild_topology")
        return fmt::format("topology: {} markers, {} inserted points, {} triangles", t.marker_count, t.steiner.size(),
                           t.triangles.size());
      const auto& counts = pipeline().binding->binding.counts;
      return fmt::format("bound in {:.0f} ms: {} bound, {} outside, {} singular, {} rigid", 1000.0 * last_bind_seconds_,
                         counts[0], counts[1], counts[2], counts[3]);
    }
    if (name == "load_animation") {
      if (auto loaded = load_animation(); !loaded) return loaded.error();
      return fmt::format("take: {} frames at {} Hz{}", animation_->frame_count(), animation_->take.rate,
                         animation_warnings());
    }
    if (name == "set_frame") {
      if (auto loaded = load_animation(); !loaded) return loaded.error();
      set_frame(a.integer("frame"));
      return fmt::format("frame {}", frame_);
    }
    if (name == "save") {
      if (auto saved = save(a.text_or("path", "")); !saved) return saved.error();
      return std::string("saved ") + stack_.scene().path.string();
    }
    if (name == "export_obj") {
      auto mesh = deformed_mesh();
      if (!mesh) return mesh.error();
      if (auto saved = save_obj(a.text("path"), *mesh); !saved) return saved.error();
      return std::string("exported ") + a.text("path");
    }
    if (name == "place_template") return place_template(a);
    if (name == "cut_opening") return cut_opening(a);
    if (name == "attach_take") return attach_take(a);
    if (name == "add_take_markers") return add_take_markers();
    if (name == "markers_from_take") return markers_from_take();
    if (name == "save_name_table") return save_take_names(a);
    if (name == "region_from_mask") return region_from_mask();
    if (name == "suggest_pieces") return suggest_scene_pieces();
    return paint(a);
  });
}

Expected<int> StudioSession::run_script(const std::filesystem::path& script, const Host& host) {
  auto text = read_file(script);
  if (!text) return text.error();
  std::istringstream lines(*text);
  std::string line;
  int number = 0, ran = 0;
  while (std::getline(lines, line)) {
    ++number;
    size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    size_t end = line.find_last_not_of(" \t\r");
    std::string content = line.substr(start, end - start + 1);
    size_t space = content.find_first_of(" \t");
    Command command{content.substr(0, space), space == std::string::npos ? "{}" : content.substr(space + 1)};
    auto result = run(command, host);
    if (!result) return Error{fmt::format("{}:{}: {}", script.string(), number, result.error().message)};
    ++ran;
  }
  return ran;
}

}  // namespace facewarp
