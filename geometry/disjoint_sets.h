// Small index helpers that mesh code shares: a union-find forest over vertex indices (path halving;
// join keeps the lower index as the root) and the key of an undirected edge.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace facewarp {

inline int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

inline void join(std::vector<int>& parent, int a, int b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// The same for (a, b) and (b, a): the lower index in the high 32 bits.
inline std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(std::min(a, b))) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

}  // namespace facewarp
