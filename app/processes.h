// Other programs run by the commands: a farm's workers (this executable again), Slurm's sbatch, squeue
// and scancel. Arguments are passed as they are (no shell); standard input is /dev/null.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/expected.h"

namespace facewarp {

struct ProcessOutput {
  int status = 0;      // the exit code; 128 + the signal for one killed
  std::string output;  // standard output and error together
};
// Runs `argv` (argv[0] looked up on the PATH) to its end. Fails when it cannot be started.
Expected<ProcessOutput> run_process(const std::vector<std::string>& argv);

// Starts `argv` with standard output and error appended to `log`; the caller waits for it
// (wait_for_any). Fails when it cannot be started.
Expected<long> start_process(const std::vector<std::string>& argv, const std::filesystem::path& log);
// Waits for one started process to end: its id and exit code (128 + the signal for one killed); nullopt
// when none is left.
std::optional<std::pair<long, int>> wait_for_any();

// ffmpeg's command line that encodes numbered PNG frames (`pattern`: DIR/frame_%04d.png, from
// `start_number`) at `rate` frames a second as H.264 into `video`: what `render --video` and a farm's
// assembly of a render run.
std::vector<std::string> video_command(const std::filesystem::path& pattern, double rate, int start_number,
                                       const std::filesystem::path& video);

// This executable's path (/proc/self/exe).
std::filesystem::path this_executable();

}  // namespace facewarp
