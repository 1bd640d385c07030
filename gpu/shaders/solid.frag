#version 430 core
// One colour, unlit: overlay lines and points (points drawn as discs).
uniform vec4 overlay_colour;
uniform bool disc;
out vec4 colour;

void main() {
  if (disc && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
  colour = overlay_colour;
}
