#include "geometry/file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

namespace facewarp {

Expected<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open: " + std::strerror(errno)};
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) return Error{path.string() + ": read error"};
  return content.str();
}

Expected<bool> write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFileWriter writer;
  if (auto opened = writer.open(path); !opened) return opened;
  if (auto written = writer.write(content); !written) return written;
  return writer.commit();
}

AtomicFileWriter::~AtomicFileWriter() { abandon(); }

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
