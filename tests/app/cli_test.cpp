// The command-line tool end to end: exit codes, messages, and files written (or not written).
#include <cstdio>
#include <cstring>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  // --binary is offered by the formats that have it (bake_formats()), refused for the others.
  auto binary_obj = run("bake " + scene + " --out " + quoted(dir / "binary") + " --format obj --binary");
  EXPECT_EQ(binary_obj.exit_code, 2);
  EXPECT_NE(binary_obj.output.find("--binary is for --format ply"), std::string::npos) << binary_obj.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "binary"));
  // Every cache format, and the export options: a glTF Y-up in metres states its basis' error.
  for (const char* format : {"pc2", "mdd", "usda"}) {
    auto cached = run("bake " + scene + " --out " + quoted(dir / format) + " --frames 10:12 --format " + format);
    ASSERT_EQ(cached.exit_code, 0) << cached.output;
    EXPECT_TRUE(std::filesystem::exists(dir / format / (std::string("take.") + format))) << format;
  }
  auto gltf = run("bake " + scene + " --out " + quoted(dir / "glb") + " --frames 1:30 --format glb --up y --units m");
  ASSERT_EQ(gltf.exit_code, 0) << gltf.output;
  EXPECT_NE(gltf.output.find("glTF: "), std::string::npos) << gltf.output;
  EXPECT_NE(gltf.output.find("baking (3 passes over the frames), step 90/90 (100%)"), std::string::npos) << gltf.output;
  auto manifest = nlohmann::json::parse(*read_file(dir / "glb/bake.json"));
  EXPECT_EQ(manifest["units"], "m");
  EXPECT_LE(manifest["gltf"]["max_error"].get<double>(), 0.05e-3);
  // glTF is in metres: without --units the scene's cm become metres (the default head about 0.22 m tall).
  auto in_metres = run("bake " + scene + " --out " + quoted(dir / "glb_m") + " --frames 1:3 --format glb");
  ASSERT_EQ(in_metres.exit_code, 0) << in_metres.output;
  EXPECT_EQ(nlohmann::json::parse(*read_file(dir / "glb_m/bake.json"))["units"], "m");
  EXPECT_EQ(nlohmann::json::parse(*read_file(dir / "bake/bake.json"))["units"], "cm");  // other formats: the scene's
  {
    const std::string glb = *read_file(dir / "glb_m/take.glb");
    uint32_t json_length = 0;
    ASSERT_GT(glb.size(), 20u);
    std::memcpy(&json_length, glb.data() + 12, 4);
    const auto document = nlohmann::json::parse(glb.substr(20, json_length));
    const auto& position =
        document["accessors"][document["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
    const double height = position["max"][1].get<double>() - position["min"][1].get<double>();
    EXPECT_GT(height, 0.15);
    EXPECT_LT(height, 0.35);
    // The take's rate and first frame, for importers that lay keys on frames.
    EXPECT_EQ(document["animations"][0]["extras"]["frame_rate"], 30.0);
    EXPECT_EQ(document["animations"][0]["extras"]["first_frame"], 1);
  }
  auto binary = run("bake " + scene + " --out " + quoted(dir / "ply") + " --frames 3:3 --format ply --binary");
  ASSERT_EQ(binary.exit_code, 0) << binary.output;
  EXPECT_NE(read_file(dir / "ply/frame_0003.ply")->find("binary_little_endian"), std::string::npos);
  EXPECT_EQ(run("bake " + scene + " --out " + quoted(dir / "x") + " --binary").exit_code, 2);
  EXPECT_EQ(run("bake " + scene + " --out " + quoted(dir / "x") + " --up x").exit_code, 2);
  EXPECT_EQ(run("bake " + scene + " --out " + quoted(dir / "x") + " --format glb --tolerance -1").exit_code, 2);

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
  // Types are checked, and errors name the option.
  auto threads = run("bench x.json --threads abc");
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_NE(threads.output.find("facewarp bench: --threads: 'abc' is not a whole number"), std::string::npos)
      << threads.output;
  auto out = run("bake x.json");
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_NE(out.output.find("--out is required"), std::string::npos) << out.output;
  auto scene = run("bake --out somewhere");
  EXPECT_EQ(scene.exit_code, 2);
  EXPECT_NE(scene.output.find("SCENE is required"), std::string::npos) << scene.output;
  auto range = run("surface x.json --subdivisions 65");
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_NE(range.output.find("--subdivisions"), std::string::npos) << range.output;
  auto stray = run("topology x.json y.json");
  EXPECT_EQ(stray.exit_code, 2);
  EXPECT_NE(stray.output.find("unexpected argument 'y.json'"), std::string::npos) << stray.output;
  EXPECT_EQ(run("mocap").exit_code, 2);
  EXPECT_EQ(run("wrinkles frobnicate").exit_code, 2);
}

TEST(Cli, EveryCommandHasHelp) {
  for (const char* command : {"topology", "surface", "bind", "bake", "bench", "cut-openings", "make-default",
                              "mocap info", "mocap convert", "mocap prepare", "strain", "normals", "wrinkles poses",
                              "wrinkles fit", "wrinkles compare", "render", "studio"}) {
    auto help = run(std::string(command) + " --help");
    EXPECT_EQ(help.exit_code, 0) << command << ": " << help.output;
    EXPECT_NE(help.output.find(std::string("Usage: facewarp ") + command), std::string::npos) << help.output;
    EXPECT_NE(help.output.find("--help"), std::string::npos) << help.output;
  }
  auto bake = run("bake -h");
  EXPECT_NE(bake.output.find("--out DIR REQUIRED"), std::string::npos) << bake.output;
  EXPECT_NE(bake.output.find("obj,ply,pc2,mdd,usda,glb"), std::string::npos) << bake.output;
  // Groups of commands list theirs.
  auto mocap = run("mocap --help");
  EXPECT_EQ(mocap.exit_code, 0);
  EXPECT_NE(mocap.output.find("mocap convert IN"), std::string::npos) << mocap.output;
  auto all = run("--help");
  EXPECT_EQ(all.exit_code, 0);
  EXPECT_NE(all.output.find("wrinkles compare SCENE"), std::string::npos) << all.output;
}

TEST(Cli, Version) {
  for (const char* word : {"--version", "version"}) {
    auto version = run(word);
    EXPECT_EQ(version.exit_code, 0);
    EXPECT_TRUE(std::regex_search(version.output, std::regex("^facewarp [0-9]+\\.[0-9]+\\.[0-9]+"))) << version.output;
  }
}

TEST(Cli, OptionsTakeEqualsSigns) {
  auto dir = test::temporary_dir();
  auto scene = quoted(test::source_dir() / "scenes/default.json");
  auto surface = run("surface " + scene + " --obj=" + quoted(dir / "surface.obj") + " --subdivisions=2");
  ASSERT_EQ(surface.exit_code, 0) << surface.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "surface.obj"));
}

// The first two keys of a JSON report.
void expect_format_and_version(const std::string& text, const std::string& format) {
  auto json = nlohmann::ordered_json::parse(text, nullptr, false);
  ASSERT_FALSE(json.is_discarded()) << format << ": " << text;
  ASSERT_GE(json.size(), 2u) << format;
  auto first = json.begin();
  EXPECT_EQ(first.key(), "format") << format;
  EXPECT_EQ(first.value(), format);
  ++first;
  EXPECT_EQ(first.key(), "version") << format;
  EXPECT_EQ(first.value(), 1) << format;
}

TEST(Cli, EveryReportHasItsFormatAndVersion) {
  auto dir = test::temporary_dir();
  auto scene = quoted(test::source_dir() / "scenes/default.json");
  ASSERT_EQ(run("topology " + scene + " --report " + quoted(dir / "topology.json")).exit_code, 0);
  expect_format_and_version(*read_file(dir / "topology.json"), "facewarp-topology-report");
  ASSERT_EQ(run("surface " + scene + " --report " + quoted(dir / "surface.json")).exit_code, 0);
  expect_format_and_version(*read_file(dir / "surface.json"), "facewarp-surface-report");
  ASSERT_EQ(run("bind " + scene + " --report " + quoted(dir / "bind.json")).exit_code, 0);
  expect_format_and_version(*read_file(dir / "bind.json"), "facewarp-bind-report");
  ASSERT_EQ(run("mocap prepare " + scene + " --report " + quoted(dir / "take.json")).exit_code, 0);
  expect_format_and_version(*read_file(dir / "take.json"), "facewarp-take-report");
  ASSERT_EQ(run("bake " + scene + " --out " + quoted(dir / "bake") + " --frames 1:2").exit_code, 0);
  expect_format_and_version(*read_file(dir / "bake/take_report.json"), "facewarp-take-report");
  auto manifest = nlohmann::json::parse(*read_file(dir / "bake/bake.json"));
  EXPECT_EQ(manifest["format"], "facewarp-bake");
  EXPECT_EQ(manifest["version"], 1);
  // Reports printed on stdout (stderr, which run() merges with it, carries the progress lines before).
  auto json_of = [](const std::string& output) { return output.substr(std::min(output.find("{\n"), output.size())); };
  auto info = run("mocap info " + quoted(test::source_dir() / "scenes/default_take.trc") + " --json");
  ASSERT_EQ(info.exit_code, 0) << info.output;
  expect_format_and_version(json_of(info.output), "facewarp-mocap-info");
  auto bench = run("bench " + scene + " --frames 3 --deformer bids --json");
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  expect_format_and_version(json_of(bench.output), "facewarp-bench");
}

// A log (not a terminal) gets whole progress lines with a growing percentage, the last at 100%.
TEST(Cli, ProgressLinesInALog) {
  auto dir = test::temporary_dir();
  const std::string command = std::string(FACEWARP_BINARY) + " bake " +
                              quoted(test::source_dir() / "scenes/default.json") + " --out " + quoted(dir / "bake") +
                              " --format pc2 > /dev/null 2> " + quoted(dir / "log.txt");
  ASSERT_EQ(std::system(command.c_str()), 0);
  auto log = read_file(dir / "log.txt");
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->find('\r'), std::string::npos);
  std::regex line("facewarp: baking frame ([0-9]+)/([0-9]+) \\(([0-9]+)%\\)");
  std::vector<int> percents;
  for (std::sregex_iterator match(log->begin(), log->end(), line), end; match != end; ++match) {
    const int done = std::stoi((*match)[1]), total = std::stoi((*match)[2]), percent = std::stoi((*match)[3]);
    EXPECT_EQ(percent, 100 * done / total);
    if (!percents.empty()) {
      EXPECT_GT(percent, percents.back()) << *log;
    }
    percents.push_back(percent);
  }
  ASSERT_FALSE(percents.empty()) << *log;
  EXPECT_EQ(percents.back(), 100);
}

}  // namespace
}  // namespace facewarp
