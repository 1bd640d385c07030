// Read speed and peak memory of the C3D reader on a large synthetic take. Writes an Intel C3D file of
// about the requested size (streamed frame by frame, so writing needs little memory), with the frame
// count in TRIAL:ACTUAL_START_FIELD/END_FIELD as long takes have it, then times load_c3d on it (and
// again into memory the process already holds) and reports the peak resident memory (getrusage) after
// the first read.
//   facewarp_c3d_read FILE.c3d SIZE_MB [--integer] [--markers N]
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "geometry/c3d.h"

namespace {

long peak_rss_kb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

class Block {
 public:
  void u8(uint8_t v) { bytes_.push_back(v); }
  void i8(int8_t v) { bytes_.push_back(static_cast<uint8_t>(v)); }
  void u16(uint16_t v) {
    bytes_.push_back(static_cast<uint8_t>(v & 0xFF));
    bytes_.push_back(static_cast<uint8_t>(v >> 8));
  }
  void f32(float v) {
    uint8_t raw[4];
    std::memcpy(raw, &v, 4);  // little-endian host, as the Intel processor type says
    bytes_.insert(bytes_.end(), raw, raw + 4);
  }
  void text(const std::string& s) { bytes_.insert(bytes_.end(), s.begin(), s.end()); }
  size_t size() const { return bytes_.size(); }
  void put_u16(size_t at, uint16_t v) {
    bytes_[at] = static_cast<uint8_t>(v & 0xFF);
    bytes_[at + 1] = static_cast<uint8_t>(v >> 8);
  }
  std::vector<uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

// Parameter records: name, group id, offset to the next record, then type, dimensions and data.
class Parameters {
 public:
  void group(const std::string& name, int8_t id) {
    begin(name, static_cast<int8_t>(-id));
    block_.u8(0);  // description length
    end();
  }
  template <class Write>
  void parameter(const std::string& name, int8_t group, int8_t type, std::vector<uint8_t> dims, Write write) {
    begin(name, group);
    block_.i8(type);
    block_.u8(static_cast<uint8_t>(dims.size()));
    for (uint8_t d : dims) block_.u8(d);
    write(block_);
    block_.u8(0);
    end();
  }
  std::vector<uint8_t> section(size_t blocks) {
    block_.put_u16(last_offset_, 0);  // the last record says so
    std::vector<uint8_t> bytes = {1, 0x50, static_cast<uint8_t>(blocks), 84};
    bytes.insert(bytes.end(), block_.bytes().begin(), block_.bytes().end());
    bytes.resize(blocks * 512, 0);
    return bytes;
  }

 private:
  void begin(const std::string& name, int8_t group) {
    block_.u8(static_cast<uint8_t>(name.size()));
    block_.i8(group);
    block_.text(name);
    offset_at_ = block_.size();
    block_.u16(0);
  }
  void end() {
    block_.put_u16(offset_at_, static_cast<uint16_t>(block_.size() - offset_at_));
    last_offset_ = offset_at_;
  }
  Block block_;
  size_t offset_at_ = 0, last_offset_ = 0;
};

void write_c3d(const std::string& path, size_t markers, size_t frames, bool integer) {
  const float scale = integer ? 0.05f : -0.05f;
  const size_t parameter_blocks = 8, data_block = 2 + parameter_blocks;
  Parameters parameters;
  parameters.group("POINT", 1);
  parameters.group("TRIAL", 2);
  parameters.parameter("USED", 1, 2, {}, [&](Block& b) { b.u16(static_cast<uint16_t>(markers)); });
  parameters.parameter("SCALE", 1, 4, {}, [&](Block& b) { b.f32(scale); });
  parameters.parameter("RATE", 1, 4, {}, [&](Block& b) { b.f32(120.0f); });
  parameters.parameter("DATA_START", 1, 2, {}, [&](Block& b) { b.u16(static_cast<uint16_t>(data_block)); });
  parameters.parameter("UNITS", 1, -1, {2}, [&](Block& b) { b.text("mm"); });
  parameters.parameter("LABELS", 1, -1, {8, static_cast<uint8_t>(markers)}, [&](Block& b) {
    for (size_t m = 0; m < markers; ++m) b.text(fmt::format("{:<8}", fmt::format("M{:03d}", m)));
  });
  auto two_words = [](uint32_t value) {
    return [value](Block& b) {
      b.u16(static_cast<uint16_t>(value & 0xFFFF));
      b.u16(static_cast<uint16_t>(value >> 16));
    };
  };
  parameters.parameter("ACTUAL_START_FIELD", 2, 2, {2}, two_words(1));
  parameters.parameter("ACTUAL_END_FIELD", 2, 2, {2}, two_words(static_cast<uint32_t>(frames)));

  Block header;
  header.u8(2);
  header.u8(0x50);
  header.u16(static_cast<uint16_t>(markers));
  header.u16(0);  // analog values per frame
  header.u16(1);
  header.u16(static_cast<uint16_t>(std::min<size_t>(frames, 65535)));
  header.u16(0);
  header.f32(scale);
  header.u16(static_cast<uint16_t>(data_block));
  header.u16(0);
  header.f32(120.0f);
  header.bytes().resize(512, 0);

  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(header.bytes().data()), 512);
  auto section = parameters.section(parameter_blocks);
  out.write(reinterpret_cast<const char*>(section.data()), static_cast<std::streamsize>(section.size()));
  Block frame;
  for (size_t f = 0; f < frames; ++f) {
    frame.bytes().clear();
    for (size_t m = 0; m < markers; ++m) {
      double t = 0.01 * static_cast<double>(f), phase = static_cast<double>(m);
      float x = static_cast<float>(500 * std::sin(phase) + 20 * std::sin(t + phase));
      float y = static_cast<float>(800 + 300 * std::cos(0.7 * phase) + 15 * std::cos(1.3 * t));
      float z = static_cast<float>(200 * std::sin(0.3 * phase) + 10 * std::sin(0.5 * t * phase));
      bool missing = (f + 7 * m) % 997 == 0;
      if (integer) {
        for (float v : {x, y, z}) frame.u16(static_cast<uint16_t>(static_cast<int16_t>(std::lround(v / 0.05f))));
        frame.u16(missing ? 0xFFFF : 0);
      } else {
        for (float v : {x, y, z}) frame.f32(v);
        frame.f32(missing ? -1.0f : 0.0f);
      }
    }
    out.write(reinterpret_cast<const char*>(frame.bytes().data()), static_cast<std::streamsize>(frame.size()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: facewarp_c3d_read FILE.c3d SIZE_MB [--integer] [--markers N]\n");
    return 2;
  }
  const std::string path = argv[1];
  const double megabytes = std::stod(argv[2]);
  bool integer = false;
  size_t markers = 100;
  for (int a = 3; a < argc; ++a) {
    if (std::string(argv[a]) == "--integer") integer = true;
    if (std::string(argv[a]) == "--markers" && a + 1 < argc) markers = std::stoul(argv[++a]);
  }
  const size_t frame_bytes = markers * 4 * (integer ? 2 : 4);
  const auto frames = static_cast<size_t>(megabytes * 1e6 / static_cast<double>(frame_bytes));
  write_c3d(path, markers, frames, integer);
  const long before = peak_rss_kb();
  const auto start = std::chrono::steady_clock::now();
  auto take = facewarp::load_c3d(path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!take) {
    std::fprintf(stderr, "%s\n", take.error().message.c_str());
    return 1;
  }
  const double file_mb = static_cast<double>(std::ifstream(path, std::ios::binary | std::ios::ate).tellg()) / 1e6;
  const double take_mb = static_cast<double>(take->frames.size() * markers * sizeof(glm::dvec3)) / 1e6;
  const size_t frames_read = take->frames.size();
  const double peak_mb = static_cast<double>(peak_rss_kb()) * 1024.0 / 1e6;
  // Again, into memory the process already has: the first read's time is mostly the kernel handing
  // out fresh pages for the positions.
  take = facewarp::MarkerTake{};
  const auto again = std::chrono::steady_clock::now();
  take = facewarp::load_c3d(path);
  const double warm_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - again).count();
  fmt::print(
      "{{\"file_mb\": {:.1f}, \"data\": \"{}\", \"markers\": {}, \"frames\": {}, \"seconds\": {:.3f}, "
      "\"mb_per_s\": {:.1f}, \"warm_mb_per_s\": {:.1f}, \"peak_rss_mb\": {:.1f}, \"rss_before_read_mb\": {:.1f}, "
      "\"positions_mb\": {:.1f}}}\n",
      file_mb, integer ? "integer" : "float", markers, frames_read, seconds, file_mb / seconds, file_mb / warm_seconds,
      peak_mb, static_cast<double>(before) * 1024.0 / 1e6, take_mb);
  return 0;
}
