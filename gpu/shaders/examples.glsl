// The scene's example shapes (geometry/example_shapes.h): after the deformer and the pieces, each vertex
// with a residual adds R Σ_k w_k r_k to its position and its normal, r_k its residual in example k (in the
// head's frame), w_k = g c_k the gated coefficients (g' c_k inside; uploaded per frame) and R the head's
// rotation.

// Static: per render vertex the index of its first residual float times two, plus one where the vertex is
// gated as inside (int bits; -1: none), then per corrected vertex six rows (position x, y, z, normal x, y,
// z) of `example_stride` floats, one per example.
layout(std430, binding = 7) readonly buffer ExampleBasis {
  float example_basis[];
};
// Per frame: the gated coefficients, one per example, then those of the inside vertices.
layout(std430, binding = 8) readonly buffer ExampleWeights {
  float example_weights[];
};
uniform bool examples;
uniform int example_count;
uniform int example_stride;
uniform mat3 example_rotation;

void example_correct(int vertex, inout vec3 p, inout vec3 n) {
  int code = floatBitsToInt(example_basis[vertex]);
  if (code < 0) return;
  int first = code >> 1, weights = (code & 1) * example_count;
  vec3 dp = vec3(0.0), dn = vec3(0.0);
  for (int k = 0; k < example_count; ++k) {
    float w = example_weights[weights + k];
    int b = first + k, s = example_stride;
    dp += w * vec3(example_basis[b], example_basis[b + s], example_basis[b + 2 * s]);
    dn += w * vec3(example_basis[b + 3 * s], example_basis[b + 4 * s], example_basis[b + 5 * s]);
  }
  p += example_rotation * dp;
  vec3 m = n + example_rotation * dn;
  if (length(m) > 1e-12) n = normalize(m);
}
