// Line numbers for the values of a JSON text, keyed by JSON pointer ("/markers/3/vertex"), so that a
// scene error can say where in the file the offending value is. nlohmann::json keeps no positions.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/expected.h"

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

// A JSON file read with its values' lines, for the readers whose errors name the file and line (name
// tables, farm batches).
struct LocatedJson {
  std::filesystem::path path;
  nlohmann::ordered_json document;
  JsonLocations locations;
  // "FILE:LINE: what", LINE the line of the value at `pointer`; "FILE: what" where it is not known.
  Error error(const std::string& pointer, const std::string& what) const;
};
// Fails, naming the file, for one that cannot be read or is not JSON.
Expected<LocatedJson> read_located_json(const std::filesystem::path& path);

}  // namespace facewarp
