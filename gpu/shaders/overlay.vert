#version 430 core
// Overlay points and lines at given positions (relative to the centre), pulled slightly towards the
// viewer so that they stay visible on the surface they lie on.
layout(location = 0) in vec3 a_position;
uniform mat4 model_view_projection;
uniform float point_size;

void main() {
  gl_Position = model_view_projection * vec4(a_position, 1.0);
  gl_Position.z -= 0.002 * gl_Position.w;
  gl_PointSize = point_size;
}
