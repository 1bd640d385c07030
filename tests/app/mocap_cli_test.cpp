// facewarp mocap end to end for the parts of issue 6 added after the first readers: CSV in and out,
// gaps per marker in the JSON info, and `mocap prepare` with its report (gaps, head motion, retargeting).
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geometry/file_io.h"
#include "geometry/mocap_csv.h"
#include "geometry/take_formats.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::quoted;
using test::run;

TEST(MocapCli, CsvInAndOutWithGapsPerMarker) {
  auto dir = test::temporary_dir();
  auto trc = quoted(test::source_dir() / "scenes/default_take.trc");
  auto converted = run("mocap convert " + trc + " " + quoted(dir / "take.csv"));
  ASSERT_EQ(converted.exit_code, 0) << converted.output;
  auto take = load_csv_take(dir / "take.csv");
  ASSERT_TRUE(take.ok()) << take.error().message;
  for (int f = 10; f < 14; ++f) take->frames[f][2] = glm::dvec3(std::nan(""));
  ASSERT_TRUE(save_csv_take(dir / "holes.csv", *take).ok());
  auto info = run("mocap info " + quoted(dir / "holes.csv") + " --json");
  ASSERT_EQ(info.exit_code, 0) << info.output;
  auto report = nlohmann::json::parse(info.output);
  EXPECT_EQ(report["frames"], 144);
  const auto& marker = report["per_marker"][2];
  EXPECT_EQ(marker["missing_samples"], 4);
  EXPECT_EQ(marker["gap_runs"][0]["first_frame"], take->first_frame + 10);
  EXPECT_EQ(marker["gap_runs"][0]["frames"], 4);
  auto back = run("mocap convert " + quoted(dir / "holes.csv") + " " + quoted(dir / "back.trc"));
  EXPECT_EQ(back.exit_code, 0) << back.output;
  // A C3D written by convert reads back with the same markers, frames and gaps.
  auto c3d = run("mocap convert " + quoted(dir / "holes.csv") + " " + quoted(dir / "holes.c3d"));
  ASSERT_EQ(c3d.exit_code, 0) << c3d.output;
  auto c3d_info = run("mocap info " + quoted(dir / "holes.c3d") + " --json");
  ASSERT_EQ(c3d_info.exit_code, 0) << c3d_info.output;
  auto c3d_report = nlohmann::json::parse(c3d_info.output);
  EXPECT_EQ(c3d_report["frames"], 144);
  EXPECT_EQ(c3d_report["first_frame"], take->first_frame);
  EXPECT_EQ(c3d_report["per_marker"][2]["gap_runs"], marker["gap_runs"]);
  EXPECT_EQ(run("mocap convert " + trc + " " + quoted(dir / "take.fbx")).exit_code, 2);

  ASSERT_TRUE(write_file_atomically(dir / "bad.csv", "rate,60\nunits,cm\nframe,a.x,a.y\n").ok());
  auto bad = run("mocap info " + quoted(dir / "bad.csv"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("bad.csv:3: 2 marker columns is not a multiple of three"), std::string::npos) << bad.output;
}

TEST(MocapCli, ConvertKeepsAFrameRange) {
  auto dir = test::temporary_dir();
  const auto trc = test::source_dir() / "scenes/default_take.trc";
  auto cut = run("mocap convert " + quoted(trc) + " " + quoted(dir / "part.csv") + " --frames 20:29");
  ASSERT_EQ(cut.exit_code, 0) << cut.output;
  auto whole = load_take_file(trc);
  auto part = load_csv_take(dir / "part.csv");
  ASSERT_TRUE(whole.ok() && part.ok());
  ASSERT_EQ(part->frames.size(), 10u);
  EXPECT_EQ(part->first_frame, 20);
  for (size_t m = 0; m < part->names.size(); ++m)
    EXPECT_LT(glm::distance(part->frames[0][m], whole->frames[static_cast<size_t>(20 - whole->first_frame)][m]), 1e-6);
  auto outside = run("mocap convert " + quoted(trc) + " " + quoted(dir / "bad.csv") + " --frames 100:999");
  EXPECT_EQ(outside.exit_code, 1);
  EXPECT_NE(outside.output.find("frame range 100:999 is outside the take's frames 1:144"), std::string::npos)
      << outside.output;
}

TEST(MocapCli, PrepareReportsWhatTheAnimationStageDid) {
  auto dir = test::temporary_dir();
  auto prepared = run("mocap prepare " + quoted(test::source_dir() / "scenes/default.json") + " --report " +
                      quoted(dir / "report.json"));
  ASSERT_EQ(prepared.exit_code, 0) << prepared.output;
  EXPECT_NE(prepared.output.find("144 frames at 30 Hz, 82 scene markers driven"), std::string::npos) << prepared.output;
  auto text = read_file(dir / "report.json");
  ASSERT_TRUE(text.ok());
  auto report = nlohmann::json::parse(*text);
  EXPECT_EQ(report["frames"], 144);
  EXPECT_TRUE(report["gaps"].empty());
  EXPECT_FALSE(report.contains("head_motion"));
  EXPECT_EQ(run("mocap prepare").exit_code, 2);
  EXPECT_EQ(run("mocap prepare " + quoted(dir / "missing.json")).exit_code, 1);
}

TEST(MocapCli, PrepareTheJawMoCapScene) {
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  auto dir = test::temporary_dir();
  auto prepared = run("mocap prepare " + quoted(test::source_dir() / "scenes/ict_jawmocap.json") + " --report " +
                      quoted(dir / "report.json"));
  ASSERT_EQ(prepared.exit_code, 0) << prepared.output;
  EXPECT_NE(prepared.output.find("rotation max 4.49°"), std::string::npos) << prepared.output;
  EXPECT_NE(prepared.output.find("retargeted 41 take markers onto the model (59 more scene markers follow them)"),
            std::string::npos)
      << prepared.output;
  auto text = read_file(dir / "report.json");
  ASSERT_TRUE(text.ok());
  auto report = nlohmann::json::parse(*text);
  EXPECT_EQ(report["head_motion"]["per_frame"].size(), 1590u);
  EXPECT_EQ(report["scene_marker_sources"]["chin_mid"], "Chin");
  EXPECT_TRUE(report["scene_marker_sources"]["chin"].is_null());
}

}  // namespace
}  // namespace facewarp
