#version 430 core
// The borders of the deformed micro-patches, sampled at (patch, u, v) and evaluated on S'(t).
#include "bids.glsl"

layout(location = 0) in int a_patch;
layout(location = 1) in vec2 a_uv;
uniform mat4 model_view_projection;

void main() {
  gl_Position = model_view_projection * vec4(patch_sample(a_patch, false, a_uv.x, a_uv.y).position, 1.0);
  gl_Position.z -= 0.001 * gl_Position.w;
}
