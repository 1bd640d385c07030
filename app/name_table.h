// A take's name table in a file of its own, so that every take of one marker set (a studio's Vicon
// layout, an AnimFace capture) reuses it: which take marker drives which scene marker. The scene names
// the file (`"animation": {"names": "animface.names.json"}`) or holds the table inline.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/expected.h"

namespace facewarp {

using NameTable = std::vector<std::array<std::string, 2>>;  // (take marker, scene marker), in file order

// {"format": "facewarp-name-table", "version": 1, "names": {"take marker": "scene marker", …}}, or the bare
// object of names. Fails, naming the file and line, for a file that cannot be read, bad JSON, another
// format, a name that is not a string or a scene marker given twice.
Expected<NameTable> load_name_table(const std::filesystem::path& path);
std::string name_table_json(const NameTable& table);
// Written atomically (geometry/file_io.h).
Expected<bool> save_name_table(const std::filesystem::path& path, const NameTable& table);

}  // namespace facewarp
