// The GLSL sources of gpu/shaders, embedded in the program at build time.
#pragma once

#include <string_view>
#include <vector>

namespace facewarp {

struct ShaderSource {
  std::string_view name;  // file name, e.g. "deform.vert"
  std::string_view text;
};

const std::vector<ShaderSource>& shader_sources();

}  // namespace facewarp
