// Marker takes in the Motion Analysis TRC text format: reading (tolerant of the variants real exporters
// write, strict about anything that would misplace a value), writing that reads back bit for bit, and
// unit conversion. Gap filling is in gap_fill.h.
#pragma once

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"

namespace facewarp {

// A take of marker trajectories.
struct MarkerTake {
  std::vector<std::string> names;  // one per marker, unique
  double rate = 0.0;               // frames per second (the header's DataRate)
  std::string units;               // "mm", "cm", "m" or "in", as the file says
  int first_frame = 1;             // frame number of frames[0], as written in the file's first data row
  // frames[f][m]: position of marker m at frame first_frame + f, in `units`; a missing (occluded)
  // sample has NaN components.
  std::vector<std::vector<glm::dvec3>> frames;
  // What reading left out, for the user (frames the file declares but does not hold, a last row or frame
  // cut short): a take is read as far as its data is whole.
  std::vector<std::string> warnings;
  // The labels as the file wrote them, where a reader shortened the names (a C3D or Motive label
  // `Subject:LBRO` is the marker `LBRO`): empty, or one per marker, labels[m] belonging to names[m].
  // Code that reorders or removes markers keeps it in step, or clears it.
  std::vector<std::string> labels;

  int marker_index(std::string_view name) const;  // -1 when absent
  // The file's label of marker m, for reports: labels[m] where present, else names[m].
  const std::string& label(size_t m) const { return labels.size() == names.size() ? labels[m] : names[m]; }
};

// Turns labels that carry a subject (or model) prefix, `Subject:LBRO`, into marker names without it,
// `LBRO`, keeping the full labels in take.labels. The prefix is everything up to the first ':'. Names
// that would then be equal keep their prefixes, with one warning naming them; a label with nothing after
// its ':' is kept whole. take.names holds the labels on entry; take.labels is left empty when no name
// changes.
void strip_subject_prefixes(MarkerTake& take);

// Whether a take's sample was measured (missing ones are NaN).
inline bool is_measured(const glm::dvec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// The data rows of a take as TRC and CSV write them: frame number, time, then x, y, z of every marker
// (empty fields for a missing sample), fields separated by `separator`, one line per frame.
std::string take_rows(const MarkerTake& take, char separator);

// Reads a TRC file. Tabs or spaces, CRLF, a blank line before the data or not, empty trailing columns
// and short rows are accepted; an empty field, a short row's absent markers and NaN/inf literals are
// missing samples. Errors name the file and line (and frame, marker and axis for a bad value): not a
// TRC file, a header cut short, DataRate or Units absent or invalid, NumMarkers disagreeing with the
// names, no or duplicate names, a value that is not a number, values beyond the named markers,
// non-consecutive frame numbers, no data rows. The rows are trusted over the header's NumFrames; fewer
// rows than it declares are read with a warning, and a last row without its line break is then left out
// as cut short (warned too).
Expected<MarkerTake> load_trc(const std::filesystem::path& path);
// The same for a file's content already in memory; `path` only names it in errors.
Expected<MarkerTake> parse_trc(std::string_view text, const std::filesystem::path& path);

// A standard TRC (PathFileType 4, (X/Y/Z)), tab separated, values in shortest round-trip form; missing
// samples are written as empty fields. `file_name` goes in the first line, as TRC writers do. Throws
// std::invalid_argument for a take that cannot be written (see save_trc).
std::string trc_text(const MarkerTake& take, std::string_view file_name = {});

// Writes trc_text atomically. A take is refused, with the reason, when a name is empty, repeated,
// contains a tab or line break or begins or ends with a space, when the units are unknown, the rate is
// not positive, there are no markers or no frames, or a frame's size differs from the marker count.
Expected<bool> save_trc(const std::filesystem::path& path, const MarkerTake& take);

// Factor that turns a length in `from` units into `to` units: "mm", "cm", "m", "in", or a multiple of one,
// "0.29 cm" (a scene whose mesh unit is 0.29 cm: a head modelled at no standard scale).
Expected<double> unit_scale(std::string_view from, std::string_view to);
// Millimetres in a length unit as unit_scale reads it; nullopt for anything else (a multiple must be
// finite and > 0).
std::optional<double> millimetres_per_unit(std::string_view unit);
// The unit a multiple is of ("cm" for "0.29 cm"; a plain unit is its own).
std::string_view base_unit(std::string_view unit);
// The unit "F U" (F to 4 significant digits), or U alone when F is 1.
std::string scaled_unit(double factor, std::string_view unit);
// A length in `units` for the user: "1.2 cm", or for a multiple "4.1 units (1.2 cm)".
std::string length_text(double length, std::string_view units);
// Rescales every sample and sets take.units; throws std::invalid_argument for unknown units.
void convert_units(MarkerTake& take, std::string_view to);

// Why a take cannot be written (no markers or frames, bad rate or units, empty, repeated or badly
// formed marker names — names may not hold any of `forbidden_in_names` — or frames of the wrong
// size), or nothing.
std::optional<std::string> unwritable_reason(const MarkerTake& take, std::string_view forbidden_in_names);

}  // namespace facewarp
