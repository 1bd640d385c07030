// The take formats' table.
#include "geometry/take_formats.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "geometry/c3d.h"
#include "geometry/file_io.h"
#include "geometry/mocap_csv.h"

namespace facewarp {

namespace {

constexpr std::array<TakeFormat, 3> formats = {{
    {"trc", load_trc, save_trc},
    {"c3d", load_c3d, save_c3d},
    {"csv", load_csv_take, save_csv_take},
}};

}  // namespace

std::span<const TakeFormat> take_formats() {
  return formats;
}

const TakeFormat* take_format_named(std::string_view name) {
  for (const TakeFormat& format : formats)
    if (name == format.name) return &format;
  return nullptr;
}

const TakeFormat* take_format_of(const std::filesystem::path& path) {
  std::string extension = without_gz(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension.size() > 1 ? take_format_named(std::string_view(extension).substr(1)) : nullptr;
}

const TakeFormat* take_format_to_write(const std::filesystem::path& path) {
  return without_gz(path) == path ? take_format_of(path) : nullptr;
}

std::string take_format_names(bool dots) {
  std::string list;
  for (size_t k = 0; k < formats.size(); ++k) {
    if (k > 0) list += k + 1 == formats.size() ? " or " : ", ";
    if (dots) list += '.';
    list += formats[k].name;
  }
  return list;
}

Expected<MarkerTake> load_take_file(const std::filesystem::path& path) {
  const TakeFormat* format = take_format_of(path);
  if (!format) return Error{path.string() + ": unknown take format (expected " + take_format_names(true) + ")"};
  return format->load(path);
}

}  // namespace facewarp
