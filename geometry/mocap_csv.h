// Marker takes as comma-separated text, for spreadsheets and scripts: a documented layout (docs/MOCAP.md)
// that facewarp reads and writes, bit for bit, and that reports bad input with file and line.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/expected.h"
#include "geometry/trc.h"

namespace facewarp {

// The layout, one record per line (LF, CRLF or CR), fields separated by commas, a field optionally in
// double quotes (a quote inside doubled, RFC 4180) and trimmed of spaces outside quotes:
//
//   # any number of comment lines beginning with '#', and blank lines, anywhere
//   rate,60
//   units,cm
//   frame,time,ForeHead_M.x,ForeHead_M.y,ForeHead_M.z,Chin.x,Chin.y,Chin.z
//   1,0,14.12384,84.155664,3.480625,17.796902,66.396887,2.358012
//   2,0.016667,14.115985,84.154584,3.48458,,,
//
// `rate` (frames per second, > 0) and `units` (mm, cm, m, in) come first, in either order. The column
// line starts with `frame`, then optionally `time`, then three columns per marker named NAME.x, NAME.y,
// NAME.z in that order (x/y/z in either case). Each data row holds a frame number (consecutive,
// increasing by one) and values; an empty field, a missing trailing field or nan/inf is a missing
// sample, and a sample with any component missing is missing as a whole. The time column is not
// trusted: frame numbers and the rate are. Errors name the file and line (and frame, marker and axis).
Expected<MarkerTake> load_csv_take(const std::filesystem::path& path);
// The same for content already in memory; `path` only names it in errors.
Expected<MarkerTake> parse_csv_take(std::string_view text, const std::filesystem::path& path);

// The take in this layout, values in shortest round-trip form, missing samples as empty fields, names
// quoted where they need it. Throws std::invalid_argument for a take that cannot be written (see
// save_csv_take).
std::string csv_take_text(const MarkerTake& take);

// Writes csv_take_text atomically. Refused, with the reason: no markers or no frames, a rate that is not
// positive, unknown units, an empty or repeated name, a name with a line break or with surrounding
// spaces, a frame whose size differs from the marker count.
Expected<bool> save_csv_take(const std::filesystem::path& path, const MarkerTake& take);

}  // namespace facewarp
