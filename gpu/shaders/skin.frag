#version 430 core
// Skin shading under a fixed three-light rig (docs/RENDERING.md): wrapped diffuse for a soft
// terminator, a weak Blinn-Phong sheen with Schlick's Fresnel, a sky/ground ambient; diffuse texture
// and tangent-space normal map where the mesh has them, and the wrinkle model (Sect. 3.3): per texel
// polynomials of the vertex stage's skin strain tilt the normal in the texture frame on S'. Other
// modes show the geometry, the shading normal, the compression or the texture coordinates plainly.
in vec3 v_position;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_texcoord;
in vec3 v_colour;
in vec3 v_strain;  // ε_ss, ε_tt, γ_st
in vec3 v_texture_s;
in vec3 v_texture_t;

uniform vec3 eye;  // relative to the centre
uniform int shading;  // 0 skin, 1 flat, 2 normals, 3 vertex colours, 4 compression, 5 texture coordinates
uniform bool has_diffuse_map;
uniform bool has_normal_map;
uniform sampler2D diffuse_map;
uniform sampler2D normal_map;
uniform vec3 skin_albedo;
// The wrinkle model's coefficients (docs/WRINKLES.md): coefficient i = k·terms + j is channel i % 4 of
// layer i / 4, k = 0 for the normal's x, 1 for its y, j the term (ε_ss^1..^L, ε_tt^1..^M, γ_st^1..^N).
uniform bool wrinkles;
uniform ivec3 wrinkle_degrees;  // L, M, N
uniform sampler2DArray wrinkle_coefficients;
// The guard (geometry/wrinkle_model.h): layers wrinkle_box_layer and wrinkle_box_layer + 1 hold each
// texel's lowest and highest training strain (ε_ss, ε_tt, γ_st); the strain is clamped into that box
// and the tilt faded to 0 at wrinkle_fade box widths beyond it; an empty box has no model.
uniform bool wrinkle_guard;
uniform int wrinkle_box_layer;
uniform float wrinkle_fade;
uniform float compression_range;  // compression shown red (Fig. 8's scale)
uniform bool texture_space;       // texel for pixel: the coefficients of the finest level

out vec4 colour;

const int light_count = 3;
// Directions towards the lights in the camera's frame (x right, y up, z towards the viewer).
const vec3 light_directions[light_count] = vec3[](normalize(vec3(-0.6, 0.55, 0.6)),   // key, upper left
                                                  normalize(vec3(0.8, 0.1, 0.55)),     // fill, right
                                                  normalize(vec3(0.1, 0.7, -0.7)));    // rim, above behind
const vec3 light_colours[light_count] = vec3[](vec3(1.00, 0.96, 0.90), vec3(0.35, 0.40, 0.48), vec3(0.45, 0.45, 0.50));
uniform mat3 camera_to_world;

vec3 to_srgb(vec3 linear) { return pow(clamp(linear, 0.0, 1.0), vec3(1.0 / 2.2)); }

const int max_wrinkle_layers = 12;  // 2 · 24 terms / 4

// The normal n tilted by the wrinkle model: (x, y) of the polynomials in the (guarded) strain, scaled
// into the unit disc if they leave it, z renormalised, in the orthonormal frame of the texture axes on S'
// around n (as geometry/wrinkle_model.cpp's WrinkleModel::normal and the training poses' frame).
vec3 wrinkled(vec3 n) {
  vec3 t = v_texture_s - dot(v_texture_s, n) * n;
  vec3 b = v_texture_t - dot(v_texture_t, n) * n;
  if (dot(t, t) < 1e-20) return n;
  t = normalize(t);
  b -= dot(b, t) * t;
  if (dot(b, b) < 1e-20) return n;
  b = normalize(b);
  int terms = wrinkle_degrees.x + wrinkle_degrees.y + wrinkle_degrees.z;
  vec4 layers[max_wrinkle_layers];
  int layer_count = (2 * terms + 3) / 4;
  for (int i = 0; i < layer_count; ++i)
    layers[i] = texture_space ? textureLod(wrinkle_coefficients, vec3(v_texcoord, float(i)), 0.0)
                              : texture(wrinkle_coefficients, vec3(v_texcoord, float(i)));
  vec3 strain = v_strain;
  float factor = 1.0;
  if (wrinkle_guard) {
    float box_level = float(wrinkle_box_layer);
    vec3 low = (texture_space ? textureLod(wrinkle_coefficients, vec3(v_texcoord, box_level), 0.0)
                              : texture(wrinkle_coefficients, vec3(v_texcoord, box_level))).xyz;
    vec3 high = (texture_space ? textureLod(wrinkle_coefficients, vec3(v_texcoord, box_level + 1.0), 0.0)
                               : texture(wrinkle_coefficients, vec3(v_texcoord, box_level + 1.0))).xyz;
    vec3 sides = high - low;
    float width = max(sides.x, max(sides.y, sides.z));
    if (!(width > 0.0)) return n;
    vec3 outside = max(low - strain, strain - high);
    factor = clamp(1.0 - max(0.0, max(outside.x, max(outside.y, outside.z))) / (wrinkle_fade * width), 0.0, 1.0);
    if (factor == 0.0) return n;
    strain = clamp(strain, low, high);
  }
  vec2 xy = vec2(0.0);
  int j = 0;
  for (int c = 0; c < 3; ++c) {
    float power = 1.0;
    for (int d = 0; d < wrinkle_degrees[c]; ++d, ++j) {
      power *= strain[c];
      int x = j, y = terms + j;
      xy += power * vec2(layers[x / 4][x % 4], layers[y / 4][y % 4]);
    }
  }
  xy *= factor;
  float length_xy = length(xy);
  if (length_xy > 1.0) xy /= length_xy;
  return normalize(xy.x * t + xy.y * b + sqrt(max(0.0, 1.0 - dot(xy, xy))) * n);
}

// The compression modulus of Fig. 8: |λ_min| of the clamped strain on the ramp of
// app/mesh_picture.cpp (dark blue 0, cyan, yellow, red at compression_range).
vec3 compression_colour() {
  float mean = 0.5 * (v_strain.x + v_strain.y);
  float radius = length(vec2(0.5 * (v_strain.x - v_strain.y), 0.5 * v_strain.z));
  float x = clamp(max(0.0, -(mean - radius)) / compression_range, 0.0, 1.0) * 3.0;
  const vec3 stops[4] = vec3[](vec3(20, 30, 140), vec3(40, 190, 220), vec3(250, 230, 60), vec3(220, 30, 30));
  int i = min(2, int(x));
  return mix(stops[i], stops[i + 1], x - float(i)) / 255.0;
}

void main() {
  vec3 n = normalize(v_normal);
  if (shading == 1) n = normalize(cross(dFdx(v_position), dFdy(v_position)));
  vec3 view = normalize(eye - v_position);
  if (shading == 4) {
    colour = vec4(compression_colour(), 1.0);
    return;
  }
  if (shading == 5) {
    colour = vec4(v_texcoord, 0.0, 1.0);
    return;
  }
  if (!gl_FrontFacing && shading != 1) n = -n;
  if (wrinkles && (shading == 0 || shading == 2)) n = wrinkled(n);
  if (has_normal_map && (shading == 0 || shading == 2)) {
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
