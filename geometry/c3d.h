// Marker takes in the binary C3D format, read from the C3D specification: Intel, DEC (VAX floats) and
// MIPS (big-endian) files, integer or float point data. Frames are read one at a time from the file, so
// a long take needs memory for its positions only. Takes are written as Intel files with float data.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/expected.h"
#include "geometry/trc.h"

namespace facewarp {

// Reads the 3D points of a C3D file; analog data is skipped. Names come from POINT:LABELS (LABELS2,
// LABELS3, ... beyond 255 points), trimmed; an empty or repeated label becomes "point<n>" (n 1-based).
// Units come from POINT:UNITS ("mm" when absent); rate from POINT:RATE (else the header); the frame
// range from TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD when present, else the header, with POINT:FRAMES
// for takes beyond 65535 frames. A sample whose residual is negative is missing (NaN).
//
// Points that are not markers are left out, with one warning naming them: those listed in POINT:ANGLES,
// FORCES, MOMENTS, POWERS, SCALARS and REACTIONS, or in a list that POINT:TYPE_GROUPS names (Vicon
// Nexus writes its Plug-in Gait angles, forces, moments and powers so). Labels with a subject prefix,
// `Subject:LBRO` as Vicon writes them, give the marker `LBRO`, the full label kept in
// MarkerTake::labels; names that would then be equal keep their prefix (see strip_subject_prefixes).
//
// Errors name the file: not a C3D file, unknown processor type, a bad parameter section, unsupported
// units, no marker points, a file cut short (naming the frame).
Expected<MarkerTake> load_c3d(const std::filesystem::path& path);
// The same for a file's bytes already in memory; `path` only names it in errors.
Expected<MarkerTake> parse_c3d(std::string_view bytes, const std::filesystem::path& path);

// The take as a C3D file: processor type Intel, float point data (POINT:SCALE -1), POINT:USED, FRAMES,
// SCALE, RATE, DATA_START, UNITS and LABELS (LABELS2, LABELS3, ... beyond 255 markers; the labels are
// take.label(m), so a take read from a Vicon file keeps its prefixed labels), an ANALOG group with no
// channels, and TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD for the frame numbers (the header's 16-bit
// frame words hold them where they fit). Positions are written as floats, a missing sample as residual
// -1, a measured one as residual 0. load_c3d reads it back to the same names, rate and units (to float
// precision), first frame and missing samples. Throws std::invalid_argument for a take that cannot be
// written (see save_c3d).
std::string c3d_bytes(const MarkerTake& take);

// Writes c3d_bytes atomically. Refused, with the reason: what save_trc refuses (no markers or frames, a
// rate that is not positive, unknown units, empty, repeated or badly formed names, frames of the wrong
// size), labels that are not one per marker, unique and well formed, a label over 255 characters, more
// than 65535 markers, a negative first frame, a rate or position beyond a float, labels needing more
// than the 255 blocks a parameter section can have.
Expected<bool> save_c3d(const std::filesystem::path& path, const MarkerTake& take);

}  // namespace facewarp
