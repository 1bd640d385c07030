// The scene's pieces (geometry/piece_motions.h): a moved vertex keeps its anchors (border vertices and
// their weights) and, per far motion m, a point y_m and a share s_m; in the head's frame
//   q = x + Σ_j h_j D_j + Σ_m ((R_m − I) y_m + s_m t_m),
// D_j the anchor's displacement and (R_m, t_m) the motion, both uploaded per frame (the CPU works out
// the anchors, a few hundred vertices, from the deformer's own placement of them).

// Static, per render vertex three vec4 (y0 and s0; y1 and s1; motion 0, motion 1, first anchor entry,
// anchor count as int bits, count -1 for a vertex the pieces leave alone), then the anchor entries
// (weight, slot as int bits).
layout(std430, binding = 5) readonly buffer PieceRecords {
  vec4 piece_records[];
};
// Per frame: per motion four vec4 (the rotation's columns, the translation; positions relative to the
// centre, in the head's frame), then per anchor slot its displacement in the head's frame.
layout(std430, binding = 6) readonly buffer PieceFrame {
  vec4 piece_frame[];
};
uniform bool pieces;
uniform int piece_motion_count;
uniform mat3 piece_head_rotation;
uniform vec3 piece_head_translation;  // of positions relative to the centre

struct PieceSample {
  bool moved;
  vec3 position;  // relative to the centre
  mat3 map;       // turns the rest normal and tangent (up to length)
};

PieceSample piece_sample(int vertex, vec3 rest_position) {
  PieceSample s;
  vec4 info = piece_records[3 * vertex + 2];
  int count = floatBitsToInt(info.w);
  s.moved = count >= 0;
  if (!s.moved) return s;
  vec3 q = rest_position;
  int first = floatBitsToInt(info.z);
  for (int j = first; j < first + count; ++j) {
    vec4 entry = piece_records[j];
    q += entry.x * piece_frame[4 * piece_motion_count + floatBitsToInt(entry.y)].xyz;
  }
  mat3 map = mat3(1.0);
  for (int m = 0; m < 2; ++m) {
    vec4 ys = piece_records[3 * vertex + m];
    int motion = floatBitsToInt(m == 0 ? info.x : info.y);
    mat3 rotation = mat3(piece_frame[4 * motion].xyz, piece_frame[4 * motion + 1].xyz, piece_frame[4 * motion + 2].xyz);
    q += (rotation - mat3(1.0)) * ys.xyz + ys.w * piece_frame[4 * motion + 3].xyz;
    map += ys.w * (rotation - mat3(1.0));
  }
  s.position = piece_head_rotation * q + piece_head_translation;
  s.map = piece_head_rotation * map;
  return s;
}
