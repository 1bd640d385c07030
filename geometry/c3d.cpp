// C3D reader written from the C3D.org specification. The header and parameter section are read whole
// (both are small); point data is read one frame at a time, so memory stays bounded for long takes.
// Numbers are decoded by the file's processor type: Intel, DEC (VAX F_floating) or MIPS (big-endian).
// The writer produces the simplest file that mainstream readers take: Intel, float data, no analog.
#include "geometry/c3d.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "geometry/file_io.h"

namespace facewarp {
namespace {

constexpr size_t block_size = 512;
constexpr uint8_t c3d_key = 0x50;

enum class Processor { intel, dec, mips };

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw DataError(fmt::format("{}: {}", path.string(), what));
}

// Decodes integers and floats as the file's processor wrote them.
struct Decoder {
  Processor processor = Processor::intel;

  uint16_t u16(const uint8_t* p) const {
    if (processor == Processor::mips) return static_cast<uint16_t>(p[0] << 8 | p[1]);
    return static_cast<uint16_t>(p[1] << 8 | p[0]);
  }
  int16_t i16(const uint8_t* p) const { return static_cast<int16_t>(u16(p)); }

  double f32(const uint8_t* p) const {
    if (processor == Processor::mips) {
      uint32_t bits = uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3];
      return std::bit_cast<float>(bits);
    }
    if (processor == Processor::intel) {
      uint32_t bits = uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0];
      return std::bit_cast<float>(bits);
    }
    // VAX F_floating: two little-endian words, the first holding sign, exponent (bias 128) and the
    // high mantissa bits, with the hidden bit worth 0.5 rather than IEEE's 1. Decoding it directly
    // (instead of swapping words into an IEEE float and dividing by 4) keeps the largest exponents
    // finite and gives the exact value.
    uint32_t bits = uint32_t(p[1]) << 24 | uint32_t(p[0]) << 16 | uint32_t(p[3]) << 8 | p[2];
    int exponent = static_cast<int>((bits >> 23) & 0xFF);
    if (exponent == 0) return 0.0;  // zero (or the reserved operand, which no writer should emit)
    double mantissa = 1.0 + static_cast<double>(bits & 0x7FFFFF) / 8388608.0;
    double value = std::ldexp(mantissa, exponent - 129);
    return (bits >> 31) ? -value : value;
  }
};

struct Parameter {
  int type = 0;               // -1 char, 1 byte, 2 int16, 4 float
  std::vector<size_t> dims;   // empty for a scalar
  std::vector<uint8_t> data;  // raw, in the file's byte order
};

class Parameters {
 public:
  Parameters(const std::filesystem::path& path, const Decoder& decoder) : path_(path), decoder_(decoder) {}

  // Walks the group and parameter records of `section` (which starts with the 4-byte preamble).
  void parse(const std::vector<uint8_t>& section) {
    std::map<int, std::string> group_names;
    std::vector<std::pair<int, std::pair<std::string, Parameter>>> pending;
    size_t pos = 4;
    while (pos + 2 <= section.size()) {
      int name_length = std::abs(static_cast<int8_t>(section[pos]));  // negative means locked
      int group_id = static_cast<int8_t>(section[pos + 1]);
      if (name_length == 0 || group_id == 0) break;  // end of the records
      size_t name_at = pos + 2;
      size_t offset_at = name_at + static_cast<size_t>(name_length);
      need(section, offset_at + 2, pos, "name");
      std::string name = upper(std::string(reinterpret_cast<const char*>(&section[name_at]), name_length));
      int offset = decoder_.i16(&section[offset_at]);
      if (group_id < 0) {
        group_names[-group_id] = name;
      } else {
        size_t at = offset_at + 2;
        need(section, at + 2, pos, fmt::format("parameter {}", name));
        Parameter parameter;
        parameter.type = static_cast<int8_t>(section[at]);
        if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4)
          fail(path_, fmt::format("bad parameter section: parameter {} at byte {} has unknown type {}", name, pos,
                                  parameter.type));
        size_t dim_count = section[at + 1];
        at += 2;
        need(section, at + dim_count, pos, fmt::format("parameter {}", name));
        size_t bytes = static_cast<size_t>(std::abs(parameter.type));
        for (size_t d = 0; d < dim_count; ++d) {
          parameter.dims.push_back(section[at + d]);
          bytes *= section[at + d];
        }
        at += dim_count;
        need(section, at + bytes, pos, fmt::format("parameter {}'s data", name));
        parameter.data.assign(section.begin() + static_cast<std::ptrdiff_t>(at),
                              section.begin() + static_cast<std::ptrdiff_t>(at + bytes));
        pending.push_back({group_id, {name, std::move(parameter)}});
      }
      if (offset == 0) break;  // the last record says so
      if (offset < 0) fail(path_, fmt::format("bad parameter section: record at byte {} points backwards", pos));
      pos = offset_at + static_cast<size_t>(offset);
    }
    // A parameter may precede its group's record, so names are attached once all are read.
    for (auto& [group_id, named] : pending) {
      auto group = group_names.find(group_id);
      if (group != group_names.end()) parameters_[group->second + ":" + named.first] = std::move(named.second);
    }
  }

  const Parameter* find(const std::string& key) const {
    auto it = parameters_.find(key);
    return it == parameters_.end() ? nullptr : &it->second;
  }

  // The first value of a numeric parameter, as a double.
  bool number(const std::string& key, double& value) const {
    const Parameter* parameter = find(key);
    if (!parameter || parameter->data.empty()) return false;
    switch (parameter->type) {
      case 1:
        value = parameter->data[0];
        return true;
      case 2:
        if (parameter->data.size() < 2) return false;
        value = decoder_.i16(parameter->data.data());
        return true;
      case 4:
        if (parameter->data.size() < 4) return false;
        value = decoder_.f32(parameter->data.data());
        return true;
      default:
        return false;
    }
  }

  // int16 word `index` read as unsigned: counts in C3D go up to 65535.
  bool word(const std::string& key, size_t index, uint16_t& value) const {
    const Parameter* parameter = find(key);
    if (!parameter || parameter->type != 2 || parameter->data.size() < 2 * (index + 1)) return false;
    value = decoder_.u16(&parameter->data[2 * index]);
    return true;
  }

  // A character array of dims [length, count...]: its strings, trimmed of spaces and NULs.
  std::vector<std::string> strings(const std::string& key) const {
    const Parameter* parameter = find(key);
    if (!parameter || parameter->type != -1) return {};
    size_t length = parameter->dims.empty() ? parameter->data.size() : parameter->dims[0];
    std::vector<std::string> result;
    if (length == 0) return result;
    for (size_t at = 0; at + length <= parameter->data.size(); at += length)
      result.push_back(trim(std::string(reinterpret_cast<const char*>(&parameter->data[at]), length)));
    return result;
  }

  static std::string upper(std::string text) {
    for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return text;
  }
  static std::string trim(std::string text) {
    auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t'; };
    while (!text.empty() && blank(text.back())) text.pop_back();
    size_t start = 0;
    while (start < text.size() && blank(text[start])) ++start;
    return text.substr(start);
  }

 private:
  void need(const std::vector<uint8_t>& section, size_t end, size_t record, const std::string& what) const {
    if (end > section.size())
      fail(path_,
           fmt::format("bad parameter section: {} of the record at byte {} runs past the section's end ({} bytes)",
                       what, record, section.size()));
  }

  const std::filesystem::path& path_;
  const Decoder& decoder_;
  std::map<std::string, Parameter> parameters_;
};

// Empty and repeated labels, and points beyond the labels, get "point<n>" (made unique in turn).
std::vector<std::string> unique_names(std::vector<std::string> labels, size_t count) {
  labels.resize(count);
  std::set<std::string> taken;
  std::vector<bool> keep(count);
  for (size_t i = 0; i < count; ++i) keep[i] = !labels[i].empty() && taken.insert(labels[i]).second;
  for (size_t i = 0; i < count; ++i) {
    if (keep[i]) continue;
    std::string name = fmt::format("point{}", i + 1);
    for (int suffix = 2; taken.count(name); ++suffix) name = fmt::format("point{}_{}", i + 1, suffix);
    taken.insert(name);
    labels[i] = name;
  }
  return labels;
}

std::string units_of(const std::filesystem::path& path, const Parameters& parameters) {
  auto values = parameters.strings("POINT:UNITS");
  if (values.empty() || values[0].empty()) return "mm";
  std::string units = values[0];
  std::string lower;
  for (char c : units) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* known : {"mm", "cm", "m", "in"})
    if (lower == known) return lower;
  fail(path, fmt::format("POINT:UNITS '{}' is not supported (mm, cm, m or in)", units));
}

MarkerTake read_c3d_or_throw(std::istream& file, const std::filesystem::path& path) {
  file.seekg(0, std::ios::end);
  const auto file_size = static_cast<uint64_t>(std::max<std::streamoff>(file.tellg(), 0));
  file.clear();
  auto read_at = [&](size_t offset, size_t size) {
    std::vector<uint8_t> bytes(size);
    file.seekg(static_cast<std::streamoff>(offset));
    file.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    bytes.resize(file ? size : static_cast<size_t>(file.gcount()));
    file.clear();
    return bytes;
  };

  std::vector<uint8_t> header = read_at(0, block_size);
  if (header.size() < 2 || header[1] != c3d_key)
    fail(path, "not a C3D file (the header's second byte is not the 0x50 key)");
  if (header.size() < block_size) fail(path, "truncated file: the header block is cut short");
  size_t parameter_block = header[0];
  if (parameter_block == 0) fail(path, "bad parameter section: the header gives block 0 for it");

  std::vector<uint8_t> preamble = read_at((parameter_block - 1) * block_size, 4);
  if (preamble.size() < 4) fail(path, fmt::format("truncated file: parameter block {} is absent", parameter_block));
  Decoder decoder;
  switch (preamble[3]) {
    case 84:
      decoder.processor = Processor::intel;
      break;
    case 85:
      decoder.processor = Processor::dec;
      break;
    case 86:
      decoder.processor = Processor::mips;
      break;
    default:
      fail(path, fmt::format("unknown processor type {} (84 Intel, 85 DEC, 86 MIPS expected)", preamble[3]));
  }
  size_t parameter_blocks = preamble[2];
  if (parameter_blocks == 0) fail(path, "bad parameter section: its block count is 0");
  std::vector<uint8_t> section = read_at((parameter_block - 1) * block_size, parameter_blocks * block_size);
  if (section.size() < parameter_blocks * block_size)
    fail(path, fmt::format("truncated file: the parameter section ({} blocks) is cut short", parameter_blocks));
  Parameters parameters(path, decoder);
  parameters.parse(section);

  auto header_word = [&](size_t word) { return decoder.u16(&header[2 * (word - 1)]); };
  uint16_t word = 0;
  double number = 0.0;
  size_t points = parameters.word("POINT:USED", 0, word) ? word : header_word(2);
  double scale = parameters.number("POINT:SCALE", number) ? number : decoder.f32(&header[12]);
  double rate = parameters.number("POINT:RATE", number) ? number : decoder.f32(&header[20]);
  // The data start: POINT:DATA_START, or the header's word 9 where the parameter is absent or 0 (as
  // mainstream readers do; some writers leave the parameter 0).
  std::vector<std::string> warnings;
  size_t data_block = header_word(9);
  if (parameters.word("POINT:DATA_START", 0, word)) {
    if (word != 0)
      data_block = word;
    else if (data_block != 0)
      warnings.push_back(fmt::format("POINT:DATA_START is 0; the header's data start (block {}) is used", data_block));
  }
  if (!(rate > 0.0) || !std::isfinite(rate)) fail(path, fmt::format("the point rate {} is not positive", rate));
  if (!std::isfinite(scale) || scale == 0.0) fail(path, fmt::format("POINT:SCALE {} is not usable", scale));
  if (data_block == 0) fail(path, "the data start block is 0 (POINT:DATA_START and the header's word 9)");
  if (points == 0) fail(path, "the file holds no 3D points (POINT:USED is 0)");
  bool float_data = scale < 0.0;

  // Analog samples per point frame: ANALOG:USED channels at ANALOG:RATE / POINT:RATE samples each,
  // falling back on the header's total, which older writers alone fill in.
  size_t analog_values = header_word(3);
  double analog_rate = 0.0;
  if (parameters.word("ANALOG:USED", 0, word) && parameters.number("ANALOG:RATE", analog_rate) && analog_rate > 0.0) {
    double per_frame = std::round(analog_rate / rate);
    if (!(per_frame <= 65535.0))
      fail(path, fmt::format("ANALOG:RATE {} gives an impossible {} analog samples per frame", analog_rate, per_frame));
    analog_values = word * static_cast<size_t>(per_frame);
  }

  // Frame range: the TRIAL fields hold 32-bit frame numbers as two words; otherwise the header's
  // 16-bit words, with POINT:FRAMES (a float, or an unsigned word) for takes the header cannot count.
  int64_t first_frame = header_word(4);
  int64_t frame_count = int64_t(header_word(5)) - first_frame + 1;
  uint16_t start_low, start_high, end_low, end_high;
  if (parameters.word("TRIAL:ACTUAL_START_FIELD", 0, start_low) &&
      parameters.word("TRIAL:ACTUAL_START_FIELD", 1, start_high) &&
      parameters.word("TRIAL:ACTUAL_END_FIELD", 0, end_low) && parameters.word("TRIAL:ACTUAL_END_FIELD", 1, end_high)) {
    first_frame = int64_t(start_high) << 16 | start_low;
    frame_count = (int64_t(end_high) << 16 | end_low) - first_frame + 1;
  } else if (const Parameter* frames = parameters.find("POINT:FRAMES")) {
    if (frames->type == 4 && parameters.number("POINT:FRAMES", number)) {
      if (!(number >= 0.0 && number <= double(std::numeric_limits<int>::max())))
        fail(path, fmt::format("POINT:FRAMES {} is not a frame count", number));
      frame_count = std::llround(number);
    } else if (header_word(5) == 0xFFFF && parameters.word("POINT:FRAMES", 0, word))
      frame_count = word;
  }
  if (frame_count <= 0) fail(path, fmt::format("no frames (first frame {}, frame count {})", first_frame, frame_count));
  if (first_frame > std::numeric_limits<int>::max() || first_frame + frame_count - 1 > std::numeric_limits<int>::max())
    fail(path, fmt::format("frame numbers beyond {} are not supported", std::numeric_limits<int>::max()));

  size_t value_size = float_data ? 4 : 2;
  size_t frame_bytes = (points * 4 + analog_values) * value_size;
  // Checked before anything is made per point or allocated for the frames, so that a corrupt count
  // cannot ask for more time or memory than the file could fill.
  const uint64_t data_offset = uint64_t(data_block - 1) * block_size;
  if (data_offset + frame_bytes > file_size)
    fail(path, fmt::format("truncated file: frame {} (1 of {}) is cut short", first_frame, frame_count));
  MarkerTake take;
  take.rate = rate;
  take.units = units_of(path, parameters);
  take.first_frame = static_cast<int>(first_frame);
  std::vector<std::string> labels;
  for (int n = 1; labels.size() < points; ++n) {
    auto more = parameters.strings(n == 1 ? "POINT:LABELS" : fmt::format("POINT:LABELS{}", n));
    if (more.empty()) break;
    labels.insert(labels.end(), more.begin(), more.end());
  }
  labels.resize(points);
  take.names = unique_names(labels, points);

  // Points that are not markers: the model outputs that Vicon Nexus (Plug-in Gait) and other writers
  // list in POINT:ANGLES, FORCES, MOMENTS, POWERS, SCALARS and REACTIONS, and in any further list that
  // POINT:TYPE_GROUPS names. They hold angles, forces and the like, not positions.
  std::map<std::string, std::string> list_of;  // point label -> the list naming it
  std::set<std::string> lists = {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"};
  for (const auto& entry : parameters.strings("POINT:TYPE_GROUPS")) {
    std::string list = Parameters::upper(entry);
    if (!list.empty() && !list.starts_with("LABELS") && !list.starts_with("DESCRIPTIONS") && list != "UNITS")
      lists.insert(list);
  }
  for (const auto& list : lists)
    for (int n = 1;; ++n) {
      auto more = parameters.strings(n == 1 ? "POINT:" + list : fmt::format("POINT:{}{}", list, n));
      if (more.empty()) break;
      for (auto& name : more)
        if (!name.empty()) list_of.emplace(name, list);
    }
  // A list may name a point with or without its label's subject prefix.
  auto listing = [&](const std::string& label) -> const std::string* {
    if (label.empty()) return nullptr;
    auto found = list_of.find(label);
    if (found == list_of.end() && label.find(':') != std::string::npos)
      found = list_of.find(label.substr(label.find(':') + 1));
    return found == list_of.end() ? nullptr : &found->second;
  };
  std::vector<size_t> kept;
  std::vector<std::string> left_out, found_lists;
  for (size_t m = 0; m < points; ++m) {
    if (const std::string* list = listing(labels[m])) {
      left_out.push_back(labels[m]);
      if (std::find(found_lists.begin(), found_lists.end(), *list) == found_lists.end()) found_lists.push_back(*list);
    } else {
      kept.push_back(m);
    }
  }
  if (kept.empty())
    fail(path, fmt::format("the file holds no markers: all {} points are listed in POINT:{} (angles, forces and "
                           "other model outputs)",
                           points, fmt::join(found_lists, ", ")));
  if (!left_out.empty()) {
    std::vector<std::string> names;
    for (size_t m : kept) names.push_back(take.names[m]);
    take.names = std::move(names);
    warnings.push_back(fmt::format("{} point(s) that are not markers (listed in POINT:{}) are left out: {}",
                                   left_out.size(), fmt::join(found_lists, ", "), fmt::join(left_out, ", ")));
  }

  // Frames the file declares but does not hold whole are left out, with a warning (as mainstream readers
  // return the frames present).
  const uint64_t whole_frames = (file_size - data_offset) / frame_bytes;
  if (uint64_t(frame_count) > whole_frames) {
    warnings.push_back(
        fmt::format("the file declares {} frames but holds {} whole: frames {} to {} are missing (is it cut short?)",
                    frame_count, whole_frames, first_frame + int64_t(whole_frames), first_frame + frame_count - 1));
    frame_count = static_cast<int64_t>(whole_frames);
  }
  take.warnings = std::move(warnings);
  strip_subject_prefixes(take);
  std::vector<uint8_t> buffer(frame_bytes);
  take.frames.reserve(static_cast<size_t>(frame_count));
  file.seekg(static_cast<std::streamoff>((data_block - 1) * block_size));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double integer_scale = std::abs(scale);
  for (int64_t f = 0; f < frame_count; ++f) {
    file.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(frame_bytes));
    if (!file)
      fail(path, fmt::format("truncated file: frame {} ({} of {}) is cut short", first_frame + f, f + 1, frame_count));
    std::vector<glm::dvec3> frame(kept.size());
    for (size_t k = 0; k < kept.size(); ++k) {
      const size_t m = kept[k];
      const uint8_t* p = &buffer[m * 4 * value_size];
      if (float_data) {
        if (decoder.f32(p + 12) < 0.0)
          frame[k] = glm::dvec3(nan);
        else
          frame[k] = glm::dvec3(decoder.f32(p), decoder.f32(p + 4), decoder.f32(p + 8));
      } else {
        // The residual word holds the camera mask in its high byte and the residual in its low byte;
        // the whole word negative marks a missing sample. Testing the low byte alone would miss the
        // 0x8000 that some writers use (BTK's integer rewrite of ADemo1 flags samples so, which its
        // float rewrite flags with -32768.0) and would drop valid samples with residuals of 128-255.
        if (decoder.i16(p + 6) < 0)
          frame[k] = glm::dvec3(nan);
        else
          frame[k] = glm::dvec3(decoder.i16(p), decoder.i16(p + 2), decoder.i16(p + 4)) * integer_scale;
      }
    }
    take.frames.push_back(std::move(frame));
  }
  return take;
}

}  // namespace

Expected<MarkerTake> load_c3d(const std::filesystem::path& path) {
  auto content = read_input_file(path);
  if (!content) return content.error();
  return parse_c3d(*content, path);
}

Expected<MarkerTake> parse_c3d(std::string_view bytes, const std::filesystem::path& path) {
  std::istringstream stream{std::string(bytes)};
  return catch_data_errors([&] { return read_c3d_or_throw(stream, path); });
}

namespace {

// The writer's side: Intel byte order, float point data.
void put_u16(std::string& out, uint16_t value) {
  out += static_cast<char>(value & 0xFF);
  out += static_cast<char>(value >> 8);
}
void put_f32(std::string& out, float value) {
  uint32_t bits = std::bit_cast<uint32_t>(value);
  for (int i = 0; i < 4; ++i) out += static_cast<char>((bits >> (8 * i)) & 0xFF);
}

// Group and parameter records, each followed by the offset that leads to the next.
class ParameterWriter {
 public:
  void group(int id, const std::string& name) {
    std::string record;
    record += static_cast<char>(name.size());
    record += static_cast<char>(-id);
    record += name;
    put_u16(record, 3);  // the offset word, a zero description length, then the next record
    record += '\0';
    section_ += record;
  }
  void words(int group, const std::string& name, const std::vector<uint16_t>& values, bool scalar) {
    std::string data;
    for (uint16_t value : values) put_u16(data, value);
    parameter(group, name, 2, scalar ? std::vector<size_t>{} : std::vector<size_t>{values.size()}, data);
  }
  void real(int group, const std::string& name, float value) {
    std::string data;
    put_f32(data, value);
    parameter(group, name, 4, {}, data);
  }
  // Strings padded with spaces to the longest (at least 1): a [length, count] array, or [length] for a
  // single string where `array` is false.
  void strings(int group, const std::string& name, const std::vector<std::string>& values, bool array) {
    size_t length = 1;
    for (const auto& value : values) length = std::max(length, value.size());
    std::string data;
    for (const auto& value : values) data += value + std::string(length - value.size(), ' ');
    parameter(group, name, -1, array ? std::vector<size_t>{length, values.size()} : std::vector<size_t>{length}, data);
  }
  const std::string& section() const { return section_; }

 private:
  void parameter(int group, const std::string& name, int type, const std::vector<size_t>& dims,
                 const std::string& data) {
    std::string body;
    body += static_cast<char>(type);
    body += static_cast<char>(dims.size());
    for (size_t dim : dims) body += static_cast<char>(dim);
    body += data;
    body += '\0';  // no description
    section_ += static_cast<char>(name.size());
    section_ += static_cast<char>(group);
    section_ += name;
    put_u16(section_, static_cast<uint16_t>(body.size() + 2));
    section_ += body;
  }
  std::string section_;
};

// Why the take cannot be written as C3D, or nothing.
std::optional<std::string> c3d_unwritable_reason(const MarkerTake& take) {
  const std::string_view forbidden("\t\r\n\0", 4);
  if (auto reason = unwritable_reason(take, forbidden)) return reason;
  if (!take.labels.empty()) {
    if (take.labels.size() != take.names.size())
      return fmt::format("the take has {} labels for {} markers", take.labels.size(), take.names.size());
    std::set<std::string> seen;
    for (size_t m = 0; m < take.labels.size(); ++m) {
      const std::string& label = take.labels[m];
      if (label.empty() || label.find_first_of(forbidden) != std::string::npos || label.front() == ' ' ||
          label.back() == ' ')
        return fmt::format("marker '{}' has an empty or badly formed label '{}'", take.names[m], label);
      if (!seen.insert(label).second) return fmt::format("label '{}' is used twice", label);
    }
  }
  for (size_t m = 0; m < take.names.size(); ++m)
    if (take.label(m).size() > 255) return fmt::format("label '{}' is longer than 255 characters", take.label(m));
  if (take.names.size() > 65535) return fmt::format("{} markers; C3D holds at most 65535", take.names.size());
  if (take.first_frame < 0) return fmt::format("first frame {} is negative", take.first_frame);
  if (static_cast<int64_t>(take.first_frame) + static_cast<int64_t>(take.frames.size()) - 1 > 0x7FFFFFFF)
    return "frame numbers beyond 2147483647";
  if (!(take.rate <= std::numeric_limits<float>::max())) return fmt::format("rate {} is beyond a float", take.rate);
  const double largest = std::numeric_limits<float>::max();
  for (size_t f = 0; f < take.frames.size(); ++f)
    for (size_t m = 0; m < take.names.size(); ++m) {
      const glm::dvec3& p = take.frames[f][m];
      if (is_measured(p) && (std::abs(p.x) > largest || std::abs(p.y) > largest || std::abs(p.z) > largest))
        return fmt::format("frame {}, marker '{}': a value is beyond a float",
                           static_cast<int64_t>(take.first_frame) + static_cast<int64_t>(f), take.names[m]);
    }
  return std::nullopt;
}

std::string c3d_bytes_unchecked(const MarkerTake& take) {
  const size_t points = take.names.size();
  const size_t frames = take.frames.size();
  const int64_t first = take.first_frame, last = first + static_cast<int64_t>(frames) - 1;
  constexpr int point_group = 1, analog_group = 2, trial_group = 3;

  ParameterWriter parameters;
  parameters.group(point_group, "POINT");
  parameters.words(point_group, "USED", {static_cast<uint16_t>(points)}, true);
  if (frames <= 65535)
    parameters.words(point_group, "FRAMES", {static_cast<uint16_t>(frames)}, true);
  else
    parameters.real(point_group, "FRAMES", static_cast<float>(frames));
  parameters.real(point_group, "SCALE", -1.0f);  // negative: float data
  parameters.real(point_group, "RATE", static_cast<float>(take.rate));
  const size_t data_start_at = parameters.section().size() + 1 + 1 + 10 + 2 + 2;  // the DATA_START word
  parameters.words(point_group, "DATA_START", {0}, true);                         // filled in below
  parameters.strings(point_group, "UNITS", {take.units}, false);
  std::vector<std::string> labels;
  for (size_t m = 0; m < points; ++m) labels.push_back(take.label(m));
  for (size_t at = 0, n = 1; at < points; at += 255, ++n) {
    std::vector<std::string> part(labels.begin() + static_cast<std::ptrdiff_t>(at),
                                  labels.begin() + static_cast<std::ptrdiff_t>(std::min(points, at + 255)));
    parameters.strings(point_group, n == 1 ? "LABELS" : fmt::format("LABELS{}", n), part, true);
  }
  parameters.group(analog_group, "ANALOG");
  parameters.words(analog_group, "USED", {0}, true);
  parameters.real(analog_group, "RATE", static_cast<float>(take.rate));
  parameters.group(trial_group, "TRIAL");
  auto field = [](int64_t frame) {
    return std::vector<uint16_t>{static_cast<uint16_t>(frame & 0xFFFF), static_cast<uint16_t>(frame >> 16)};
  };
  parameters.words(trial_group, "ACTUAL_START_FIELD", field(first), false);
  parameters.words(trial_group, "ACTUAL_END_FIELD", field(last), false);

  std::string section = "\x01\x50";
  section += '\0';                   // the block count, below
  section += static_cast<char>(84);  // Intel
  section += parameters.section();
  section += std::string(2, '\0');  // a record with no name ends the section
  const size_t parameter_blocks = (section.size() + block_size - 1) / block_size;
  if (parameter_blocks > 255) throw std::invalid_argument("c3d_bytes: the labels need more than 255 parameter blocks");
  section.resize(parameter_blocks * block_size, '\0');
  section[2] = static_cast<char>(parameter_blocks);
  const size_t data_block = 2 + parameter_blocks;
  if (data_block > 65535) throw std::invalid_argument("c3d_bytes: the parameter section is too long");
  section[4 + data_start_at] = static_cast<char>(data_block & 0xFF);
  section[4 + data_start_at + 1] = static_cast<char>(data_block >> 8);

  std::string header;
  header += static_cast<char>(2);  // the parameter section's block
  header += static_cast<char>(c3d_key);
  put_u16(header, static_cast<uint16_t>(points));
  put_u16(header, 0);  // analog measurements per frame
  // 16-bit frame numbers where they fit; TRIAL:ACTUAL_START_FIELD and ACTUAL_END_FIELD hold them all.
  const int64_t header_first = std::clamp<int64_t>(first, 1, 65535);
  put_u16(header, static_cast<uint16_t>(header_first));
  put_u16(header,
          static_cast<uint16_t>(std::clamp<int64_t>(header_first + static_cast<int64_t>(frames) - 1, 1, 65535)));
  put_u16(header, 10);  // the largest interpolation gap
  put_f32(header, -1.0f);
  put_u16(header, static_cast<uint16_t>(data_block));
  put_u16(header, 0);  // analog samples per frame
  put_f32(header, static_cast<float>(take.rate));
  header.resize(block_size, '\0');

  std::string bytes = header + section;
  bytes.reserve(bytes.size() + frames * points * 16 + block_size);
  for (const auto& frame : take.frames)
    for (const auto& p : frame) {
      const bool measured = is_measured(p);
      put_f32(bytes, measured ? static_cast<float>(p.x) : 0.0f);
      put_f32(bytes, measured ? static_cast<float>(p.y) : 0.0f);
      put_f32(bytes, measured ? static_cast<float>(p.z) : 0.0f);
      put_f32(bytes, measured ? 0.0f : -1.0f);  // the residual: negative for a missing sample
    }
  bytes.resize((bytes.size() + block_size - 1) / block_size * block_size, '\0');
  return bytes;
}

}  // namespace

std::string c3d_bytes(const MarkerTake& take) {
  if (auto reason = c3d_unwritable_reason(take)) throw std::invalid_argument("c3d_bytes: " + *reason);
  return c3d_bytes_unchecked(take);
}

Expected<bool> save_c3d(const std::filesystem::path& path, const MarkerTake& take) {
  if (auto reason = c3d_unwritable_reason(take))
    return Error{fmt::format("{}: cannot write: {}", path.string(), *reason)};
  std::string bytes;
  try {
    bytes = c3d_bytes_unchecked(take);
  } catch (const std::invalid_argument& error) {
    return Error{fmt::format("{}: cannot write: {}", path.string(), error.what())};
  }
  return write_file_atomically(path, bytes);
}

}  // namespace facewarp
