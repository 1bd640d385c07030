// `facewarp wrinkles compare`: the wrinkle model judged by what the renderer shows. Ground-truth
// expression meshes are rendered as they are, and the GPU deformer warps the neutral to their markers
// with and without the wrinkle model; the mean angle between the rendered shading normals and the
// ground truth's over the pixels that show the face (triangles following S), side by side pictures.
#pragma once

#include <vector>

#include "app/cli.h"

namespace facewarp {

std::vector<CliCommand> wrinkle_compare_commands();

}  // namespace facewarp
