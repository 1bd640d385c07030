// Helpers shared by the tests: where the third-party data and the project's files are, and a
// temporary folder per test.
#pragma once

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace facewarp::test {

inline std::filesystem::path data_dir() {
  if (const char* override_dir = std::getenv("FACEWARP_DATA_DIR")) return override_dir;
  return FACEWARP_DATA_DIR;
}
inline std::filesystem::path source_dir() {
  return FACEWARP_SOURCE_DIR;
}

// A fresh, empty folder for the running test, removed at the start of the next run.
inline std::filesystem::path temporary_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "facewarp-tests" /
                              (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A copy of the default scene (its scene file, mesh and take) in `dir`, so that saving touches nothing of
// the project's; returns the scene file.
inline std::filesystem::path copy_default_scene(const std::filesystem::path& dir) {
  for (const char* file : {"default.json", "default_head.obj", "default_take.trc"})
    std::filesystem::copy_file(source_dir() / "scenes" / file, dir / file);
  return dir / "default.json";
}

// A shell command's exit code and everything it printed (stdout and stderr).
struct Run {
  int exit_code = -1;
  std::string output;
};
inline Run run_command(const std::string& command) {
  Run result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) result.output.append(buffer, n);
  int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}
#ifdef FACEWARP_BINARY
// The facewarp executable with these arguments.
inline Run run(const std::string& arguments) {
  return run_command(std::string(FACEWARP_BINARY) + " " + arguments);
}
#endif
// `dir`/expressions with links to the named ICT expression meshes of the shared data (a subset keeps a
// test short).
inline std::filesystem::path link_ict_expressions(const std::filesystem::path& dir,
                                                  const std::vector<std::string>& names) {
  std::filesystem::create_directories(dir / "expressions");
  for (const auto& name : names)
    std::filesystem::create_symlink(data_dir() / "ict/expressions" / (name + ".obj.gz"),
                                    dir / "expressions" / (name + ".obj.gz"));
  return dir / "expressions";
}

inline std::string quoted(const std::filesystem::path& path) {
  return "'" + path.string() + "'";
}

// The largest distance between positions of the same index; infinite when the counts differ.
inline double largest_difference(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  if (a.size() != b.size()) return INFINITY;
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::distance(a[i], b[i]));
  return worst;
}

}  // namespace facewarp::test

// Skips the running test, with the reason, when a third-party data file is missing; fails instead
// when FACEWARP_DATA_REQUIRED=1 (as in CI, where the data must be there).
#define FACEWARP_REQUIRE_DATA(relative)                                                                             \
  do {                                                                                                              \
    auto facewarp_data_path = ::facewarp::test::data_dir() / (relative);                                            \
    if (!std::filesystem::exists(facewarp_data_path)) {                                                             \
      const char* required = std::getenv("FACEWARP_DATA_REQUIRED");                                                 \
      if (required && std::string(required) == "1") FAIL() << "required test data missing: " << facewarp_data_path; \
      GTEST_SKIP() << "third-party data not found: " << facewarp_data_path.string()                                 \
                   << " (set FACEWARP_DATA_DIR or the CMake variable of the same name)";                            \
    }                                                                                                               \
  } while (false)
