#version 430 core
// Skin shading under a fixed three-light rig (docs/RENDERING.md): wrapped diffuse for a soft
// terminator, a weak Blinn-Phong sheen with Schlick's Fresnel, a sky/ground ambient; diffuse texture
// and tangent-space normal map where the mesh has them. Other modes show the geometry plainly.
in vec3 v_position;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_texcoord;
in vec3 v_colour;

uniform vec3 eye;  // relative to the centre
uniform int shading;  // 0 skin, 1 flat, 2 normals, 3 vertex colours
uniform bool has_diffuse_map;
uniform bool has_normal_map;
uniform sampler2D diffuse_map;
uniform sampler2D normal_map;
uniform vec3 skin_albedo;

out vec4 colour;

const int light_count = 3;
// Directions towards the lights in the camera's frame (x right, y up, z towards the viewer).
const vec3 light_directions[light_count] = vec3[](normalize(vec3(-0.6, 0.55, 0.6)),   // key, upper left
                                                  normalize(vec3(0.8, 0.1, 0.55)),     // fill, right
                                                  normalize(vec3(0.1, 0.7, -0.7)));    // rim, above behind
const vec3 light_colours[light_count] = vec3[](vec3(1.00, 0.96, 0.90), vec3(0.35, 0.40, 0.48), vec3(0.45, 0.45, 0.50));
uniform mat3 camera_to_world;

vec3 to_srgb(vec3 linear) { return pow(clamp(linear, 0.0, 1.0), vec3(1.0 / 2.2)); }

void main() {
  vec3 n = normalize(v_normal);
  if (shading == 1) n = normalize(cross(dFdx(v_position), dFdy(v_position)));
  vec3 view = normalize(eye - v_position);
  if (!gl_FrontFacing && shading != 1) n = -n;
  if (has_normal_map && shading == 0) {
    vec3 t = v_tangent.xyz - dot(v_tangent.xyz, n) * n;
    if (dot(t, t) > 1e-12) {
      t = normalize(t);
      vec3 b = cross(n, t) * v_tangent.w;
      vec3 m = texture(normal_map, v_texcoord).xyz * 2.0 - 1.0;
      n = normalize(m.x * t + m.y * b + m.z * n);
    }
  }
  if (shading == 2) {
    colour = vec4(n * 0.5 + 0.5, 1.0);
    return;
  }
  if (shading == 3) {
    // Colour codes keep their hue: one white light, so that only the brightness varies.
    float light = 0.4 + 0.6 * max(dot(n, camera_to_world * light_directions[0]), 0.0);
    colour = vec4(to_srgb(pow(v_colour, vec3(2.2)) * light), 1.0);
    return;
  }
  // The diffuse map is an sRGB texture: sampling returns linear values.
  vec3 albedo = has_diffuse_map && shading == 0 ? texture(diffuse_map, v_texcoord).rgb : skin_albedo;
  float wrap = shading == 0 ? 0.35 : 0.0;
  float sheen = shading == 0 ? 0.06 : 0.02;
  vec3 ambient = mix(vec3(0.10, 0.08, 0.07), vec3(0.16, 0.17, 0.20), n.y * 0.5 + 0.5);
  vec3 lit = albedo * ambient;
  for (int i = 0; i < light_count; ++i) {
    vec3 l = camera_to_world * light_directions[i];
    float diffuse = max((dot(n, l) + wrap) / (1.0 + wrap), 0.0);
    vec3 h = normalize(l + view);
    float fresnel = 0.028 + 0.972 * pow(1.0 - max(dot(h, view), 0.0), 5.0);
    float specular = dot(n, l) > 0.0 ? pow(max(dot(n, h), 0.0), 48.0) * fresnel * sheen * 12.0 : 0.0;
    lit += light_colours[i] * (albedo * diffuse + specular);
  }
  colour = vec4(to_srgb(lit), 1.0);
}
