// The take formats, one table row each: the name a scene file and the commands use ("trc"), its file
// extension, and its reader and writer. Every place that reads, writes, lists or recognises a take goes
// through this table; a new format is its reader and writer plus one row.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "geometry/expected.h"
#include "geometry/trc.h"

namespace facewarp {

struct TakeFormat {
  const char* name;  // "trc", "c3d", "csv": the scene's "animation" key, and the extension without its dot
  Expected<MarkerTake> (*load)(const std::filesystem::path& path);
  Expected<bool> (*save)(const std::filesystem::path& path, const MarkerTake& take);  // atomic
};

std::span<const TakeFormat> take_formats();
// The row named `name`; null when none is.
const TakeFormat* take_format_named(std::string_view name);
// The row of a file by its extension, any case, a ".gz" after it allowed; null when unknown.
const TakeFormat* take_format_of(const std::filesystem::path& path);
// The row to write a file of this name with: as take_format_of, but null for a ".gz" name too (the
// writers do not compress).
const TakeFormat* take_format_to_write(const std::filesystem::path& path);
// "trc, c3d or csv" (with `dots`: ".trc, .c3d or .csv").
std::string take_format_names(bool dots = false);

// A take file through the row of its extension; fails naming the file and the formats known.
Expected<MarkerTake> load_take_file(const std::filesystem::path& path);

}  // namespace facewarp
