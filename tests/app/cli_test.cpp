// The command-line tool end to end: exit codes, messages, and files written (or not written).
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

struct Run {
  int exit_code;
  std::string output;  // stdout and stderr
};

Run run(const std::string& arguments) {
  std::string command = std::string(FACEWARP_BINARY) + " " + arguments + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  char buffer[4096];
  while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

TEST(Cli, TopologyOfTheDefaultScene) {
  auto dir = test::temporary_dir();
  auto result = run("topology " + quoted(test::source_dir() / "scenes/default.json") + " --out " +
                    quoted(dir / "control.obj") + " --picture " + quoted(dir / "topology.png") + " --report " +
                    quoted(dir / "report.json"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("Euler characteristic -2"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("auto: chose"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "control.obj"));
  EXPECT_TRUE(std::filesystem::exists(dir / "topology.png"));
  EXPECT_NE(read_file(dir / "report.json")->find("\"euler_characteristic\": -2"), std::string::npos);
}

TEST(Cli, BadSceneFailsWithoutWriting) {
  auto dir = test::temporary_dir();
  std::ofstream(dir / "bad.json") << "{\"format\": \"facewarp-scene\", \"version\": 1,\n \"mesh\": 3}\n";
  auto result = run("topology " + quoted(dir / "bad.json") + " --out " + quoted(dir / "control.obj"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("bad.json:2: expected a string, found number (mesh)"), std::string::npos) << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "control.obj"));

  std::ofstream(dir / "nomesh.json") << R"({"format": "facewarp-scene", "version": 1, "mesh": "none.obj"})";
  result = run("topology " + quoted(dir / "nomesh.json"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("none.obj: cannot open"), std::string::npos) << result.output;
}

TEST(Cli, UsageErrors) {
  EXPECT_EQ(run("").exit_code, 2);
  EXPECT_EQ(run("frobnicate").exit_code, 2);
  EXPECT_EQ(run("topology").exit_code, 2);
  auto result = run("topology x.json --colour red");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.output.find("unknown option '--colour'"), std::string::npos);
  EXPECT_EQ(run("help").exit_code, 0);
}

}  // namespace
}  // namespace facewarp
