// Whole-file reads and atomic writes. A save never leaves a half-written file: content goes to a
// temporary file beside the target, is flushed, and replaces the target with one rename. Missing
// folders on the way to the target are created.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/expected.h"

namespace facewarp {

Expected<std::string> read_file(const std::filesystem::path& path);
Expected<bool> write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace facewarp
