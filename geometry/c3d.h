// Marker takes in the binary C3D format, read from the C3D specification: Intel, DEC (VAX floats) and
// MIPS (big-endian) files, integer or float point data. Frames are read one at a time from the file, so
// a long take needs memory for its positions only.
#pragma once

#include <filesystem>
#include <string_view>

#include "geometry/expected.h"
#include "geometry/trc.h"

namespace facewarp {

// Reads the 3D points of a C3D file; analog data is skipped. Names come from POINT:LABELS (LABELS2,
// LABELS3, ... beyond 255 points), trimmed; an empty or repeated label becomes "point<n>" (n 1-based).
// Units come from POINT:UNITS ("mm" when absent); rate from POINT:RATE (else the header); the frame
// range from TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD when present, else the header, with POINT:FRAMES
// for takes beyond 65535 frames. A sample whose residual is negative is missing (NaN). Errors name the
// file: not a C3D file, unknown processor type, a bad parameter section, unsupported units, a file cut
// short (naming the frame).
Expected<MarkerTake> load_c3d(const std::filesystem::path& path);
// The same for a file's bytes already in memory; `path` only names it in errors.
Expected<MarkerTake> parse_c3d(std::string_view bytes, const std::filesystem::path& path);

}  // namespace facewarp
