// TRC reading and writing, and unit conversion. Fields are split on tabs when a line has
// any (so empty fields mark missing samples and names may hold spaces), otherwise on runs of spaces.
#include "geometry/trc.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "geometry/file_io.h"
#include "geometry/mocap_text.h"

namespace facewarp {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, size_t line, const std::string& what) {
  if (line == 0) throw DataError(fmt::format("{}: {}", path.string(), what));
  throw DataError(fmt::format("{}:{}: {}", path.string(), line, what));
}

using mocap_text::is_space;
using mocap_text::parse_int;
using mocap_text::parse_number;
using mocap_text::split_lines;
using mocap_text::trim;

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  if (line.find('\t') != std::string_view::npos) {
    size_t start = 0;
    while (true) {
      size_t end = line.find('\t', start);
      fields.push_back(trim(line.substr(start, end == std::string_view::npos ? end : end - start)));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
  } else {
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      size_t start = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > start) fields.push_back(line.substr(start, i - start));
    }
  }
  return fields;
}

// Millimetres per unit; every scale is a quotient of two of these, so mm<->cm<->m are correctly rounded.
std::optional<double> millimetres_per(std::string_view unit) {
  static constexpr std::array<std::pair<std::string_view, double>, 4> units = {
      {{"mm", 1.0}, {"cm", 10.0}, {"m", 1000.0}, {"in", 25.4}}};
  for (const auto& [name, millimetres] : units)
    if (name == unit) return millimetres;
  return std::nullopt;
}

const char* axis_name(int axis) {
  return axis == 0 ? "X" : axis == 1 ? "Y" : "Z";
}

MarkerTake parse_trc_or_throw(std::string_view text, const std::filesystem::path& path) {
  auto lines = split_lines(text);
  if (lines.empty()) fail(path, 0, "empty file (not a TRC file)");
  auto header_line = [&](size_t number, const char* expected) {
    if (number > lines.size()) fail(path, number, fmt::format("file ends in the header; expected {}", expected));
    return lines[number - 1];
  };

  auto first = split_fields(lines[0]);
  if (first.empty() || first[0] != "PathFileType")
    fail(path, 1, "not a TRC file (line 1 does not start with 'PathFileType')");

  auto keys = split_fields(header_line(2, "the header keywords (DataRate, NumMarkers, Units, ...)"));
  auto values = split_fields(header_line(3, "the values of the keywords on line 2"));
  auto value_of = [&](std::string_view key) -> std::optional<std::string_view> {
    for (size_t k = 0; k < keys.size(); ++k)
      if (keys[k] == key) return k < values.size() ? values[k] : std::string_view();
    return std::nullopt;
  };

  MarkerTake take;
  auto rate = value_of("DataRate");
  if (!rate) fail(path, 2, "no DataRate keyword");
  if (!parse_number(*rate, take.rate) || !std::isfinite(take.rate) || take.rate <= 0.0)
    fail(path, 3, fmt::format("DataRate '{}' is not a positive number", *rate));
  auto units = value_of("Units");
  if (!units) fail(path, 2, "no Units keyword");
  if (!millimetres_per(*units)) fail(path, 3, fmt::format("unknown Units '{}' (expected mm, cm, m or in)", *units));
  take.units = std::string(*units);
  std::optional<int> declared_markers;
  if (auto count_text = value_of("NumMarkers")) {
    int count;
    if (!parse_int(*count_text, count) || count < 0)
      fail(path, 3, fmt::format("NumMarkers '{}' is not a count", *count_text));
    declared_markers = count;
  }

  auto name_fields = split_fields(header_line(4, "the marker names ('Frame#  Time  name ...')"));
  if (name_fields.empty() || name_fields[0].substr(0, 5) != "Frame")
    fail(path, 4, "expected the marker names line ('Frame#  Time  name ...')");
  std::map<std::string_view, size_t> marker_of_name;
  for (size_t k = 2; k < name_fields.size(); ++k) {
    if (name_fields[k].empty()) continue;
    auto [found, inserted] = marker_of_name.try_emplace(name_fields[k], take.names.size());
    if (!inserted)
      fail(path, 4,
           fmt::format("marker name '{}' is used twice (markers {} and {})", name_fields[k], found->second + 1,
                       take.names.size() + 1));
    take.names.emplace_back(name_fields[k]);
  }
  if (declared_markers && static_cast<size_t>(*declared_markers) != take.names.size())
    fail(path, 4,
         fmt::format("{} marker names, but NumMarkers on line 3 says {}", take.names.size(), *declared_markers));
  if (take.names.empty()) fail(path, 4, "no marker names");
  header_line(5, "the coordinate labels (X1 Y1 Z1 ...)");

  const size_t markers = take.names.size();
  const double missing = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 5; i < lines.size(); ++i) {
    if (trim(lines[i]).empty()) continue;
    auto fields = split_fields(lines[i]);
    size_t line = i + 1;
    int frame;
    if (!parse_int(fields[0], frame)) fail(path, line, fmt::format("frame number '{}' is not an integer", fields[0]));
    if (take.frames.empty()) take.first_frame = frame;
    long long previous = static_cast<long long>(take.first_frame) + static_cast<long long>(take.frames.size()) - 1;
    if (!take.frames.empty() && frame != previous + 1)
      fail(path, line, fmt::format("frame {} follows frame {}; frames must be consecutive", frame, previous));
    double time;
    if (fields.size() > 1 && !fields[1].empty() && !parse_number(fields[1], time))
      fail(path, line, fmt::format("frame {}: time '{}' is not a number", frame, fields[1]));

    auto& samples = take.frames.emplace_back(markers, glm::dvec3(missing));
    for (size_t m = 0; m < markers; ++m) {
      glm::dvec3 p;
      bool complete = true;
      for (int axis = 0; axis < 3; ++axis) {
        size_t column = 2 + 3 * m + static_cast<size_t>(axis);
        if (column >= fields.size() || fields[column].empty()) {
          complete = false;
          continue;
        }
        if (!parse_number(fields[column], p[axis]))
          fail(path, line,
               fmt::format("frame {}, marker '{}' {}: '{}' is not a number", frame, take.names[m], axis_name(axis),
                           fields[column]));
      }
      // A sample with any component absent or non-finite is occluded as a whole.
      if (complete && is_measured(p)) samples[m] = p;
    }
    for (size_t column = 2 + 3 * markers; column < fields.size(); ++column)
      if (!fields[column].empty())
        fail(path, line,
             fmt::format("value '{}' in column {} lies beyond the {} markers named on line 4", fields[column],
                         column + 1, markers));
  }
  // A file cut short (a copy interrupted, a disk full) must not pass as a complete take: with fewer rows
  // than NumFrames declares, a last row without its line break is cut short and left out, and the
  // shortfall is warned. NumFrames is otherwise not trusted over the rows (some exporters write it wrong).
  std::optional<long long> declared;
  if (auto text_value = value_of("NumFrames"); text_value && !text_value->empty()) {
    long long frames = 0;
    auto [end, error] = std::from_chars(text_value->data(), text_value->data() + text_value->size(), frames);
    if (error == std::errc() && end == text_value->data() + text_value->size()) declared = frames;
  }
  const bool cut_in_a_row = !text.empty() && text.back() != '\n' && text.back() != '\r';
  if (cut_in_a_row && declared && *declared > static_cast<long long>(take.frames.size()) && !take.frames.empty()) {
    take.warnings.push_back(fmt::format("the last row (frame {}) ends without a line break: cut short, it is left out",
                                        take.first_frame + static_cast<int>(take.frames.size()) - 1));
    take.frames.pop_back();
  }
  if (take.frames.empty()) {
    if (declared) fail(path, 0, fmt::format("no data rows (the header says {} frames)", *declared));
    fail(path, 0, "no data rows");
  }
  if (declared && *declared > static_cast<long long>(take.frames.size()))
    take.warnings.push_back(fmt::format(
        "the header declares {} frames (NumFrames) but the file holds {} whole rows: reading those (is it cut short?)",
        *declared, take.frames.size()));
  if (declared && *declared < static_cast<long long>(take.frames.size()))
    take.warnings.push_back(fmt::format(
        "the header declares {} frames (NumFrames) but the file holds {} rows: reading them all (is the header "
        "out of date?)",
        *declared, take.frames.size()));
  return take;
}

}  // namespace

std::optional<std::string> unwritable_reason(const MarkerTake& take, std::string_view forbidden_in_names) {
  if (take.names.empty()) return "a take needs at least one marker";
  if (take.frames.empty()) return "a take needs at least one frame";
  if (!std::isfinite(take.rate) || take.rate <= 0.0) return fmt::format("rate {} is not positive", take.rate);
  if (!millimetres_per(take.units)) return fmt::format("unknown units '{}' (expected mm, cm, m or in)", take.units);
  std::map<std::string_view, size_t> marker_of_name;
  for (size_t m = 0; m < take.names.size(); ++m) {
    const std::string& name = take.names[m];
    if (name.empty()) return fmt::format("marker {} has no name", m + 1);
    if (name.find_first_of(forbidden_in_names) != std::string::npos || trim(name) != name)
      return fmt::format("marker name '{}' has a tab, a line break or surrounding spaces", name);
    auto [found, inserted] = marker_of_name.try_emplace(name, m);
    if (!inserted)
      return fmt::format("marker name '{}' is used twice (markers {} and {})", name, found->second + 1, m + 1);
  }
  for (size_t f = 0; f < take.frames.size(); ++f)
    if (take.frames[f].size() != take.names.size())
      return fmt::format("frame index {} has {} samples for {} markers", f, take.frames[f].size(), take.names.size());
  return std::nullopt;
}

int MarkerTake::marker_index(std::string_view name) const {
  for (size_t m = 0; m < names.size(); ++m)
    if (names[m] == name) return static_cast<int>(m);
  return -1;
}

void strip_subject_prefixes(MarkerTake& take) {
  std::vector<std::string> stripped = take.names;
  for (auto& name : stripped) {
    size_t colon = name.find(':');
    if (colon != std::string::npos && colon + 1 < name.size()) name = name.substr(colon + 1);
  }
  std::map<std::string, int> uses;
  for (const auto& name : stripped) ++uses[name];
  std::vector<std::string> kept;
  bool changed = false;
  for (size_t m = 0; m < stripped.size(); ++m) {
    if (stripped[m] == take.names[m]) continue;
    if (uses[stripped[m]] > 1) {
      kept.push_back(take.names[m]);
      stripped[m] = take.names[m];
    } else {
      changed = true;
    }
  }
  if (!kept.empty())
    take.warnings.push_back(
        fmt::format("{} label(s) keep their subject prefix, as their names without it would be "
                    "equal: {}",
                    kept.size(), fmt::join(kept, ", ")));
  // A kept label can still meet a shortened one (`A:B:C` becomes `B:C`): then no name is shortened.
  if (std::set<std::string>(stripped.begin(), stripped.end()).size() != stripped.size()) return;
  if (!changed) return;
  take.labels = std::move(take.names);
  take.names = std::move(stripped);
}

Expected<MarkerTake> parse_trc(std::string_view text, const std::filesystem::path& path) {
  return catch_data_errors([&] { return parse_trc_or_throw(text, path); });
}

Expected<MarkerTake> load_trc(const std::filesystem::path& path) {
  auto content = read_input_file(path);
  if (!content) return content.error();
  return parse_trc(*content, path);
}

std::string trc_text(const MarkerTake& take, std::string_view file_name) {
  if (auto reason = unwritable_reason(take, "\t\r\n")) throw std::invalid_argument("trc_text: " + *reason);
  const size_t frame_count = take.frames.size();
  std::string text = fmt::format("PathFileType\t4\t(X/Y/Z)\t{}\n", file_name);
  text += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  text += fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", take.rate, take.rate, frame_count, take.names.size(),
                      take.units, take.rate, take.first_frame, frame_count);
  text += "Frame#\tTime";
  for (const auto& name : take.names) text += fmt::format("\t{}\t\t", name);
  text += "\n\t";
  for (size_t m = 1; m <= take.names.size(); ++m) text += fmt::format("\tX{0}\tY{0}\tZ{0}", m);
  text += "\n\n";  // the blank line Motion Analysis writes before the data
  return text + take_rows(take, '\t');
}

std::string take_rows(const MarkerTake& take, char separator) {
  std::string text;
  for (size_t f = 0; f < take.frames.size(); ++f) {
    text += fmt::format("{}{}{:.6f}", static_cast<long long>(take.first_frame) + static_cast<long long>(f), separator,
                        static_cast<double>(f) / take.rate);
    for (const auto& p : take.frames[f]) {
      if (is_measured(p))
        text += fmt::format("{0}{1}{0}{2}{0}{3}", separator, p.x, p.y, p.z);
      else
        text += std::string(3, separator);
    }
    text += '\n';
  }
  return text;
}

Expected<bool> save_trc(const std::filesystem::path& path, const MarkerTake& take) {
  if (auto reason = unwritable_reason(take, "\t\r\n"))
    return Error{fmt::format("{}: cannot write: {}", path.string(), *reason)};
  return write_file_atomically(path, trc_text(take, path.filename().string()));
}

std::optional<double> millimetres_per_unit(std::string_view unit) {
  if (auto plain = millimetres_per(unit)) return plain;
  // "F U": a multiple of a unit.
  const size_t space = unit.find(' ');
  if (space == std::string_view::npos) return std::nullopt;
  const std::string factor_text(unit.substr(0, space));
  auto base = millimetres_per(unit.substr(space + 1));
  if (!base) return std::nullopt;
  char* end = nullptr;
  const double factor = std::strtod(factor_text.c_str(), &end);
  if (factor_text.empty() || end != factor_text.c_str() + factor_text.size() || !std::isfinite(factor) ||
      !(factor > 0.0))
    return std::nullopt;
  return factor * *base;
}

std::string scaled_unit(double factor, std::string_view unit) {
  if (factor == 1.0) return std::string(unit);
  return fmt::format("{:.4g} {}", factor, unit);
}

std::string_view base_unit(std::string_view unit) {
  const size_t space = unit.find(' ');
  return space == std::string_view::npos ? unit : unit.substr(space + 1);
}

std::string length_text(double length, std::string_view units) {
  if (millimetres_per(units)) return fmt::format("{:.3g} {}", length, units);
  auto scale = unit_scale(units, base_unit(units));
  if (!scale) return fmt::format("{:.3g} {}", length, units);
  return fmt::format("{:.3g} units ({:.3g} {})", length, length * *scale, base_unit(units));
}

Expected<double> unit_scale(std::string_view from, std::string_view to) {
  auto from_mm = millimetres_per_unit(from);
  auto to_mm = millimetres_per_unit(to);
  if (!from_mm)
    return Error{fmt::format("unknown unit '{}' (expected mm, cm, m or in, or a multiple: \"0.29 cm\")", from)};
  if (!to_mm) return Error{fmt::format("unknown unit '{}' (expected mm, cm, m or in, or a multiple: \"0.29 cm\")", to)};
  return *from_mm / *to_mm;
}

void convert_units(MarkerTake& take, std::string_view to) {
  auto scale = unit_scale(take.units, to);
  if (!scale) throw std::invalid_argument("convert_units: " + scale.error().message);
  for (auto& frame : take.frames)
    for (auto& p : frame) p *= *scale;
  take.units = std::string(to);
}

}  // namespace facewarp
