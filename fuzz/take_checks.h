// Invariants the take fuzz targets check: every frame holds one sample per marker, and a take written
// and read back is the same take, bit for bit (missing samples stay missing).
#pragma once

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "geometry/trc.h"

namespace facewarp::fuzz {

inline void check_consistent(const MarkerTake& take) {
  if (take.names.empty() || take.frames.empty() || !(take.rate > 0.0)) std::abort();
  for (const auto& frame : take.frames)
    if (frame.size() != take.names.size()) std::abort();
}

inline void check_same(const MarkerTake& a, const MarkerTake& b) {
  if (a.names != b.names || a.units != b.units || a.rate != b.rate || a.first_frame != b.first_frame ||
      a.frames.size() != b.frames.size())
    std::abort();
  for (size_t f = 0; f < a.frames.size(); ++f)
    for (size_t m = 0; m < a.names.size(); ++m)
      for (int axis = 0; axis < 3; ++axis) {
        double x = a.frames[f][m][axis], y = b.frames[f][m][axis];
        if (std::isnan(x) != std::isnan(y)) std::abort();
        if (!std::isnan(x) && std::memcmp(&x, &y, sizeof x) != 0) std::abort();
      }
}

}  // namespace facewarp::fuzz
