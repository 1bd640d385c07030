#version 430 core
// The BIDS vertex stage (Sect. 2.5): q' = s'(u, v) + T' a + B' b + h N', the normal and the UV tangent
// turned by the same frame; vertices outside the coverage blend towards, and rigid vertices follow,
// the markers' best rigid motion. With `shell`, the thin-shell deformer's weighted sums place the
// vertices instead (shell.glsl); with `predeformed`, positions and normals (and with
// `predeformed_frames` strain and texture axes) come from the CPU.
// The skin strain (Sect. 3.2) and the texture axes on the deformed skin go to the fragment stage for
// the wrinkle model (docs/WRINKLES.md): the strain at the vertex's foot on S', or, with the shell's
// weights attached, the shell's (`field_strain` when another path places the vertices). With `pieces`,
// the scene's pieces then move by their motions (pieces.glsl), without strain, and with `examples` the
// example shapes correct positions and normals (examples.glsl).
#include "bids.glsl"
#include "examples.glsl"
#include "pieces.glsl"
#include "shell.glsl"

layout(location = 0) in int a_patch;  // -1: rigid
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec3 a_offset;        // in the rest foot frame (T, B, N)
layout(location = 3) in vec3 a_frame_normal;  // rest normal in the rest foot frame
layout(location = 4) in vec4 a_frame_tangent; // rest UV tangent in the rest foot frame, w = handedness
layout(location = 5) in vec3 a_rest_position;
layout(location = 6) in vec3 a_rest_normal;
layout(location = 7) in vec4 a_rest_tangent;
layout(location = 8) in float a_weight;
layout(location = 9) in vec2 a_texcoord;
layout(location = 10) in vec3 a_colour;
layout(location = 11) in vec3 a_cpu_position;
layout(location = 12) in vec3 a_cpu_normal;
layout(location = 13) in vec4 a_texture_directions;  // q_s, q_t in patch parameters; 0: no strain
layout(location = 14) in vec3 a_cpu_strain;     // with predeformed_frames: the CPU deformer's strain
layout(location = 15) in vec3 a_cpu_texture_s;  // and its texture s axis on the deformed skin

uniform mat3 rigid_rotation;
uniform vec3 rigid_translation;  // of positions relative to the centre
uniform mat4 model_view_projection;
uniform bool predeformed;
uniform bool shell;
uniform bool field_strain;  // the shell's weights attached while another path places the vertices: its strain
uniform bool predeformed_frames;
uniform bool linear_strain;
uniform bool compression_only;
uniform bool texture_space;  // rasterise at the texture coordinates (maps baked in UV space)
uniform float point_size;    // for vertices drawn as points
uniform float depth_bias;    // share of w pulled towards the viewer (points over the surface)

out vec3 v_position;  // relative to the centre
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_texcoord;
out vec3 v_colour;
out vec3 v_strain;     // ε_ss, ε_tt, γ_st
out vec3 v_texture_s;  // A' q_s, A' q_t: the texture axes on S'
out vec3 v_texture_t;

void main() {
  vec3 rigid_position = rigid_rotation * a_rest_position + rigid_translation;
  vec3 rigid_normal = rigid_rotation * a_rest_normal;
  vec3 rigid_tangent = rigid_rotation * a_rest_tangent.xyz;
  vec3 p, n, t;
  v_strain = vec3(0.0);
  v_texture_s = rigid_tangent;
  v_texture_t = cross(rigid_normal, rigid_tangent) * a_rest_tangent.w;
  PatchSample s;
  if (a_patch >= 0) s = patch_sample(a_patch, false, a_uv.x, a_uv.y);
  ShellSample k;
  k.solved = false;
  if (shell || field_strain) k = shell_sample(gl_VertexID);
  if (shell && !k.solved) {
    p = rigid_position;
    n = rigid_normal;
    t = rigid_tangent;
  } else if (shell) {
    p = rigid_rotation * (a_rest_position + k.displacement) + rigid_translation;
    vec3 normal = cross(k.e1 + k.along_e1, k.e2 + k.along_e2);  // cof(F) n for n = e1 × e2
    n = length(normal) > 0.0 ? rigid_rotation * normalize(normal) : rigid_normal;
    t = rigid_rotation * shell_push(k, a_rest_tangent.xyz);
  } else if (predeformed) {
    p = a_cpu_position;
    n = a_cpu_normal;
    t = rigid_tangent;
  } else if (a_patch < 0) {
    p = rigid_position;
    n = rigid_normal;
    t = rigid_tangent;
  } else {
    Foot f = foot_frame(s);
    p = f.position + a_offset.x * f.tangent + a_offset.y * f.bitangent + a_offset.z * f.normal;
    n = a_frame_normal.x * f.tangent + a_frame_normal.y * f.bitangent + a_frame_normal.z * f.normal;
    t = a_frame_tangent.x * f.tangent + a_frame_tangent.y * f.bitangent + a_frame_tangent.z * f.normal;
    if (a_weight < 1.0) {
      p = rigid_position + a_weight * (p - rigid_position);
      n = normalize(rigid_normal + a_weight * (n - rigid_normal));
      t = rigid_tangent + a_weight * (t - rigid_tangent);
    }
  }
  PieceSample piece;
  piece.moved = false;
  if (pieces && !predeformed) piece = piece_sample(gl_VertexID, a_rest_position);
  if (piece.moved) {
    p = piece.position;
    vec3 turned = piece.map * a_rest_normal;
    n = length(turned) > 0.0 ? normalize(turned) : rigid_normal;
    t = piece.map * a_rest_tangent.xyz;
  }
  if (examples && !predeformed) example_correct(gl_VertexID, p, n);
  // Strain and texture axes: the shell's own, or from S' of the last deform(), also under CPU positions
  // (the same markers).
  vec4 texture_s = shell ? shell_vertices[gl_VertexID].texture_s : vec4(0.0);
  if (shell && k.solved && texture_s != vec4(0.0)) {
    vec3 rest_s = texture_s.xyz, rest_t = cross(a_rest_normal, rest_s) * texture_s.w;
    vec3 fs = shell_push(k, rest_s), ft = shell_push(k, rest_t);
    v_strain = shell_strain(rest_s, rest_t, fs, ft, linear_strain, compression_only);
    v_texture_s = rigid_rotation * fs;
    v_texture_t = rigid_rotation * ft;
  } else if (!shell && a_patch >= 0 && a_texture_directions != vec4(0.0)) {
    PatchSample r = patch_sample(a_patch, true, a_uv.x, a_uv.y), d = displacement_patch(a_patch, a_uv.x, a_uv.y);
    v_strain = a_weight * texture_strain(r, d, a_texture_directions, linear_strain, compression_only);
    v_texture_s = a_texture_directions.x * s.du + a_texture_directions.y * s.dv;
    v_texture_t = a_texture_directions.z * s.du + a_texture_directions.w * s.dv;
  }
  if (predeformed && predeformed_frames) {
    v_strain = a_cpu_strain;
    v_texture_s = a_cpu_texture_s;
    v_texture_t = cross(n, a_cpu_texture_s) * a_rest_tangent.w;
  }
  // The shell's field as the strain of the other paths (their texture axes kept): continuous over the
  // skin, 0 where the shell does not reach.
  if (field_strain) {
    vec4 field_s = shell_vertices[gl_VertexID].texture_s;
    v_strain = vec3(0.0);
    if (k.solved && field_s != vec4(0.0)) {
      vec3 rest_s = field_s.xyz, rest_t = cross(a_rest_normal, rest_s) * field_s.w;
      v_strain = shell_strain(rest_s, rest_t, shell_push(k, rest_s), shell_push(k, rest_t), linear_strain,
                              compression_only);
    }
  }
  if (piece.moved) {
    v_strain = vec3(0.0);
    v_texture_s = t;
    v_texture_t = cross(n, t) * a_rest_tangent.w;
  }
  v_position = p;
  v_normal = n;
  v_tangent = vec4(t, a_rest_tangent.w);
  v_texcoord = a_texcoord;
  v_colour = a_colour;
  gl_Position = texture_space ? vec4(2.0 * a_texcoord - 1.0, 0.0, 1.0) : model_view_projection * vec4(p, 1.0);
  gl_Position.z -= depth_bias * gl_Position.w;
  gl_PointSize = point_size;
}
