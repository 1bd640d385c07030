// The thin-shell deformer's per-vertex sum (geometry/shell_deformer.h): a vertex moves by the weighted
// sum of its markers' displacements in the head's frame, and its tangent frame (e1, e2) by the same
// displacements weighted by the weights' slopes, which gives the normal (F e1 × F e2) and the strain.
// The weights are static; per frame only the displacements (and the rigid motion) are uploaded.

struct ShellVertex {
  vec4 e1_first;   // xyz: e1; w: first entry (int bits)
  vec4 e2_count;   // xyz: e2; w: entry count (int bits), 0 for a rigid vertex
  vec4 texture_s;  // xyz: the rest texture s axis (unit, tangent); w: t's handedness; 0: no strain
};
layout(std430, binding = 2) readonly buffer ShellVertices {
  ShellVertex shell_vertices[];
};
layout(std430, binding = 3) readonly buffer ShellEntries {
  vec4 shell_entries[];  // weight, slope along e1, slope along e2, marker (int bits)
};
layout(std430, binding = 4) readonly buffer ShellDisplacements {
  float shell_displacements[];  // xyz per marker, in the head's frame
};

struct ShellSample {
  bool solved;
  vec3 displacement, along_e1, along_e2;  // Σ w D, Σ slope_e1 D, Σ slope_e2 D
  vec3 e1, e2;
};

ShellSample shell_sample(int vertex) {
  ShellVertex record = shell_vertices[vertex];
  ShellSample s;
  s.e1 = record.e1_first.xyz;
  s.e2 = record.e2_count.xyz;
  int first = floatBitsToInt(record.e1_first.w), count = floatBitsToInt(record.e2_count.w);
  s.solved = count > 0;
  s.displacement = s.along_e1 = s.along_e2 = vec3(0.0);
  for (int j = first; j < first + count; ++j) {
    vec4 entry = shell_entries[j];
    int m = 3 * floatBitsToInt(entry.w);
    vec3 d = vec3(shell_displacements[m], shell_displacements[m + 1], shell_displacements[m + 2]);
    s.displacement += entry.x * d;
    s.along_e1 += entry.y * d;
    s.along_e2 += entry.z * d;
  }
  return s;
}

// F x for a rest tangent vector x (in the head's frame).
vec3 shell_push(ShellSample s, vec3 x) { return x + dot(x, s.e1) * s.along_e1 + dot(x, s.e2) * s.along_e2; }

// The strain of the texture frame (s, t) pushed to (fs, ft), as geometry/mesh_deformer.cpp's
// gradient_texture_frame: (ε_ss, ε_tt, γ_st).
vec3 shell_strain(vec3 s, vec3 t, vec3 fs, vec3 ft, bool linear, bool compression_only) {
  mat2 e;
  if (linear) {
    vec3 gs = fs - s, gt = ft - t;
    float shear = 0.5 * (dot(s, gt) + dot(t, gs));
    e = mat2(dot(s, gs), shear, shear, dot(t, gt));
  } else {
    e = mat2(0.5 * (dot(fs, fs) - 1.0), 0.5 * dot(fs, ft), 0.5 * dot(fs, ft), 0.5 * (dot(ft, ft) - 1.0));
  }
  if (compression_only) e = clamp_to_compression(e);
  return vec3(e[0][0], e[1][1], e[1][0] + e[0][1]);
}
