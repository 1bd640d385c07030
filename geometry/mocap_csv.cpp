// CSV takes: a small RFC 4180 field splitter per line, then the layout of mocap_csv.h on top of it.
#include "geometry/mocap_csv.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "geometry/file_io.h"
#include "geometry/mocap_text.h"

namespace facewarp {
namespace {

using mocap_text::parse_int;
using mocap_text::parse_number;
using mocap_text::split_lines;
using mocap_text::trim;

[[noreturn]] void fail(const std::filesystem::path& path, size_t line, const std::string& what) {
  if (line == 0) throw DataError(fmt::format("{}: {}", path.string(), what));
  throw DataError(fmt::format("{}:{}: {}", path.string(), line, what));
}

// The frame number of a data row, which must follow the take's last frame (the first row sets the
// take's first frame).
int next_frame_number(MarkerTake& take, const std::string& field, const std::filesystem::path& path, size_t line) {
  int frame;
  if (!parse_int(field, frame)) fail(path, line, fmt::format("frame number '{}' is not an integer", field));
  if (take.frames.empty()) take.first_frame = frame;
  long long previous = static_cast<long long>(take.first_frame) + static_cast<long long>(take.frames.size()) - 1;
  if (!take.frames.empty() && frame != previous + 1)
    fail(path, line, fmt::format("frame {} follows frame {}; frames must be consecutive", frame, previous));
  return frame;
}

// Marker m's sample from the three fields at `column`: missing (NaN) when any is empty or absent.
// `axes` names the components in errors ("xyz" or "XYZ", as the file's header writes them).
glm::dvec3 read_sample(const std::vector<std::string>& fields, size_t column, const MarkerTake& take, size_t m,
                       int frame, const char* axes, const std::filesystem::path& path, size_t line) {
  glm::dvec3 p;
  bool complete = true;
  for (int axis = 0; axis < 3; ++axis) {
    size_t at = column + static_cast<size_t>(axis);
    if (at >= fields.size() || fields[at].empty()) {
      complete = false;
      continue;
    }
    if (!parse_number(fields[at], p[axis]))
      fail(path, line,
           fmt::format("frame {}, marker '{}' {}: '{}' is not a number", frame, take.names[m], axes[axis], fields[at]));
  }
  return complete && is_measured(p) ? p : glm::dvec3(std::numeric_limits<double>::quiet_NaN());
}

// A last row without its line break and short of the columns is cut short (a copy interrupted): left
// out, with a warning, as TRC and C3D takes read as far as their data is whole.
void drop_cut_last_row(MarkerTake& take, std::string_view text, size_t last_fields, size_t columns) {
  const bool cut_in_a_row = !text.empty() && text.back() != '\n' && text.back() != '\r';
  if (cut_in_a_row && !take.frames.empty() && last_fields < columns) {
    take.warnings.push_back(
        fmt::format("the last row (frame {}) has {} of the {} fields and no line break: cut short, it is left out",
                    static_cast<long long>(take.first_frame) + static_cast<long long>(take.frames.size()) - 1,
                    last_fields, columns));
    take.frames.pop_back();
  }
}

// The fields of one line. Outside quotes, spaces around a field are dropped; a quoted field keeps
// everything between its quotes, with "" for a quote.
std::vector<std::string> split_fields(std::string_view line, const std::filesystem::path& path, size_t number) {
  std::vector<std::string> fields;
  size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) fail(path, number, "a quoted field is not closed on its line");
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',')
        fail(path, number, fmt::format("text after the closing quote of field {}", fields.size() + 1));
    } else {
      size_t end = line.find(',', i);
      if (end == std::string_view::npos) end = line.size();
      std::string_view raw = trim(line.substr(i, end - i));
      if (raw.find('"') != std::string_view::npos)
        fail(path, number, fmt::format("field {} has a quote but does not start with one", fields.size() + 1));
      field = std::string(raw);
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return fields;
}

bool known_units(std::string_view units) {
  return units == "mm" || units == "cm" || units == "m" || units == "in";
}

std::string lower(std::string_view text) {
  std::string result(text);
  for (char& c : result) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return result;
}

// Motive (OptiTrack) exports: a metadata row of key,value pairs, header rows that say what each column
// is (Type, Name, ID, Parent, the Position/Rotation row), the column row "Frame,Time (Seconds),X,Y,Z,...",
// then one data row per frame, an occluded sample as empty cells.
bool is_motive(const std::vector<std::string_view>& lines, size_t& first) {
  for (first = 0; first < lines.size(); ++first)
    if (!trim(lines[first]).empty()) break;
  if (first == lines.size()) return false;
  std::string line = lower(trim(lines[first]));
  return line.starts_with("format version,") || line.starts_with("\"format version\",");
}

bool blank_row(const std::vector<std::string>& fields) {
  for (const auto& field : fields)
    if (!field.empty()) return false;
  return true;
}

std::string cell(const std::vector<std::string>& row, size_t column) {
  return column < row.size() ? row[column] : std::string();
}

MarkerTake parse_motive_or_throw(const std::vector<std::string_view>& lines, std::string_view text,
                                 const std::filesystem::path& path, size_t metadata_index) {
  MarkerTake take;
  const size_t metadata_line = metadata_index + 1;
  auto metadata_fields = split_fields(lines[metadata_index], path, metadata_line);
  std::map<std::string, std::string> metadata;
  for (size_t k = 0; k + 1 < metadata_fields.size(); k += 2)
    if (!metadata_fields[k].empty()) metadata.emplace(lower(metadata_fields[k]), metadata_fields[k + 1]);
  auto value_of = [&](const char* key) -> const std::string* {
    auto found = metadata.find(key);
    return found == metadata.end() || found->second.empty() ? nullptr : &found->second;
  };
  const std::string* rate = value_of("export frame rate");
  const char* rate_key = "Export Frame Rate";
  if (!rate) {
    rate = value_of("capture frame rate");
    rate_key = "Capture Frame Rate";
  }
  if (!rate) fail(path, metadata_line, "the Motive metadata row has no Export Frame Rate or Capture Frame Rate");
  if (!parse_number(*rate, take.rate) || !std::isfinite(take.rate) || take.rate <= 0.0)
    fail(path, metadata_line, fmt::format("{} '{}' is not a positive number", rate_key, *rate));
  const std::string* units = value_of("length units");
  if (!units)
    fail(path, metadata_line, "the Motive metadata row has no Length Units (Millimeters, Centimeters or Meters)");
  const std::string unit_name = lower(*units);
  if (unit_name == "millimeters" || unit_name == "millimetres")
    take.units = "mm";
  else if (unit_name == "centimeters" || unit_name == "centimetres")
    take.units = "cm";
  else if (unit_name == "meters" || unit_name == "metres")
    take.units = "m";
  else
    fail(path, metadata_line,
         fmt::format("Length Units '{}' is not supported (Millimeters, Centimeters or Meters)", *units));

  // The header rows, each named in its first or (after an empty cell) second field.
  std::map<std::string, std::pair<std::vector<std::string>, size_t>> rows;  // row name -> fields, line
  std::vector<std::string> columns;
  size_t columns_line = 0;
  size_t i = metadata_index + 1;
  for (; i < lines.size(); ++i) {
    auto fields = split_fields(lines[i], path, i + 1);
    if (blank_row(fields)) continue;
    std::string label = lower(!fields[0].empty() ? fields[0] : cell(fields, 1));
    if (label == "frame") {
      columns = std::move(fields);
      columns_line = i + 1;
      ++i;
      break;
    }
    if (fields[0].empty() && cell(fields, 1).empty()) label = "kind";
    if (label != "type" && label != "name" && label != "id" && label != "parent" && label != "kind")
      fail(path, i + 1,
           fmt::format("expected a Motive header row (Type, Name, ID, Parent, the row of Position and Rotation, or "
                       "Frame,Time (Seconds),X,Y,Z,...), found '{}'",
                       !fields[0].empty() ? fields[0] : cell(fields, 1)));
    auto [found, inserted] = rows.try_emplace(label, std::move(fields), i + 1);
    if (!inserted)
      fail(path, i + 1,
           fmt::format("a second {} row (the first is line {})", label == "kind" ? "Position/Rotation" : label,
                       found->second.second));
  }
  if (columns.empty())
    fail(path, lines.size(), "file ends before the Motive column row 'Frame,Time (Seconds),X,Y,Z,...'");
  for (const auto& [needed, what] :
       {std::pair<const char*, const char*>{"type", "Type"}, {"name", "Name"}, {"kind", "Position/Rotation"}})
    if (!rows.count(needed))
      fail(path, columns_line, fmt::format("the Motive header has no {} row before the column row", what));
  const auto& types = rows["type"].first;
  const auto& names = rows["name"].first;
  const auto& kinds = rows["kind"].first;
  const size_t name_line = rows["name"].second;
  if (columns.size() < 3) fail(path, columns_line, "the column row has no data columns after Frame and Time");

  // Blocks of consecutive columns of one asset and one kind: a marker's Position X, Y, Z, a rigid body's
  // Rotation X, Y, Z, W, a Mean Marker Error column, ...
  std::vector<size_t> marker_columns;  // the X column of each marker read
  std::map<std::string, size_t> column_of_name;
  std::vector<std::string> unlabelled;
  std::vector<std::pair<std::string, std::vector<std::string>>> left_out;  // "Type 'Name'", its kinds
  for (size_t c = 2; c < columns.size();) {
    const std::string type = cell(types, c), name = cell(names, c), kind = cell(kinds, c);
    size_t end = c + 1;
    while (end < columns.size() && cell(types, end) == type && (cell(names, end) == name || cell(names, end).empty()) &&
           (cell(kinds, end) == kind || cell(kinds, end).empty()))
      ++end;
    if (type.empty()) {  // a column of no asset (Motive's TimeCode)
      c = end;
      continue;
    }
    const std::string ltype = lower(type), lkind = lower(kind);
    if (ltype == "marker" && lkind == "position") {
      std::string axes;
      for (size_t k = c; k < end; ++k) axes += (k > c ? "," : "") + columns[k];
      if (end - c != 3 || lower(columns[c]) != "x" || lower(columns[c + 1]) != "y" || lower(columns[c + 2]) != "z")
        fail(path, columns_line,
             fmt::format("columns {} to {} (marker '{}', Position) are '{}'; a marker's position is X,Y,Z", c + 1, end,
                         name, axes));
      if (name.empty()) fail(path, name_line, fmt::format("column {} is a marker with no name", c + 1));
      if (lower(name).starts_with("unlabeled") || lower(name).starts_with("unlabelled")) {
        unlabelled.push_back(name);
      } else {
        auto [found, inserted] = column_of_name.try_emplace(name, c);
        if (!inserted)
          fail(path, name_line,
               fmt::format("marker '{}' appears twice (columns {} and {})", name, found->second + 1, c + 1));
        marker_columns.push_back(c);
        take.names.push_back(name);
      }
    } else {
      std::string asset = fmt::format("{} '{}'", type, name);
      if (left_out.empty() || left_out.back().first != asset) left_out.push_back({asset, {}});
      left_out.back().second.push_back(kind.empty() ? "unnamed columns" : kind);
    }
    c = end;
  }
  if (take.names.empty())
    fail(path, columns_line,
         fmt::format("no labelled marker positions (Type Marker, Position X,Y,Z) in the Motive header{}",
                     unlabelled.empty() ? "" : fmt::format(" ({} unlabelled marker(s) only)", unlabelled.size())));
  if (!left_out.empty()) {
    std::vector<std::string> parts;
    for (const auto& [asset, what] : left_out) parts.push_back(fmt::format("{} ({})", asset, fmt::join(what, ", ")));
    take.warnings.push_back(fmt::format("{} Motive column group(s) that are not marker positions are left out: {}",
                                        left_out.size(), fmt::join(parts, "; ")));
  }
  if (!unlabelled.empty())
    take.warnings.push_back(
        fmt::format("{} unlabelled marker(s) are left out: {}", unlabelled.size(), fmt::join(unlabelled, ", ")));

  size_t last_fields = 0;
  for (; i < lines.size(); ++i) {
    const size_t line = i + 1;
    auto fields = split_fields(lines[i], path, line);
    if (blank_row(fields)) continue;
    last_fields = fields.size();
    const int frame = next_frame_number(take, fields[0], path, line);
    for (size_t k = columns.size(); k < fields.size(); ++k)
      if (!fields[k].empty())
        fail(path, line,
             fmt::format("{} fields, but the column row (line {}) names {}", fields.size(), columns_line,
                         columns.size()));
    auto& samples = take.frames.emplace_back(take.names.size());
    for (size_t m = 0; m < take.names.size(); ++m)
      samples[m] = read_sample(fields, marker_columns[m], take, m, frame, "XYZ", path, line);
  }
  drop_cut_last_row(take, text, last_fields, columns.size());
  if (take.frames.empty()) fail(path, 0, "no data rows after the Motive column row");
  int declared = 0;
  if (const std::string* total = value_of("total exported frames");
      total && parse_int(*total, declared) && declared != static_cast<int>(take.frames.size()))
    take.warnings.push_back(
        fmt::format("the metadata row declares {} exported frames; the file holds {}", declared, take.frames.size()));
  strip_subject_prefixes(take);
  return take;
}

MarkerTake parse_or_throw(std::string_view text, const std::filesystem::path& path) {
  auto lines = split_lines(text);
  if (size_t first; is_motive(lines, first)) return parse_motive_or_throw(lines, text, path, first);
  MarkerTake take;
  std::optional<size_t> rate_line, units_line;
  size_t i = 0;
  auto skippable = [&](size_t k) {
    std::string_view line = trim(lines[k]);
    return line.empty() || line.front() == '#';
  };
  // The header: rate and units, then the column line.
  std::vector<std::string> columns;
  size_t columns_line = 0;
  for (; i < lines.size(); ++i) {
    if (skippable(i)) continue;
    auto fields = split_fields(lines[i], path, i + 1);
    std::string key = lower(fields[0]);
    if (key == "rate" || key == "units") {
      if (fields.size() < 2 || fields[1].empty())
        fail(path, i + 1, fmt::format("'{}' needs a value in its second field", fields[0]));
      for (size_t k = 2; k < fields.size(); ++k)
        if (!fields[k].empty()) fail(path, i + 1, fmt::format("'{}' takes one value, found '{}' too", key, fields[k]));
      if (key == "rate") {
        if (rate_line) fail(path, i + 1, fmt::format("a second rate line (the first is line {})", *rate_line));
        if (!parse_number(fields[1], take.rate) || !std::isfinite(take.rate) || take.rate <= 0.0)
          fail(path, i + 1, fmt::format("rate '{}' is not a positive number", fields[1]));
        rate_line = i + 1;
      } else {
        if (units_line) fail(path, i + 1, fmt::format("a second units line (the first is line {})", *units_line));
        if (!known_units(fields[1]))
          fail(path, i + 1, fmt::format("unknown units '{}' (expected mm, cm, m or in)", fields[1]));
        take.units = fields[1];
        units_line = i + 1;
      }
      continue;
    }
    if (key == "frame") {
      columns = std::move(fields);
      columns_line = i + 1;
      ++i;
      break;
    }
    fail(path, i + 1,
         fmt::format("expected 'rate', 'units' or the column line starting with 'frame', found '{}'", fields[0]));
  }
  if (lines.empty() || (!rate_line && !units_line && columns.empty()))
    fail(path, 0, "empty file (no 'rate', 'units' or column line)");
  if (columns.empty()) fail(path, lines.size(), "file ends before the column line ('frame,time,NAME.x,...')");
  if (!rate_line) fail(path, columns_line, "no 'rate' line before the column line");
  if (!units_line) fail(path, columns_line, "no 'units' line before the column line");

  size_t first_value = 1;
  if (columns.size() > 1 && lower(columns[1]) == "time") first_value = 2;
  size_t value_columns = columns.size() - first_value;
  if (value_columns == 0) fail(path, columns_line, "no marker columns (NAME.x, NAME.y, NAME.z)");
  if (value_columns % 3 != 0)
    fail(path, columns_line,
         fmt::format("{} marker columns is not a multiple of three (NAME.x, NAME.y, NAME.z)", value_columns));
  std::map<std::string, size_t> marker_of_name;
  for (size_t c = first_value; c < columns.size(); c += 3) {
    std::string name;
    for (int axis = 0; axis < 3; ++axis) {
      const std::string& column = columns[c + static_cast<size_t>(axis)];
      static const char* const suffixes[] = {".x", ".y", ".z"};
      size_t dot = column.rfind('.');
      if (dot == std::string::npos || dot == 0 || lower(column.substr(dot)) != suffixes[axis])
        fail(path, columns_line,
             fmt::format("column {} is '{}'; expected a marker's {} column (NAME{})", c + static_cast<size_t>(axis) + 1,
                         column, "xyz"[axis], suffixes[axis]));
      std::string part = column.substr(0, dot);
      if (axis == 0) {
        name = part;
      } else if (part != name) {
        fail(path, columns_line,
             fmt::format("column {} is '{}' but follows '{}.x': a marker's x, y, z columns go together",
                         c + static_cast<size_t>(axis) + 1, column, name));
      }
    }
    auto [found, inserted] = marker_of_name.try_emplace(name, take.names.size());
    if (!inserted)
      fail(path, columns_line,
           fmt::format("marker name '{}' is used twice (markers {} and {})", name, found->second + 1,
                       take.names.size() + 1));
    take.names.push_back(name);
  }

  const size_t markers = take.names.size();
  size_t last_fields = 0;
  for (; i < lines.size(); ++i) {
    if (skippable(i)) continue;
    size_t line = i + 1;
    auto fields = split_fields(lines[i], path, line);
    last_fields = fields.size();
    const int frame = next_frame_number(take, fields[0], path, line);
    if (fields.size() > columns.size())
      fail(path, line,
           fmt::format("{} fields, but the column line (line {}) names {}", fields.size(), columns_line,
                       columns.size()));
    double time;
    if (first_value == 2 && fields.size() > 1 && !fields[1].empty() && !parse_number(fields[1], time))
      fail(path, line, fmt::format("frame {}: time '{}' is not a number", frame, fields[1]));
    auto& samples = take.frames.emplace_back(markers);
    for (size_t m = 0; m < markers; ++m)
      samples[m] = read_sample(fields, first_value + 3 * m, take, m, frame, "xyz", path, line);
  }
  drop_cut_last_row(take, text, last_fields, columns.size());
  if (take.frames.empty()) fail(path, 0, "no data rows after the column line");
  return take;
}

bool needs_quotes(const std::string& name) {
  return name.find_first_of(",\"#") != std::string::npos;
}

std::string quoted(const std::string& field) {
  if (!needs_quotes(field)) return field;
  std::string text = "\"";
  for (char c : field) text += c == '"' ? std::string("\"\"") : std::string(1, c);
  return text + "\"";
}

}  // namespace

Expected<MarkerTake> parse_csv_take(std::string_view text, const std::filesystem::path& path) {
  return catch_data_errors([&] { return parse_or_throw(text, path); });
}

Expected<MarkerTake> load_csv_take(const std::filesystem::path& path) {
  auto content = read_input_file(path);
  if (!content) return content.error();
  return parse_csv_take(*content, path);
}

std::string csv_take_text(const MarkerTake& take) {
  if (auto reason = unwritable_reason(take, "\r\n")) throw std::invalid_argument("csv_take_text: " + *reason);
  std::string text = fmt::format("rate,{}\nunits,{}\nframe,time", take.rate, take.units);
  for (const auto& name : take.names)
    for (const char* axis : {".x", ".y", ".z"}) text += "," + quoted(name + axis);
  text += '\n';
  return text + take_rows(take, ',');
}

Expected<bool> save_csv_take(const std::filesystem::path& path, const MarkerTake& take) {
  if (auto reason = unwritable_reason(take, "\r\n"))
    return Error{fmt::format("{}: cannot write: {}", path.string(), *reason)};
  return write_file_atomically(path, csv_take_text(take));
}

}  // namespace facewarp
