// Name table files: JSON read with the locations the scene reader uses, so that errors name the line.
#include "app/name_table.h"

#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <nlohmann/ordered_map.hpp>

#include "app/json_locations.h"
#include "geometry/file_io.h"

namespace facewarp {

using ordered_json = nlohmann::ordered_json;

Expected<NameTable> load_name_table(const std::filesystem::path& path) {
  auto file = read_located_json(path);
  if (!file) return file.error();
  const ordered_json& document = file->document;
  auto fail = [&](const std::string& pointer, const std::string& what) { return file->error(pointer, what); };
  if (!document.is_object()) return fail("", "a name table is a JSON object");
  const ordered_json* names = &document;
  std::string base;
  if (document.contains("format")) {
    if (document["format"] != "facewarp-name-table") return fail("/format", "format must be \"facewarp-name-table\"");
    if (!document.contains("names") || !document["names"].is_object())
      return fail("", "a name table file needs \"names\": {\"take marker\": \"scene marker\", …}");
    for (const auto& [key, value] : document.items())
      if (key != "format" && key != "version" && key != "names") return fail("/" + key, "unknown key '" + key + "'");
    names = &document["names"];
    base = "/names";
  }
  NameTable table;
  std::map<std::string, std::string> taken_by;
  for (const auto& [take_name, value] : names->items()) {
    const std::string pointer = base + "/" + take_name;
    if (!value.is_string() || value.get<std::string>().empty())
      return fail(pointer, fmt::format("take marker '{}': the scene marker must be a non-empty string", take_name));
    const std::string scene_name = value.get<std::string>();
    if (auto [found, inserted] = taken_by.try_emplace(scene_name, take_name); !inserted)
      return fail(pointer, fmt::format("take markers '{}' and '{}' are both mapped to scene marker '{}'", found->second,
                                       take_name, scene_name));
    table.push_back({take_name, scene_name});
  }
  return table;
}

std::string name_table_json(const NameTable& table) {
  ordered_json names = ordered_json::object();
  for (const auto& [take_name, scene_name] : table) names[take_name] = scene_name;
  ordered_json document = {{"format", "facewarp-name-table"}, {"version", 1}, {"names", names}};
  return document.dump(2) + "\n";
}

Expected<bool> save_name_table(const std::filesystem::path& path, const NameTable& table) {
  return write_file_atomically(path, name_table_json(table));
}

}  // namespace facewarp
