// What the studio works on, without any window: the scene under the command stack, its pipeline
// stages kept up to date with it (an edit rebuilds only the stages it invalidates: the mesh → all;
// markers and boundaries → topology onwards, edge offsets → surface onwards, the region → binding),
// the markers placed on the mesh whatever the state of the topology, the take and its current frame,
// saving (atomic), autosave and recovery, and the set-up of a new face from a bare mesh (units,
// pieces, openings, a marker template from landmarks, the region, the take's name table). Scripts run
// here too: each line is a scene command or one of the session's actions (docs/studio.md).
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>

#include "app/command_arguments.h"
#include "app/commands.h"
#include "app/live_stream.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_wrinkles.h"
#include "app/take_matching.h"
#include "geometry/mesh_deformer.h"
#include "geometry/mesh_setup.h"
#include "geometry/symmetry.h"

namespace facewarp {

// What import found in a mesh: its units, the UV-seam duplicates welded for binding, its pieces.
struct MeshCheck {
  UnitsGuess units;
  int welded_duplicates = 0;
  std::vector<MeshPiece> pieces;  // largest first
  std::vector<int> piece_of;      // per file vertex: its piece, -1 for a vertex of no triangle
  // The mesh file's named groups (OBJ objects, groups, materials) and their vertices, in file order, and
  // per piece the groups (indices) that hold some of its vertices.
  std::vector<VertexGroup> groups;
  std::vector<std::vector<int>> groups_of_piece;
  // The groups (indices) by their vertices: names of the same vertices (an object and its one material)
  // together, each set in file order, the sets in the order of their first names.
  std::vector<std::vector<int>> group_sets;
};

// The session's actions (not undoable themselves; those that edit the scene do it through scene
// commands), as documented.
const std::vector<CommandInfo>& session_actions();

// The default template: the default scene's layout on the procedural head (made once, then shared).
struct TemplateHead {
  Scene scene;
  Mesh mesh;
};
const TemplateHead& default_template();

// Whether the mesh has an opening inside a mouth or eye loop (Setup panel, cut_opening).
struct OpeningCheck {
  std::string boundary;
  bool open = false;
};

// Landmarks a template is placed from, in the order they are asked for (those of the template's
// markers that it has, of: eye corners, nose tip, mouth corners, chin, mid-forehead; the forehead
// keeps the smooth fit from carrying the jaw's proportions over the brow).
std::vector<std::string> template_landmarks(const Scene& template_scene);
// The shell's fade (DeformerSpec::fade) a scene gets when a template is placed on it: its region ends at
// the template's mask, on the jaw line, and the skin below moves with the jaw (docs/ACCURACY.md).
constexpr double template_fade = 0.3;
// The retargeting map's smoothing (λ over the take layout's size cubed) when attach_take pairs markers by
// place (docs/ACCURACY.md).
constexpr double by_place_smoothing = 0.05;

class StudioSession {
 public:
  // A scene file, or a mesh (OBJ, PLY, OFF, STL, optionally .gz): a new scene of that mesh with no
  // markers, beside it as MESH.json (not written until saved), units guessed (see mesh_check()).
  static Expected<std::unique_ptr<StudioSession>> open(const std::filesystem::path& path);
  // True for a session opened from a bare mesh until its units are confirmed (set_units).
  bool units_unconfirmed() const { return units_unconfirmed_; }
  const MeshCheck& mesh_check() const { return mesh_check_; }
  // After place_template: the template's markers by how far the fit left them off the surface
  // (farthest first; projecting them moved them that far), the ones to review first.
  const std::vector<std::pair<std::string, double>>& template_review() const { return template_review_; }
  // After attach_take: how the take's markers were paired with the scene's (by name and by place); none
  // once the markers change.
  const std::optional<TakeMatch>& take_match() const { return take_match_; }
  // The mapping editor's rows: every marker of the scene's take file (read whether or not the take loads)
  // with the scene marker it drives (by the table or an equal name; empty: none) and how far apart the two
  // are once the take's layout is aligned to the scene's (NaN where not measured). Kept until the scene
  // changes; fails when the take cannot be read.
  struct TakeTableRow {
    std::string take, scene;
    double distance = 0.0;
  };
  Expected<std::vector<TakeTableRow>> take_table();
  // Every complete mouth and eye loop of the scene, in order, with whether the mesh is open inside it
  // (recomputed when the mesh, the markers or the boundaries change).
  const std::vector<OpeningCheck>& opening_checks();

  CommandStack& stack() { return stack_; }
  const Scene& scene() const { return stack_.scene(); }

  // Brings topology and surface up to date with the scene, and the binding too once it has been asked
  // for (`with_binding`): from then on every update keeps it current. The error of the first stage that
  // fails is kept; later stages are then absent.
  void update(bool with_binding = false);
  const ScenePipeline& pipeline() const { return stages_.pipeline(); }
  const std::optional<Error>& stage_error() const { return stage_error_; }
  bool has_topology() const { return stages_.has_topology(); }
  // The scene's markers on the mesh (scene order), kept whether or not a topology can be built; empty
  // when they cannot be placed (marker_error() says why).
  const std::vector<glm::dvec3>& marker_positions() const { return marker_positions_; }
  // Where they are on the mesh (triangle and barycentric weights), in the same order.
  const std::vector<SurfacePoint>& marker_points() const { return marker_points_; }
  const std::optional<Error>& marker_error() const { return marker_error_; }
  // Boundaries left out of the topology because they are still being drawn (too few markers), as
  // messages.
  const std::vector<std::string>& notes() const { return notes_; }
  // The boundary being drawn in the studio (empty: none) is left out of the topology too, until the
  // drawing ends: a half-drawn loop closes across the face.
  void set_drawn_boundary(const std::string& name);
  bool has_surface() const { return pipeline().surface.has_value(); }
  bool has_binding() const { return pipeline().binding.has_value(); }
  // Counts rebuilds of the binding (for caches of GPU data that follow it).
  unsigned long binding_revision() const { return stages_.binding_revision(); }
  double last_bind_seconds() const { return last_bind_seconds_; }
  // Share of the vertices the running (or last) bind has done, 0..1; safe to read from another thread.
  double bind_progress() const;
  // Vertices the last bind projected anew (the others kept their earlier result).
  int last_projected_vertices() const {
    return pipeline().binding ? pipeline().binding->binding.projected_vertices : 0;
  }

  // The scene's take (loaded on demand) and the markers at a frame; the rest pose without a take.
  Expected<bool> load_animation();
  const std::optional<SceneAnimation>& animation() const { return animation_; }
  int frame() const { return frame_; }
  void set_frame(int frame);
  // The markers shown: the newest live frame's while listening (once one has come), else the take's at
  // the current frame, else the rest pose.
  std::vector<glm::dvec3> frame_markers() const;

  // A live stream driving the scene (app/live_stream.h): its frames go through the scene's name table,
  // units, axes, gap filling, stabilisation and retargeting as a take's would, against a neutral frame
  // (the stream's first frame, or the next one taken after take_live_neutral()).
  Expected<std::string> listen(const std::string& url);
  // A recording in progress is written first (its message, or why it could not be).
  std::string stop_listening();
  bool listening() const { return live_ != nullptr; }
  // Takes the newest frame that arrived (never waits): true when the shown markers changed. A frame that
  // cannot drive the scene (a scene marker with no sample in it or the neutral, too few markers to
  // retarget) keeps the last markers and says why in live_status().
  Expected<bool> update_live();
  void take_live_neutral() { live_neutral_.reset(); }
  // Recording the stream while it plays: every frame that arrives (drawn or not), written as a take to
  // `path` (any take format, by its extension; relative to the scene) when the recording stops.
  Expected<std::string> start_live_recording(const std::string& path);
  Expected<std::string> stop_live_recording();
  struct LiveStatus {
    std::string url;
    int port = 0;
    double rate = 0.0;             // frames received per second
    long frames = 0, skipped = 0;  // received; replaced by a newer one before shown
    long malformed = 0, out_of_order = 0, restarts = 0;
    std::vector<std::string> unknown_addresses;
    int neutral = -1;                                 // the neutral's frame number
    int shown = -1;                                   // the frame number shown
    std::vector<std::string> missing;                 // scene markers the shown frame had no sample of (gap-filled)
    std::vector<std::string> unused;                  // stream markers the scene does not use
    std::string problem;                              // why the newest frame could not drive the scene
    std::vector<std::string> warnings;                // the stream's markers do not fit the scene's (units, axes)
    std::string recording;                            // the take being recorded (empty: none)
    size_t recorded = 0;                              // its frames so far
    std::chrono::steady_clock::time_point arrived{};  // the shown frame's arrival
  };
  std::optional<LiveStatus> live_status() const;
  // The mesh deformed at the current frame on the CPU (needs the binding).
  Expected<Mesh> deformed_mesh();
  // The scene's deformer (remade when the binding or the scene's choice of deformer changes), deformed
  // to the current frame's markers; waits for the deformer to be made.
  Expected<MeshDeformer*> deform_frame();
  // The same deformer for a caller that must not wait (the viewport): a new one is made in the
  // background, from a copy of its inputs, and this returns null until it is ready (or the error that
  // making it gave). Not deformed.
  Expected<MeshDeformer*> ready_deformer();
  // Waits for a deformer being made in the background (a script's screenshot shows the finished state).
  void wait_for_deformer() {
    if (building_.valid()) building_.wait();
  }
  // Counts the deformers made, so that what is uploaded from one can tell when it is replaced.
  unsigned long deformer_generation() const { return deformer_generation_; }
  // The thin shell whose field is the skin strain for the deformer ready_deformer() last gave (the
  // deformer itself when it is the shell; WrinkleWarp); null before one is ready.
  const ShellDeformer* strain_field() const { return deformer_.shell(); }
  // Why there is none when the deformer is not the shell and no shell could be made (WrinkleWarp).
  const std::string& strain_warning() const { return deformer_.strain_warning; }

  Expected<bool> save(const std::filesystem::path& path = {});  // empty: the scene's own path
  // The scene differs from the file it was opened from or last saved to (a new scene always does).
  bool dirty() const { return !saved_scene_ || stack_.scene() != *saved_scene_; }
  // Beside the scene: SCENE.autosave.json, written by autosave() and removed by save() when this
  // session wrote it (another session's autosave is left for its recovery).
  std::filesystem::path autosave_path() const;
  // Writes the autosave when there are edits to keep (a new scene of a bare mesh with no edit made has
  // none, and writes nothing beside the mesh).
  Expected<bool> autosave();
  // Unsaved edits made in this session: what leaving must keep.
  bool has_edits_to_keep() const { return dirty() && stack_.revision() != opened_revision_; }

  // The plane the mesh is mirror-symmetric about (fitted once per mesh).
  const SymmetryPlane& symmetry_plane();
  // Mesh vertices within `radius` of `centre` (scene units), for the region brush.
  std::vector<int> vertices_near(const glm::dvec3& centre, double radius) const;
  // Per mesh vertex, whether it is in the scene's region (all when the scene names none); kept until
  // the scene or the mesh changes.
  const std::vector<bool>& region();
  // The scene command for a brush stroke over `stroke`'s vertices: paint_region, or set_region when
  // the region is every vertex (a removal then starts from all of them, an addition from none).
  Command region_stroke(const std::vector<int>& stroke, bool remove);

  // Runs a scene command (one undo step) or one of session_actions(). Unknown names go to `host` (the
  // studio's own actions: screenshot, play, select …) when given. Returns what happened, as a line for
  // the log.
  using Host = std::function<Expected<std::string>(const Command&)>;
  Expected<std::string> run(const Command& command, const Host& host = {});
  // One command per line: `name` or `name {json arguments}`; blank lines and lines starting with #
  // are skipped. Stops at the first failure, naming the file and line.
  Expected<int> run_script(const std::filesystem::path& script, const Host& host = {});

 private:
  // "; warning: …" for each of the loaded take's warnings (units, axes), for command messages.
  std::string animation_warnings() const;
  StudioSession(Scene scene) : stack_(std::move(scene)) {
    stack_.set_check([this](const Scene& before, const Scene& after) { return refused_on_mesh(before, after); });
  }
  // What a scene command's scene would not open with (a marker or region vertex the mesh lacks, a marker
  // far off it, a mesh that does not load), where the scene before it would: the reader's messages.
  std::optional<Error> refused_on_mesh(const Scene& before, const Scene& after) const;
  Expected<bool> load_scene_mesh();
  Expected<std::string> place_template(const CommandArguments& a);
  Expected<std::string> cut_opening(const CommandArguments& a);
  Expected<std::string> attach_take(const CommandArguments& a);
  Expected<std::string> add_take_markers();
  // The scene's take matched with its markers (for `action`'s messages).
  Expected<TakeMatch> match_scene_take(const std::string& action);
  // Where the matched take's markers are on this head (place_take_on_surface), on the skin the scene's
  // markers are on.
  TakePlacement take_on_skin(const TakeMatch& matched);
  Expected<std::string> markers_from_take();
  Expected<std::string> save_take_names(const CommandArguments& a);
  Expected<std::string> region_from_mask();
  Expected<std::string> suggest_scene_pieces();
  Expected<std::string> paint(const CommandArguments& a);
  // The positions of a boundary's markers on the mesh, in its order (needs marker_positions()).
  std::vector<glm::dvec3> loop_positions(const BoundarySpec& boundary) const;

  CommandStack stack_;
  StageCache stages_;
  unsigned long checked_mesh_revision_ = 0;  // the mesh mesh_check_ describes
  std::vector<glm::dvec3> marker_positions_;
  std::vector<SurfacePoint> marker_points_;
  std::optional<Error> marker_error_;
  std::vector<std::string> notes_;
  std::string drawn_boundary_;
  std::optional<std::vector<MarkerSpec>> placed_key_;
  MeshCheck mesh_check_;
  bool units_unconfirmed_ = false;
  std::optional<SymmetryPlane> symmetry_;
  std::vector<OpeningCheck> opening_checks_;
  std::vector<bool> region_;
  std::optional<std::pair<unsigned long, unsigned long>> region_key_;  // stack revision, mesh revision
  std::vector<std::pair<std::string, double>> template_review_;
  std::optional<TakeMatch> take_match_;
  // The take file the mapping editor reads, and its rows for a stack revision.
  std::filesystem::path take_file_path_;
  std::optional<Expected<MarkerTake>> take_file_;
  unsigned long take_table_revision_ = ~0ul;
  std::optional<Expected<std::vector<TakeTableRow>>> take_table_;
  unsigned long openings_revision_ = ~0ul;
  std::optional<Scene> saved_scene_;
  bool wrote_autosave_ = false;
  unsigned long autosaved_revision_ = ~0ul;  // the stack's revision the autosave file holds
  unsigned long opened_revision_ = 0;        // the stack's revision when the scene or mesh was opened
  std::optional<Error> stage_error_;
  double last_bind_seconds_ = 0.0;
  bool keep_bound_ = false;
  unsigned long updated_revision_ = ~0ul;
  std::atomic<int> bind_progress_{0};
  std::optional<SceneAnimation> animation_;
  std::optional<Scene> animation_key_;
  int frame_ = 0;
  std::shared_ptr<LiveInput> live_;
  std::optional<LiveFrame> live_neutral_;
  std::filesystem::path live_recording_;
  std::vector<glm::dvec3> live_markers_;
  LiveStatus live_status_;
  using DeformerResult = Expected<WrinkleWarp>;
  WrinkleWarp deformer_;
  unsigned long deformer_revision_ = ~0ul, deformer_generation_ = 0;
  DeformerSpec deformer_spec_;
  std::shared_ptr<const ExampleMeshes> deformer_examples_;  // the pipeline's examples it was made with
  // The build in the background and what it is for; builds for an older scene finish in `abandoned_`.
  std::future<DeformerResult> building_;
  unsigned long building_revision_ = ~0ul;
  DeformerSpec building_spec_;
  std::shared_ptr<const ExampleMeshes> building_examples_;
  std::optional<Error> building_error_;  // the last build's failure, for its revision and spec
  std::vector<std::future<DeformerResult>> abandoned_;
};

}  // namespace facewarp
