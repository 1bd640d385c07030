#include "geometry/file_io.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <zlib.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

namespace facewarp {

Expected<std::string> read_file(const std::filesystem::path& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (!error && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    return Error{path.string() + ": not a regular file (" +
                 (std::filesystem::is_directory(status)               ? "a folder"
                  : status.type() == std::filesystem::file_type::fifo ? "a FIFO"
                                                                      : "a device or socket") +
                 ")"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open: " + std::strerror(errno)};
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) return Error{path.string() + ": read error"};
  return content.str();
}

double max_input_megabytes() {
  if (const char* text = std::getenv("FACEWARP_MAX_INPUT_MB")) {
    char* end = nullptr;
    const double value = std::strtod(text, &end);
    if (end != text && *end == '\0' && value > 0.0) return value;
  }
  return 4096.0;
}

std::filesystem::path without_gz(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension == ".gz" ? path.parent_path() / path.stem() : path;
}

Expected<std::string> read_input_file(const std::filesystem::path& path) {
  auto compressed = read_file(path);
  if (!compressed || without_gz(path) == path) return compressed;
  z_stream stream{};
  if (inflateInit2(&stream, 15 + 32) != Z_OK) return Error{path.string() + ": cannot start decompression"};
  stream.next_in = reinterpret_cast<Bytef*>(compressed->data());
  stream.avail_in = static_cast<uInt>(compressed->size());
  const double limit = max_input_megabytes() * 1024.0 * 1024.0;
  std::string out;
  std::vector<char> buffer(1 << 16);
  int status = Z_OK;
  while (status == Z_OK) {
    stream.next_out = reinterpret_cast<Bytef*>(buffer.data());
    stream.avail_out = static_cast<uInt>(buffer.size());
    status = inflate(&stream, Z_NO_FLUSH);
    out.append(buffer.data(), buffer.size() - stream.avail_out);
    if (static_cast<double>(out.size()) > limit) {
      inflateEnd(&stream);
      return Error{fmt::format("{}: decompresses to more than {:.0f} MB (FACEWARP_MAX_INPUT_MB raises the limit)",
                               path.string(), max_input_megabytes())};
    }
    if (status == Z_BUF_ERROR && stream.avail_in == 0) break;
  }
  inflateEnd(&stream);
  if (status != Z_STREAM_END) return Error{path.string() + ": not a complete gzip file"};
  return out;
}

Expected<bool> write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFileWriter writer;
  if (auto opened = writer.open(path); !opened) return opened;
  if (auto written = writer.write(content); !written) return written;
  return writer.commit();
}

bool process_alive(long pid) {
  return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

std::optional<long> parse_process_id(std::string_view digits) {
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  return std::stol(std::string(digits));
}

int remove_stale_temporaries(const std::filesystem::path& path) {
  const std::string prefix = path.filename().string() + ".tmp-";
  std::error_code error;
  int removed = 0;
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(prefix)) continue;
    const auto pid = parse_process_id(std::string_view(name).substr(prefix.size()));
    if (!pid || process_alive(*pid)) continue;
    std::error_code ignored;
    if (std::filesystem::remove(entry.path(), ignored)) ++removed;
  }
  return removed;
}

AtomicFileWriter::~AtomicFileWriter() {
  abandon();
}

void AtomicFileWriter::abandon() {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

Expected<bool> AtomicFileWriter::open(const std::filesystem::path& path) {
  abandon();
  if (path.has_parent_path()) {
    std::error_code error;
    std::filesystem::create_directories(path.parent_path(), error);
    if (error) return Error{path.string() + ": cannot create its folder: " + error.message()};
  }
  path_ = path;
  temporary_ = path;
  temporary_ += ".tmp-" + std::to_string(::getpid());
  fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd_ < 0) return Error{path.string() + ": cannot write: " + std::strerror(errno)};
  return true;
}

Expected<bool> AtomicFileWriter::write(std::string_view bytes) {
  if (fd_ < 0) return Error{path_.string() + ": write after the file was closed"};
  size_t written = 0;
  while (written < bytes.size()) {
    ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::string reason = std::strerror(errno);
      abandon();
      return Error{path_.string() + ": write failed: " + reason};
    }
    written += static_cast<size_t>(n);
  }
  return true;
}

Expected<bool> AtomicFileWriter::commit() {
  if (fd_ < 0) return Error{path_.string() + ": write after the file was closed"};
  int fd = fd_;
  fd_ = -1;
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    std::string reason = std::strerror(errno);
    std::filesystem::remove(temporary_);
    return Error{path_.string() + ": write failed: " + reason};
  }
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    std::string reason = std::strerror(errno);
    std::filesystem::remove(temporary_);
    return Error{path_.string() + ": cannot replace: " + reason};
  }
  return true;
}

}  // namespace facewarp
