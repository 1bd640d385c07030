// The commands of the wrinkle tier: strain maps of a frame, normal maps from photographs (photometric
// stereo), training poses from expression meshes and the wrinkle model's fit.
#pragma once

#include <vector>

#include "app/cli.h"

namespace facewarp {

std::vector<CliCommand> wrinkle_commands();

}  // namespace facewarp
