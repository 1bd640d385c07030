// Cubic Bézier micro-patches of the deformed control surface S'(t), ten control points each, in the
// order of geometry/bezier_triangle.h: b300 b030 b003 b210 b120 b021 b012 b102 b201 b111. Uploaded
// once per frame; xyz relative to the patch's origin (its b300), the origin (relative to the mesh's
// centre) in w of the first three, so that derivatives keep float's precision relative to the patch's
// size. The rest surface S's micro-patches, in the same layout, are static (the strain of S' against
// S needs both).
layout(std430, binding = 0) readonly buffer Patches {
  vec4 control_points[];
};
layout(std430, binding = 1) readonly buffer RestPatches {
  vec4 rest_control_points[];
};

struct PatchSample {
  vec3 position, du, dv;  // du = ∂s/∂u − ∂s/∂w, dv = ∂s/∂v − ∂s/∂w (the barycentric tangent basis)
};

// Evaluated in the patch's local frame; the origin is added to the position only.
PatchSample evaluate_patch(vec3 b[10], vec3 origin, float u, float v) {
  vec3 b300 = b[0], b030 = b[1], b003 = b[2], b210 = b[3], b120 = b[4];
  vec3 b021 = b[5], b012 = b[6], b102 = b[7], b201 = b[8], b111 = b[9];
  float w = 1.0 - u - v;
  vec3 pu = 3.0 * (u * u * b300 + 2.0 * u * v * b210 + v * v * b120 + w * w * b102 + 2.0 * u * w * b201 +
                   2.0 * v * w * b111);
  vec3 pv = 3.0 * (v * v * b030 + 2.0 * u * v * b120 + u * u * b210 + w * w * b012 + 2.0 * v * w * b021 +
                   2.0 * u * w * b111);
  vec3 pw = 3.0 * (w * w * b003 + 2.0 * v * w * b012 + v * v * b021 + u * u * b201 + 2.0 * u * w * b102 +
                   2.0 * u * v * b111);
  PatchSample s;
  s.position = u * u * u * b300 + v * v * v * b030 + w * w * w * b003 + 3.0 * u * u * v * b210 +
               3.0 * u * v * v * b120 + 3.0 * v * v * w * b021 + 3.0 * v * w * w * b012 + 3.0 * u * w * w * b102 +
               3.0 * u * u * w * b201 + 6.0 * u * v * w * b111 + origin;
  s.du = pu - pw;
  s.dv = pv - pw;
  return s;
}

// Control point i of S' (rest = false) or of S (rest = true).
vec4 patch_point(int i, bool rest) { return rest ? rest_control_points[i] : control_points[i]; }

// Micro-patch `patch_index` of S' or S at (u, v).
PatchSample patch_sample(int patch_index, bool rest, float u, float v) {
  int base = 10 * patch_index;
  vec3 b[10];
  for (int i = 0; i < 10; ++i) b[i] = patch_point(base + i, rest).xyz;
  vec3 origin = vec3(patch_point(base, rest).w, patch_point(base + 1, rest).w, patch_point(base + 2, rest).w);
  return evaluate_patch(b, origin, u, v);
}

struct Foot {
  vec3 position, tangent, bitangent, normal;
};

// The foot's frame at a patch sample, as geometry/binding.cpp's foot_frame: T along du made
// perpendicular to N, B = N × T.
Foot foot_frame(PatchSample s) {
  Foot foot;
  foot.position = s.position;
  vec3 n = cross(s.du, s.dv);
  float n_length = length(n);
  foot.normal = n_length > 0.0 ? n / n_length : vec3(0.0);
  vec3 t = s.du - dot(s.du, foot.normal) * foot.normal;
  float t_length = length(t);
  foot.tangent = t_length > 0.0 ? t / t_length : vec3(1.0, 0.0, 0.0);
  foot.bitangent = cross(foot.normal, foot.tangent);
  return foot;
}

// The derivatives of the displacement S' − S at (u, v), from the difference of the two Bézier nets
// (Eq. 5): precise where the displacement is small, unlike the difference of the two derivatives.
PatchSample displacement_patch(int patch_index, float u, float v) {
  vec3 b[10];
  for (int i = 0; i < 10; ++i) b[i] = control_points[10 * patch_index + i].xyz - rest_control_points[10 * patch_index + i].xyz;
  return evaluate_patch(b, vec3(0.0), u, v);
}

// A strain tensor's stretching part clamped to 0, as geometry/strain.cpp's clamp_to_compression.
mat2 clamp_to_compression(mat2 f) {
  float p = f[0][0], b = 0.5 * (f[1][0] + f[0][1]), c = f[1][1];
  float mean = 0.5 * (p + c), radius = length(vec2(0.5 * (p - c), b));
  float large = min(mean + radius, 0.0), small = min(mean - radius, 0.0);
  // atan(0, 0) is undefined in GLSL; with radius 0 every direction is an eigenvector.
  float angle = radius > 0.0 ? 0.5 * atan(2.0 * b, p - c) : 0.0;
  vec2 first = vec2(cos(angle), sin(angle)), second = vec2(-first.y, first.x);
  return large * outerProduct(first, first) + small * outerProduct(second, second);
}

// Skin strain at a point of a micro-patch, as geometry/strain.cpp's texture_strain: the covariant
// strain in the barycentric basis (Green–Lagrange, or the linear measure), in the orthonormal texture
// frame Q = [q_s q_t], its stretching part clamped to 0 when `compression_only`. Returns
// (ε_ss, ε_tt, γ_st).
vec3 texture_strain(PatchSample rest, PatchSample displacement, vec4 directions, bool linear, bool compression_only) {
  vec3 a[2] = vec3[](rest.du, rest.dv);
  vec3 g[2] = vec3[](displacement.du, displacement.dv);
  mat2 e;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      e[j][i] = 0.5 * (dot(a[i], g[j]) + dot(g[i], a[j]));
      if (!linear) e[j][i] += 0.5 * dot(g[i], g[j]);
    }
  mat2 q = mat2(directions.xy, directions.zw);
  mat2 f = transpose(q) * e * q;
  if (compression_only) f = clamp_to_compression(f);
  return vec3(f[0][0], f[1][1], f[1][0] + f[0][1]);
}
