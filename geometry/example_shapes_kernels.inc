// The example shapes' per-frame loops (geometry/example_shapes.cpp), included there twice: for plain
// x86-64, and with FACEWARP_AVX2 defined for AVX2 with fused multiply-add, where eight consecutive
// vertices are read and written as whole vectors.

#ifdef FACEWARP_AVX2
// Four consecutive vectors (x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3) as rows x, y, z, and back.
[[gnu::always_inline]] inline void to_rows(__m256d r0, __m256d r1, __m256d r2, __m256d& x, __m256d& y, __m256d& z) {
  const __m256d a = _mm256_permute2f128_pd(r0, r1, 0x30);  // x0 y0 x2 y2
  const __m256d b = _mm256_permute2f128_pd(r0, r2, 0x21);  // z0 x1 z2 x3
  const __m256d c = _mm256_permute2f128_pd(r1, r2, 0x30);  // y1 z1 y3 z3
  x = _mm256_shuffle_pd(a, b, 0b1010);
  y = _mm256_shuffle_pd(a, c, 0b0101);
  z = _mm256_shuffle_pd(b, c, 0b1010);
}
[[gnu::always_inline]] inline void from_rows(__m256d x, __m256d y, __m256d z, __m256d& r0, __m256d& r1, __m256d& r2) {
  const __m256d a = _mm256_shuffle_pd(x, y, 0b0000);  // x0 y0 x2 y2
  const __m256d b = _mm256_shuffle_pd(z, x, 0b1010);  // z0 x1 z2 x3
  const __m256d c = _mm256_shuffle_pd(y, z, 0b1111);  // y1 z1 y3 z3
  r0 = _mm256_permute2f128_pd(a, b, 0x20);
  r1 = _mm256_permute2f128_pd(c, a, 0x30);
  r2 = _mm256_permute2f128_pd(b, c, 0x31);
}
[[gnu::always_inline]] inline __m256 to_m256(const Float8& f) {
  __m256 m;
  std::memcpy(&m, &f, sizeof m);
  return m;
}

// add_to_lanes for the eight vertices from `first` on: their positions and normals read and written as
// whole vectors, turned between the vertices' layout and the lanes' by shuffles. Writes nothing and
// returns false where some lane's corrected normal vanishes.
[[gnu::always_inline]] inline bool add_consecutive(const Float8& fx, const Float8& fy, const Float8& fz,
                                                   const Float8& gx0, const Float8& gy0, const Float8& gz0, int first,
                                                   glm::dvec3* positions, glm::dvec3* normals) {
  double* q = &normals[first].x;
  __m256d nx[2], ny[2], nz[2];
  for (int h = 0; h < 2; ++h)
    to_rows(_mm256_loadu_pd(q + 12 * h), _mm256_loadu_pd(q + 12 * h + 4), _mm256_loadu_pd(q + 12 * h + 8), nx[h], ny[h],
            nz[h]);
  const __m256 gx = _mm256_add_ps(to_m256(gx0), _mm256_set_m128(_mm256_cvtpd_ps(nx[1]), _mm256_cvtpd_ps(nx[0])));
  const __m256 gy = _mm256_add_ps(to_m256(gy0), _mm256_set_m128(_mm256_cvtpd_ps(ny[1]), _mm256_cvtpd_ps(ny[0])));
  const __m256 gz = _mm256_add_ps(to_m256(gz0), _mm256_set_m128(_mm256_cvtpd_ps(nz[1]), _mm256_cvtpd_ps(nz[0])));
  const __m256 squared = _mm256_fmadd_ps(gx, gx, _mm256_fmadd_ps(gy, gy, _mm256_mul_ps(gz, gz)));
  if (_mm256_movemask_ps(_mm256_cmp_ps(squared, _mm256_set1_ps(1e-24f), _CMP_GT_OQ)) != 0xff) return false;
  Float8 s8, inverse;
  std::memcpy(&s8, &squared, sizeof s8);
  inverse_square_root(s8, inverse);
  const __m256 inv = to_m256(inverse);
  const __m256 ux = _mm256_mul_ps(gx, inv), uy = _mm256_mul_ps(gy, inv), uz = _mm256_mul_ps(gz, inv);
  double* p = &positions[first].x;
  const __m256 px = to_m256(fx), py = to_m256(fy), pz = to_m256(fz);
  for (int h = 0; h < 2; ++h) {
    __m256d r0, r1, r2;
    auto half = [h](__m256 v) { return _mm256_cvtps_pd(h ? _mm256_extractf128_ps(v, 1) : _mm256_castps256_ps128(v)); };
    from_rows(half(ux), half(uy), half(uz), r0, r1, r2);
    _mm256_storeu_pd(q + 12 * h, r0);
    _mm256_storeu_pd(q + 12 * h + 4, r1);
    _mm256_storeu_pd(q + 12 * h + 8, r2);
    from_rows(half(px), half(py), half(pz), r0, r1, r2);
    _mm256_storeu_pd(p + 12 * h, _mm256_add_pd(_mm256_loadu_pd(p + 12 * h), r0));
    _mm256_storeu_pd(p + 12 * h + 4, _mm256_add_pd(_mm256_loadu_pd(p + 12 * h + 4), r1));
    _mm256_storeu_pd(p + 12 * h + 8, _mm256_add_pd(_mm256_loadu_pd(p + 12 * h + 8), r2));
  }
  return true;
}
#endif

// Eight lanes' corrections in the world (x, y, z for positions, gx, gy, gz for normals) added to the
// block's vertices (`lanes`, −1 where padded); the normals gathered, corrected and renormalised in the
// lanes (with AVX2, eight consecutive vertices, most blocks, as whole vectors).
[[gnu::always_inline]] inline void add_to_lanes(const Float8& x, const Float8& y, const Float8& z, Float8 gx, Float8 gy,
                                                Float8 gz, const int* lanes, glm::dvec3* positions,
                                                glm::dvec3* normals) {
#ifdef FACEWARP_AVX2
  bool consecutive = lanes[0] >= 0;
  for (int lane = 1; lane < 8; ++lane) consecutive = consecutive && lanes[lane] == lanes[0] + lane;
  if (consecutive && add_consecutive(x, y, z, gx, gy, gz, lanes[0], positions, normals)) return;
#endif
  glm::vec3 n0[8];
  for (int lane = 0; lane < 8; ++lane) n0[lane] = lanes[lane] < 0 ? glm::vec3(0.0f) : glm::vec3(normals[lanes[lane]]);
  gx += Float8{n0[0].x, n0[1].x, n0[2].x, n0[3].x, n0[4].x, n0[5].x, n0[6].x, n0[7].x};
  gy += Float8{n0[0].y, n0[1].y, n0[2].y, n0[3].y, n0[4].y, n0[5].y, n0[6].y, n0[7].y};
  gz += Float8{n0[0].z, n0[1].z, n0[2].z, n0[3].z, n0[4].z, n0[5].z, n0[6].z, n0[7].z};
  const Float8 squared = gx * gx + gy * gy + gz * gz;
  Float8 inverse;
  inverse_square_root(squared, inverse);
  for (int lane = 0; lane < 8; ++lane) {
    const int v = lanes[lane];
    if (v < 0) break;
    positions[v] += glm::dvec3(x[lane], y[lane], z[lane]);
    if (squared[lane] > 1e-24f)
      normals[v] = glm::dvec3(gx[lane] * inverse[lane], gy[lane] * inverse[lane], gz[lane] * inverse[lane]);
  }
}

// Per block of eight corrected vertices: their six rows (position, normal) times the gated coefficients,
// summed over the examples in eight lanes, scaled, turned by the head's rotation and added.
void correct_blocks(const int16_t* quantised, const float* scales, const float* scaled, size_t n, const int* vertices,
                    size_t begin, size_t end, const glm::dmat3& turn, glm::dvec3* positions, glm::dvec3* normals) {
  Float8 t[9];  // the head's rotation, column-major
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) t[3 * c + r] = Float8{} + static_cast<float>(turn[c][r]);
  for (size_t b = begin; b < end; ++b) {
    Float8 px = {}, py = {}, pz = {}, nx = {}, ny = {}, nz = {};
    const int16_t* q = quantised + b * n * 6 * 8;
    for (size_t j = 0; j < n; ++j, q += 48) {
      const Float8 c = Float8{} + scaled[j];
      add_rows(px, py, q, c);
      add_rows(pz, nx, q + 16, c);
      add_rows(ny, nz, q + 32, c);
    }
    const float* step = scales + b * 6 * 8;
    scale_row(px, step);
    scale_row(py, step + 8);
    scale_row(pz, step + 16);
    scale_row(nx, step + 24);
    scale_row(ny, step + 32);
    scale_row(nz, step + 40);
    // Turned into the world in the lanes; the normals gathered, corrected and renormalised there too.
    const Float8 x = t[0] * px + t[3] * py + t[6] * pz, y = t[1] * px + t[4] * py + t[7] * pz,
                 z = t[2] * px + t[5] * py + t[8] * pz;
    const Float8 gx = t[0] * nx + t[3] * ny + t[6] * nz, gy = t[1] * nx + t[4] * ny + t[7] * nz,
                 gz = t[2] * nx + t[5] * ny + t[8] * nz;
    add_to_lanes(x, y, z, gx, gy, gz, vertices + b * kBlock, positions, normals);
  }
}

// Per block of eight vertices of affine pieces: their piece's combined map (turned, gated) at their rest
// x − c and n, added; blocks of pieces whose gate is shut are skipped.
void correct_affine_blocks(const float* rest, const int* pieces, const double* combined, const char* piece_inside,
                           const std::array<double, 2>& gates, const int* vertices, size_t begin, size_t end,
                           glm::dvec3* positions, glm::dvec3* normals) {
  for (size_t b = begin; b < end; ++b) {
    const int piece = pieces[b];
    if (gates[piece_inside[piece]] <= 0.0) continue;
    Float8 m[21];
    for (int k = 0; k < 21; ++k) m[k] = Float8{} + static_cast<float>(combined[21 * piece + k]);
    Float8 r[6];
    std::memcpy(r, rest + b * 6 * kBlock, sizeof r);
    add_to_lanes(m[0] * r[0] + m[1] * r[1] + m[2] * r[2] + m[9], m[3] * r[0] + m[4] * r[1] + m[5] * r[2] + m[10],
                 m[6] * r[0] + m[7] * r[1] + m[8] * r[2] + m[11], m[12] * r[3] + m[13] * r[4] + m[14] * r[5],
                 m[15] * r[3] + m[16] * r[4] + m[17] * r[5], m[18] * r[3] + m[19] * r[4] + m[20] * r[5],
                 vertices + b * kBlock, positions, normals);
  }
}
