// The animation stage of a scene: its take read, matched to the scene's markers by name, converted
// to the scene's units, gaps filled (and reported), ready to drive a deformer frame by frame.
#pragma once

#include <string>
#include <vector>

#include "app/scene.h"
#include "geometry/trc.h"

namespace facewarp {

struct SceneAnimation {
  MarkerTake take;                  // in scene units, one column per scene marker in scene order
  std::vector<FilledGap> filled;    // what gap filling did, by scene marker index
  std::vector<std::string> unused;  // take markers that no scene marker names
  int frame_count() const { return static_cast<int>(take.frames.size()); }
};

// Fails when the scene has no animation, the file cannot be read, a scene marker is missing from the
// take (all missing names listed) or never has a valid sample.
Expected<SceneAnimation> load_scene_animation(const Scene& scene);

// Human-readable lines describing the filled gaps ("marker 'x': frames 10-14 interpolated").
std::vector<std::string> describe_gaps(const SceneAnimation& animation, const Scene& scene);

}  // namespace facewarp
