// Marker takes as comma-separated text, for spreadsheets and scripts: a documented layout (docs/MOCAP.md)
// that facewarp reads and writes, bit for bit, and that reports bad input with file and line; and the CSV
// that OptiTrack Motive exports, recognised by its first line and read too.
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
//
// A file whose first line begins "Format Version," is a Motive export:
//
//   Format Version,1.23,Take Name,Take 1,Capture Frame Rate,120.000000,Export Frame Rate,120.000000,...,
//     Total Exported Frames,600,Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global
//
//   ,Type,Rigid Body,...,Marker,Marker,Marker,...
//   ,Name,Head,...,Subject:LBRO,Subject:LBRO,Subject:LBRO,...
//   ,ID,1,...,1,1,1,...                      (then, in later versions, a Parent row)
//   ,,Rotation,...,Position,Position,Position,...
//   Frame,Time (Seconds),X,...,X,Y,Z,...
//   0,0.000000,...,12.5,1520.25,33.0,...     (an occluded sample: empty cells)
//
// The rate is the Export Frame Rate (else the Capture Frame Rate), the units the Length Units
// (Millimeters, Centimeters, Meters: mm, cm, m); the first frame is the first row's (Motive counts from
// 0). Only columns of Type Marker with a Position X, Y, Z are read: they are the measured markers.
// Rigid bodies, bones, their Rotation and Mean Marker Error columns, Marker Quality, and the Rigid Body
// Marker and Bone Marker columns (the positions an asset expects its markers at, not measurements) are
// left out, with one warning naming them; so are unlabelled markers ("Unlabeled 1000"), with a warning
// of their own. Labels with a subject prefix give names without it (see strip_subject_prefixes), the
// labels kept in MarkerTake::labels. Errors name the file and line (and a marker by its label in the file): a metadata
// row without rate or units, an unknown header row, a header without Type, Name or Position/Rotation row, a marker
// whose position columns are not X, Y, Z, a repeated marker, no labelled marker, bad frame numbers or values.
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
