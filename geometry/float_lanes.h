// Four single-precision lanes for the per-frame sums of the deformers and the pieces: a vector type of
// GCC and Clang (one SSE register; eight lanes, two sets of four, fill an AVX one), stored as `Lanes` in
// the arrays those sums read.
#pragma once

#include <cstring>

#include <glm/vec3.hpp>

namespace facewarp {

typedef float Float4 __attribute__((vector_size(16)));
typedef float Float8 __attribute__((vector_size(32)));  // two sets of four lanes

struct alignas(16) Lanes {
  float value[4];
};

inline Float4 load_lanes(const Lanes& lanes) {
  Float4 value;
  std::memcpy(&value, &lanes, sizeof value);
  return value;
}

inline Lanes to_lanes(const glm::dvec3& v) {
  return {{static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z), 0.0f}};
}

inline glm::dvec3 first_three(Float4 lanes) {
  return {lanes[0], lanes[1], lanes[2]};
}

}  // namespace facewarp
