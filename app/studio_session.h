// What the studio works on, without any window: the scene under the command stack, its pipeline
// stages kept up to date with it (an edit rebuilds only the stages it invalidates: markers and
// boundaries → topology onwards, edge offsets → surface onwards, the region → binding), the take and
// its current frame, saving (atomic), autosave and recovery. Scripts run here too: each line is a scene
// command or one of the session's actions (docs/studio.md).
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "geometry/deformer.h"

namespace facewarp {

class StudioSession {
 public:
  static Expected<std::unique_ptr<StudioSession>> open(const std::filesystem::path& scene_path);

  CommandStack& stack() { return stack_; }
  const Scene& scene() const { return stack_.scene(); }

  // Brings topology and surface up to date with the scene, and the binding too once it has been asked
  // for (`with_binding`): from then on every update keeps it current. The error of the first stage that
  // fails is kept; later stages are then absent.
  void update(bool with_binding = false);
  const ScenePipeline& pipeline() const { return pipeline_; }
  const std::optional<Error>& stage_error() const { return stage_error_; }
  bool has_topology() const { return topology_key_.has_value(); }
  bool has_surface() const { return pipeline_.surface.has_value(); }
  bool has_binding() const { return pipeline_.binding.has_value(); }
  // Counts rebuilds of the binding (for caches of GPU data that follow it).
  unsigned long binding_revision() const { return binding_revision_; }
  double last_bind_seconds() const { return last_bind_seconds_; }
  // Share of the vertices the running (or last) bind has done, 0..1; safe to read from another thread.
  double bind_progress() const;
  // Vertices the last bind projected anew (the others kept their earlier result).
  int last_projected_vertices() const { return pipeline_.binding ? pipeline_.binding->binding.projected_vertices : 0; }

  // The scene's take (loaded on demand) and the markers at a frame; the rest pose without a take.
  Expected<bool> load_animation();
  const std::optional<SceneAnimation>& animation() const { return animation_; }
  int frame() const { return frame_; }
  void set_frame(int frame);
  std::vector<glm::dvec3> frame_markers() const;
  // The mesh deformed at the current frame on the CPU (needs the binding).
  Expected<Mesh> deformed_mesh();

  Expected<bool> save(const std::filesystem::path& path = {});  // empty: the scene's own path
  bool dirty() const { return saved_revision_ != stack_.revision(); }
  // Beside the scene: SCENE.autosave.json, written by autosave() and removed by save().
  std::filesystem::path autosave_path() const;
  Expected<bool> autosave();

  // Runs a scene command (one undo step) or an action: rebuild_topology, bind, load_animation,
  // set_frame {"frame": n}, save {"path": p}?, export_obj {"path": p}, undo, redo. Unknown names go to
  // `host` (the studio's own actions: screenshot, play, select …) when given. Returns what happened,
  // as a line for the log.
  using Host = std::function<Expected<std::string>(const Command&)>;
  Expected<std::string> run(const Command& command, const Host& host = {});
  // One command per line: `name` or `name {json arguments}`; blank lines and lines starting with #
  // are skipped. Stops at the first failure, naming the file and line.
  Expected<int> run_script(const std::filesystem::path& script, const Host& host = {});

 private:
  StudioSession(Scene scene) : stack_(std::move(scene)) {}

  CommandStack stack_;
  ScenePipeline pipeline_;
  std::optional<std::string> topology_key_, surface_key_, binding_key_;
  std::optional<Error> stage_error_;
  unsigned long binding_revision_ = 0, saved_revision_ = 0;
  double last_bind_seconds_ = 0.0;
  std::optional<Binding> reuse_binding_;
  std::optional<ControlSurface> reuse_surface_;
  bool keep_bound_ = false;
  unsigned long updated_revision_ = ~0ul;
  std::atomic<int> bind_progress_{0};
  std::optional<SceneAnimation> animation_;
  std::string animation_key_;
  int frame_ = 0;
  std::unique_ptr<Deformer> deformer_;
  unsigned long deformer_revision_ = ~0ul;
};

}  // namespace facewarp
