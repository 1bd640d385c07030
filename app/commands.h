// The studio's command layer: every edit of a scene is a named command with JSON arguments, applied
// as a pure function (scene in, scene out) and kept on an undo stack. The panels, scripts and tests
// issue the same commands by name (docs/studio.md lists them), so a script replays what a rigger did.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "app/scene.h"
#include "geometry/expected.h"

namespace facewarp {

struct Command {
  std::string name;
  std::string arguments = "{}";  // a JSON object
  std::string describe() const;  // "name {arguments}", as a script line
};

struct CommandInfo {
  std::string name;
  std::string arguments;  // e.g. {"name": string, "position": [x, y, z]}
  std::string effect;
};
// Every scene-editing command, in the order of the documentation.
const std::vector<CommandInfo>& scene_commands();
bool is_scene_command(const std::string& name);

// The scene after the command, or an error naming the command and what is wrong (an unknown marker,
// a name already taken, a missing argument). Never changes `scene`.
Expected<Scene> apply_command(const Scene& scene, const Command& command);

// Undo and redo over whole scene states, so that undoing is exact. A drag previews commands (each
// replacing the last preview) and commits them as one step.
class CommandStack {
 public:
  explicit CommandStack(Scene scene) : scene_(std::move(scene)), committed_(scene_) {}

  const Scene& scene() const { return scene_; }
  // What a command's scene must pass besides the command's own checks (the session's: against the mesh);
  // a command whose scene it refuses fails with its error and changes nothing.
  using Check = std::function<std::optional<Error>(const Scene& before, const Scene& after)>;
  void set_check(Check check) { check_ = std::move(check); }
  Expected<bool> run(const Command& command);  // applies and records one step
  Expected<bool> preview(const Command& command);
  void commit();  // records the previewed state (if any) as one step, named by the last preview
  void cancel_preview();
  // Records a whole new scene as one step (recovering an autosave), labelled by `command`.
  void replace(const Command& command, Scene scene);
  bool undo();
  bool redo();
  bool can_undo() const { return position_ > 0; }
  bool can_redo() const { return position_ < steps_.size(); }

  struct Step {
    Command command;
    Scene before, after;
  };
  const std::vector<Step>& history() const { return steps_; }
  size_t position() const { return position_; }  // steps [0, position) are applied
  // Counts every change of scene() (run, preview, undo, redo), for caches that follow it.
  unsigned long revision() const { return revision_; }
  // Replaces the scene (after opening a file) and clears the history.
  void reset(Scene scene);

 private:
  Expected<Scene> checked(const Scene& before, const Command& command) const;
  Scene scene_, committed_;
  Check check_;
  std::optional<Command> previewing_;
  std::vector<Step> steps_;
  size_t position_ = 0;
  unsigned long revision_ = 0;
};

}  // namespace facewarp
