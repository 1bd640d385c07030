// `facewarp render`: a scene's take (or its rest pose) rendered frame by frame with the GPU deformer to PNG
// (and to video through ffmpeg).
#pragma once

#include <vector>

#include "app/cli.h"

namespace facewarp {

std::vector<CliCommand> render_commands();

}  // namespace facewarp
