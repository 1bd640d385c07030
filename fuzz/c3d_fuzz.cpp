// Fuzz target: the C3D reader on arbitrary bytes. A take it accepts must be consistent.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "geometry/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto take = facewarp::parse_c3d(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.c3d");
  if (!take) return 0;
  if (take->names.empty() || take->frames.empty() || !(take->rate > 0.0)) std::abort();
  for (const auto& frame : take->frames)
    if (frame.size() != take->names.size()) std::abort();
  return 0;
}
