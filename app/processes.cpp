#include "app/processes.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

extern char** environ;

namespace facewarp {

namespace {

int exit_code(int status) {
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
}

// Spawns `argv` with the file actions given; the process id.
Expected<pid_t> spawn(const std::vector<std::string>& argv, posix_spawn_file_actions_t& actions) {
  std::vector<std::string> words = argv;
  std::vector<char*> pointers;
  for (auto& word : words) pointers.push_back(word.data());
  pointers.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, words[0].c_str(), &actions, nullptr, pointers.data(), environ);
  if (error == ENOENT) return Error{argv[0] + " is not on the PATH"};
  if (error != 0) return Error{fmt::format("cannot start {}: {}", argv[0], std::strerror(error))};
  return pid;
}

}  // namespace

Expected<ProcessOutput> run_process(const std::vector<std::string>& argv) {
  if (argv.empty()) return Error{"no program to run"};
  int pipe_ends[2];
  if (::pipe2(pipe_ends, O_CLOEXEC) != 0) return Error{fmt::format("cannot run {}: {}", argv[0], std::strerror(errno))};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], STDERR_FILENO);
  auto pid = spawn(argv, actions);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_ends[1]);
  ProcessOutput result;
  if (pid) {
    char buffer[4096];
    for (;;) {
      const ssize_t got = ::read(pipe_ends[0], buffer, sizeof buffer);
      if (got > 0) result.output.append(buffer, static_cast<size_t>(got));
      if (got == 0 || (got < 0 && errno != EINTR)) break;
    }
  }
  ::close(pipe_ends[0]);
  if (!pid) return pid.error();
  int status = 0;
  while (::waitpid(*pid, &status, 0) < 0)
    if (errno != EINTR) return Error{fmt::format("waiting for {}: {}", argv[0], std::strerror(errno))};
  result.status = exit_code(status);
  return result;
}

Expected<long> start_process(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  if (argv.empty()) return Error{"no program to run"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  auto pid = spawn(argv, actions);
  posix_spawn_file_actions_destroy(&actions);
  if (!pid) return pid.error();
  return static_cast<long>(*pid);
}

std::optional<std::pair<long, int>> wait_for_any() {
  int status = 0;
  for (;;) {
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid > 0) return std::pair{static_cast<long>(pid), exit_code(status)};
    if (errno != EINTR) return std::nullopt;
  }
}

std::vector<std::string> video_command(const std::filesystem::path& pattern, double rate, int start_number,
                                       const std::filesystem::path& video) {
  return {"ffmpeg",
          "-nostdin",
          "-y",
          "-loglevel",
          "error",
          "-framerate",
          fmt::format("{}", rate),
          "-start_number",
          std::to_string(start_number),
          "-i",
          pattern.string(),
          "-c:v",
          "libx264",
          "-pix_fmt",
          "yuv420p",
          "-vf",
          "pad=ceil(iw/2)*2:ceil(ih/2)*2",
          video.string()};
}

std::filesystem::path this_executable() {
  std::error_code error;
  auto path = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path("facewarp") : path;
}

}  // namespace facewarp
