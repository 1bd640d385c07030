// Whole-file reads and atomic writes. A save never leaves a half-written file: content goes to a
// temporary file beside the target, is flushed, and replaces the target with one rename. Missing
// folders on the way to the target are created.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "geometry/expected.h"

namespace facewarp {

// Regular files only: a folder, a FIFO or a device is refused by name (a FIFO would block the reader).
Expected<std::string> read_file(const std::filesystem::path& path);
// An input file as a reader takes it: read_file's, decompressed when its name ends in .gz (up to
// max_input_megabytes() decompressed: a small file can inflate to fill the memory).
Expected<std::string> read_input_file(const std::filesystem::path& path);
// 4096 MB, or $FACEWARP_MAX_INPUT_MB.
double max_input_megabytes();
// PATH without a final .gz (any case).
std::filesystem::path without_gz(const std::filesystem::path& path);
Expected<bool> write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Whether the process `pid` runs (or cannot be told: another user's).
bool process_alive(long pid);
// The process id that `digits` spell (the PID of a write's NAME.tmp-PID); nullopt for anything else.
std::optional<long> parse_process_id(std::string_view digits);
// Removes PATH.tmp-PID files that a killed write of PATH left (their process no longer runs); returns how
// many.
int remove_stale_temporaries(const std::filesystem::path& path);

// The same for content written piece by piece (a point cache as it is baked): open() creates PATH.tmp-PID,
// write() appends, commit() flushes and renames it onto PATH. A writer destroyed before commit() removes
// its temporary file, so the target is either the old file or the whole new one.
class AtomicFileWriter {
 public:
  AtomicFileWriter() = default;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  Expected<bool> open(const std::filesystem::path& path);
  Expected<bool> write(std::string_view bytes);
  Expected<bool> commit();

 private:
  void abandon();
  std::filesystem::path path_, temporary_;
  int fd_ = -1;
};

}  // namespace facewarp
