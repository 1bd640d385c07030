// What the benchmarks share.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace facewarp::bench {

// The middle value (the upper of the two middle ones for an even count); `values` must not be empty.
inline double median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

}  // namespace facewarp::bench
