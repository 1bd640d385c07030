// Line numbers for the values of a JSON text, keyed by JSON pointer ("/markers/3/vertex"), so that a
// scene error can say where in the file the offending value is. nlohmann::json keeps no positions.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace facewarp {

// Scene files nest a few levels; a value nested deeper than this is refused (parsing, locating and
// writing deeply nested JSON recurse).
inline constexpr int max_json_depth = 64;
// The line where the text first nests deeper than `limit` arrays and objects (strings skipped), or 0.
int line_nested_deeper(std::string_view text, int limit = max_json_depth);

class JsonLocations {
 public:
  JsonLocations() = default;
  explicit JsonLocations(std::string_view text);
  // The line of the value at `pointer`, or of its nearest located ancestor; 0 when unknown.
  int line(const std::string& pointer) const;
  // Keys given twice in one object (JSON parsers keep the last): the pointer and line of each repeat.
  const std::vector<std::pair<std::string, int>>& duplicate_keys() const { return duplicates_; }

 private:
  std::map<std::string, int> lines_;
  std::vector<std::pair<std::string, int>> duplicates_;
};

}  // namespace facewarp
