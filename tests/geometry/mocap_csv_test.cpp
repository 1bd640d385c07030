// CSV takes: the documented layout reads, save then load is bit-exact (missing samples, awkward names),
// the AnimFace capture survives TRC → CSV → take unchanged, and bad input is reported with file and line.
#include "geometry/mocap_csv.h"

#include <bit>
#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "test_support.h"

namespace facewarp {
namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

std::filesystem::path write(const std::string& name, const std::string& content) {
  auto path = test::temporary_dir() / name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

bool same_bits(const MarkerTake& a, const MarkerTake& b) {
  if (a.names != b.names || a.rate != b.rate || a.units != b.units || a.first_frame != b.first_frame ||
      a.frames.size() != b.frames.size())
    return false;
  for (size_t f = 0; f < a.frames.size(); ++f)
    for (size_t m = 0; m < a.names.size(); ++m)
      for (int axis = 0; axis < 3; ++axis) {
        double x = a.frames[f][m][axis], y = b.frames[f][m][axis];
        if (std::isnan(x) != std::isnan(y)) return false;
        if (!std::isnan(x) && std::bit_cast<uint64_t>(x) != std::bit_cast<uint64_t>(y)) return false;
      }
  return true;
}

TEST(MocapCsv, DocumentedExampleReads) {
  auto take = parse_csv_take(
      "# facewarp take\n"
      "rate,60\n"
      "units,cm\n"
      "frame,time,ForeHead_M.x,ForeHead_M.y,ForeHead_M.z,Chin.x,Chin.y,Chin.z\n"
      "1,0,14.12384,84.155664,3.480625,17.796902,66.396887,2.358012\n"
      "2,0.016667,14.115985,84.154584,3.48458,,,\n",
      "example.csv");
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ(take->names, (std::vector<std::string>{"ForeHead_M", "Chin"}));
  EXPECT_EQ(take->rate, 60.0);
  EXPECT_EQ(take->units, "cm");
  EXPECT_EQ(take->first_frame, 1);
  ASSERT_EQ(take->frames.size(), 2u);
  EXPECT_EQ(take->frames[0][1], glm::dvec3(17.796902, 66.396887, 2.358012));
  EXPECT_TRUE(std::isnan(take->frames[1][1].x));
}

// A last row cut short (no line break, fewer fields than the columns) is left out with a warning, as TRC
// and C3D takes are read as far as their data is whole; a short row with its line break is a frame with
// missing samples.
TEST(MocapCsv, ACutShortLastRowIsLeftOutWithAWarning) {
  const std::string head = "rate,60\nunits,cm\nframe,time,A.x,A.y,A.z,B.x,B.y,B.z\n1,0,1,2,3,4,5,6\n";
  auto cut = parse_csv_take(head + "2,0.016667,1,2", "cut.csv");
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  EXPECT_EQ(cut->frames.size(), 1u);
  EXPECT_EQ(cut->warnings, (std::vector<std::string>{
                               "the last row (frame 2) has 4 of the 8 fields and no line break: cut short, it is left "
                               "out"}));
  auto short_row = parse_csv_take(head + "2,0.016667,1,2,3\n", "short.csv");
  ASSERT_TRUE(short_row.ok()) << short_row.error().message;
  EXPECT_EQ(short_row->frames.size(), 2u);
  EXPECT_TRUE(short_row->warnings.empty());
  auto whole = parse_csv_take(head + "2,0.016667,1,2,3,4,5,6", "whole.csv");  // complete, no line break
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_EQ(whole->frames.size(), 2u);
  EXPECT_TRUE(whole->warnings.empty());
}

TEST(MocapCsv, ToleratesQuotesSpacesCrlfAndNoTimeColumn) {
  auto take = parse_csv_take(
      "\xEF\xBB\xBFunits, mm\r\n\r\nRATE , 100\r\n"
      "Frame, \"a,b.x\" ,\"a,b.y\",\"a,b.z\",\"say \"\"hi\"\".X\",\"say \"\"hi\"\".Y\",\"say \"\"hi\"\".Z\"\r\n"
      "# a comment between rows\r\n"
      "7, 1, 2, 3, nan, 5, 6\r\n"
      "8, +1e3, -2.5, 0\r\n",
      "quirks.csv");
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ(take->names, (std::vector<std::string>{"a,b", "say \"hi\""}));
  EXPECT_EQ(take->first_frame, 7);
  EXPECT_EQ(take->frames[0][0], glm::dvec3(1, 2, 3));
  EXPECT_TRUE(std::isnan(take->frames[0][1].y));  // a nan component makes the whole sample missing
  EXPECT_EQ(take->frames[1][0], glm::dvec3(1000, -2.5, 0));
  EXPECT_TRUE(std::isnan(take->frames[1][1].x));  // short row
}

TEST(MocapCsv, SaveThenLoadIsBitExact) {
  MarkerTake take;
  take.names = {"plain", "with, comma", "with \"quotes\"", "#hash", "dots.in.name"};
  take.rate = 59.94;
  take.units = "in";
  take.first_frame = -3;
  for (int f = 0; f < 20; ++f) {
    std::vector<glm::dvec3> frame;
    for (int m = 0; m < 5; ++m)
      frame.push_back({std::sin(0.1 * f + m) / 3.0, 1e-300 * f, -1e300 + m * std::nextafter(1.0, 2.0)});
    take.frames.push_back(frame);
  }
  take.frames[4][2] = glm::dvec3(nan);
  take.frames[0][0] = glm::dvec3(std::numeric_limits<double>::denorm_min());
  auto dir = test::temporary_dir();
  ASSERT_TRUE(save_csv_take(dir / "take.csv", take).ok());
  auto back = load_csv_take(dir / "take.csv");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(same_bits(*back, take));
}

TEST(MocapCsv, AnimFaceCaptureSurvivesTheRoundTrip) {
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  auto trc = load_trc(test::data_dir() / "mocap/animface/JawMoCap.trc");
  ASSERT_TRUE(trc.ok());
  auto csv = parse_csv_take(csv_take_text(*trc), "jaw.csv");
  ASSERT_TRUE(csv.ok()) << csv.error().message;
  EXPECT_EQ(csv->names.size(), 41u);
  EXPECT_EQ(csv->frames.size(), 1590u);
  EXPECT_TRUE(same_bits(*csv, *trc));
}

TEST(MocapCsv, SaveRefusesTakesItCouldNotReadBack) {
  MarkerTake take;
  take.names = {"a"};
  take.rate = 30;
  take.units = "cm";
  take.frames = {{{1, 2, 3}}};
  auto dir = test::temporary_dir();
  auto refused = [&](MarkerTake bad, const std::string& reason) {
    auto saved = save_csv_take(dir / "bad.csv", bad);
    ASSERT_FALSE(saved.ok()) << reason;
    EXPECT_NE(saved.error().message.find(reason), std::string::npos) << saved.error().message;
    EXPECT_NE(saved.error().message.find("bad.csv"), std::string::npos);
  };
  MarkerTake bad = take;
  bad.names = {"line\nbreak"};
  refused(bad, "line break");
  bad = take;
  bad.names = {" padded"};
  refused(bad, "surrounding spaces");
  bad = take;
  bad.units = "ft";
  refused(bad, "unknown units 'ft'");
  bad = take;
  bad.rate = 0;
  refused(bad, "rate 0 is not positive");
  bad = take;
  bad.frames[0].push_back({0, 0, 0});
  refused(bad, "frame index 0 has 2 samples for 1 markers");
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.csv"));
}

TEST(MocapCsv, BadFilesAreReportedWithFileAndLine) {
  auto error_of = [](const std::string& text) {
    auto path = write("bad.csv", text);
    auto take = load_csv_take(path);
    EXPECT_FALSE(take.ok()) << text;
    return take.ok() ? std::string() : take.error().message;
  };
  const std::string header = "rate,60\nunits,cm\nframe,time,a.x,a.y,a.z\n";
  struct Case {
    std::string text, expected;
  };
  std::vector<Case> cases = {
      {"", "bad.csv: empty file"},
      {"rate,60\nunits,cm\n", "bad.csv:2: file ends before the column line"},
      {"speed,60\n", "bad.csv:1: expected 'rate', 'units' or the column line"},
      {"rate,fast\n", "bad.csv:1: rate 'fast' is not a positive number"},
      {"rate,-1\n", "bad.csv:1: rate '-1' is not a positive number"},
      {"rate,60\nrate,50\n", "bad.csv:2: a second rate line (the first is line 1)"},
      {"rate,60\nunits,ft\n", "bad.csv:2: unknown units 'ft'"},
      {"rate\n", "bad.csv:1: 'rate' needs a value"},
      {"units,cm\nframe,a.x,a.y,a.z\n1,0,0,0\n", "bad.csv:2: no 'rate' line before the column line"},
      {"rate,60\nunits,cm\nframe,time\n", "bad.csv:3: no marker columns"},
      {"rate,60\nunits,cm\nframe,time,a.x,a.y\n", "bad.csv:3: 2 marker columns is not a multiple of three"},
      {"rate,60\nunits,cm\nframe,a.x,a.z,a.y\n", "bad.csv:3: column 3 is 'a.z'; expected a marker's y column"},
      {"rate,60\nunits,cm\nframe,a.x,b.y,b.z\n", "bad.csv:3: column 3 is 'b.y' but follows 'a.x'"},
      {"rate,60\nunits,cm\nframe,a.x,a.y,a.z,a.x,a.y,a.z\n", "bad.csv:3: marker name 'a' is used twice"},
      {"rate,60\nunits,cm\nframe,\"a.x,a.y,a.z\n", "bad.csv:3: a quoted field is not closed on its line"},
      {"rate,60\nunits,cm\nframe,\"a\"x.x,a.y,a.z\n", "bad.csv:3: text after the closing quote of field 2"},
      {"rate,60\nunits,cm\nframe,a\"b.x,a.y,a.z\n", "bad.csv:3: field 2 has a quote"},
      {header, "bad.csv: no data rows"},
      {header + "one,0,1,2,3\n", "bad.csv:4: frame number 'one' is not an integer"},
      {header + "1,0,1,2,3\n3,0,1,2,3\n", "bad.csv:5: frame 3 follows frame 1; frames must be consecutive"},
      {header + "1,zero,1,2,3\n", "bad.csv:4: frame 1: time 'zero' is not a number"},
      {header + "1,0,1,2,3\n\n2,0,1,two,3\n", "bad.csv:6: frame 2, marker 'a' y: 'two' is not a number"},
      {header + "1,0,1,2,3,4\n", "bad.csv:4: 6 fields, but the column line (line 3) names 5"},
  };
  for (const auto& c : cases) {
    std::string message = error_of(c.text);
    EXPECT_NE(message.find(c.expected), std::string::npos) << "got: " << message << "\nexpected: " << c.expected;
  }
  auto missing = load_csv_take("/nonexistent/take.csv");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/take.csv"), std::string::npos);
}

}  // namespace
}  // namespace facewarp
