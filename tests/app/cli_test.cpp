// The command-line tool end to end: exit codes, messages, and files written (or not written).
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

TEST(Cli, TopologyOfTheDefaultScene) {
  auto dir = test::temporary_dir();
  auto result =
      run("topology " + quoted(test::source_dir() / "scenes/default.json") + " --out " + quoted(dir / "control.obj") +
          " --picture " + quoted(dir / "new/folder/topology.png") + " --report " + quoted(dir / "report.json"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("Euler characteristic -2"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("auto: chose"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "control.obj"));
  EXPECT_TRUE(std::filesystem::exists(dir / "new/folder/topology.png"));  // folders are created
  EXPECT_NE(read_file(dir / "report.json")->find("\"euler_characteristic\": -2"), std::string::npos);
}

TEST(Cli, BadSceneFailsWithoutWriting) {
  auto dir = test::temporary_dir();
  std::ofstream(dir / "bad.json") << "{\"format\": \"facewarp-scene\", \"version\": 1,\n \"mesh\": 3}\n";
  auto result = run("topology " + quoted(dir / "bad.json") + " --out " + quoted(dir / "control.obj"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("bad.json:2: expected a string, found number (mesh)"), std::string::npos)
      << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "control.obj"));

  std::ofstream(dir / "nomesh.json") << R"({"format": "facewarp-scene", "version": 1, "mesh": "none.obj"})";
  result = run("topology " + quoted(dir / "nomesh.json"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.output.find("none.obj: cannot open"), std::string::npos) << result.output;
}

TEST(Cli, SurfaceBindBakeAndBench) {
  auto dir = test::temporary_dir();
  auto scene = quoted(test::source_dir() / "scenes/default.json");
  auto surface = run("surface " + scene + " --obj " + quoted(dir / "surface.obj") + " --subdivisions 3");
  ASSERT_EQ(surface.exit_code, 0) << surface.output;
  EXPECT_NE(surface.output.find("G1 defect:"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "surface.obj"));

  auto bound = run("bind " + scene + " --report " + quoted(dir / "bind.json") + " --colored " +
                   quoted(dir / "bind.ply") + " --picture " + quoted(dir / "bind.png"));
  ASSERT_EQ(bound.exit_code, 0) << bound.output;
  EXPECT_NE(read_file(dir / "bind.json")->find("\"counts\""), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "bind.ply") && std::filesystem::exists(dir / "bind.png"));

  auto baked = run("bake " + scene + " --out " + quoted(dir / "bake") + " --frames 10:12");
  ASSERT_EQ(baked.exit_code, 0) << baked.output;
  EXPECT_NE(baked.output.find("baking frame 3/3 (100%)"), std::string::npos) << baked.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "bake/frame_0012.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bake/frame_0013.obj"));
  EXPECT_EQ(run("bake " + scene + " --out " + quoted(dir / "bake") + " --frames 1:999").exit_code, 1);
  EXPECT_EQ(run("bake " + scene + " --out " + quoted(dir / "bake") + " --format fbx").exit_code, 2);

  auto bench = run("bench " + scene + " --frames 5 --json");
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  for (const char* key : {"\"vertices\"", "\"markers\"", "\"bind_ms\"", "\"deform_ms_median\"", "\"threads\""})
    EXPECT_NE(bench.output.find(key), std::string::npos) << key;
}

TEST(Cli, MocapInfoAndConvert) {
  FACEWARP_REQUIRE_DATA("c3d/btkdata/Input/C3DSamples/c3d.org/sample01/Eb015si.c3d");
  auto dir = test::temporary_dir();
  auto c3d = quoted(test::data_dir() / "c3d/btkdata/Input/C3DSamples/c3d.org/sample01/Eb015si.c3d");
  auto info = run("mocap info " + c3d);
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("26 markers, 450 frames from frame 1 at 50 Hz"), std::string::npos) << info.output;
  auto converted = run("mocap convert " + c3d + " " + quoted(dir / "take.trc"));
  ASSERT_EQ(converted.exit_code, 0) << converted.output;
  auto json = run("mocap info " + quoted(dir / "take.trc") + " --json");
  ASSERT_EQ(json.exit_code, 0);
  EXPECT_NE(json.output.find("\"frames\": 450"), std::string::npos);
  EXPECT_EQ(run("mocap info " + quoted(dir / "missing.c3d")).exit_code, 1);
  EXPECT_EQ(run("mocap frobnicate x").exit_code, 2);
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
