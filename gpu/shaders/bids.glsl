// Cubic Bézier micro-patches of the deformed control surface S'(t), ten control points each, in the
// order of geometry/bezier_triangle.h: b300 b030 b003 b210 b120 b021 b012 b102 b201 b111. Uploaded
// once per frame; positions relative to the mesh's centre.
layout(std430, binding = 0) readonly buffer Patches {
  vec4 control_points[];
};

struct Foot {
  vec3 position, tangent, bitangent, normal;
};

// The foot's frame at (u, v) of a micro-patch, as geometry/binding.cpp's foot_frame: T along du made
// perpendicular to N, B = N × T.
Foot foot_frame(int patch_index, float u, float v) {
  int base = 10 * patch_index;
  vec3 b300 = control_points[base + 0].xyz, b030 = control_points[base + 1].xyz, b003 = control_points[base + 2].xyz;
  vec3 b210 = control_points[base + 3].xyz, b120 = control_points[base + 4].xyz, b021 = control_points[base + 5].xyz;
  vec3 b012 = control_points[base + 6].xyz, b102 = control_points[base + 7].xyz, b201 = control_points[base + 8].xyz;
  vec3 b111 = control_points[base + 9].xyz;
  float w = 1.0 - u - v;
  vec3 pu = 3.0 * (u * u * b300 + 2.0 * u * v * b210 + v * v * b120 + w * w * b102 + 2.0 * u * w * b201 +
                   2.0 * v * w * b111);
  vec3 pv = 3.0 * (v * v * b030 + 2.0 * u * v * b120 + u * u * b210 + w * w * b012 + 2.0 * v * w * b021 +
                   2.0 * u * w * b111);
  vec3 pw = 3.0 * (w * w * b003 + 2.0 * v * w * b012 + v * v * b021 + u * u * b201 + 2.0 * u * w * b102 +
                   2.0 * u * v * b111);
  Foot foot;
  foot.position = u * u * u * b300 + v * v * v * b030 + w * w * w * b003 + 3.0 * u * u * v * b210 +
                  3.0 * u * v * v * b120 + 3.0 * v * v * w * b021 + 3.0 * v * w * w * b012 + 3.0 * u * w * w * b102 +
                  3.0 * u * u * w * b201 + 6.0 * u * v * w * b111;
  vec3 du = pu - pw, dv = pv - pw;
  vec3 n = cross(du, dv);
  float n_length = length(n);
  foot.normal = n_length > 0.0 ? n / n_length : vec3(0.0);
  vec3 t = du - dot(du, foot.normal) * foot.normal;
  float t_length = length(t);
  foot.tangent = t_length > 0.0 ? t / t_length : vec3(1.0, 0.0, 0.0);
  foot.bitangent = cross(foot.normal, foot.tangent);
  return foot;
}
