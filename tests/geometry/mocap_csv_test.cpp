// CSV takes: the documented layout reads, save then load is bit-exact (missing samples, awkward names),
// the AnimFace capture survives TRC → CSV → take unchanged, and bad input is reported with file and line.
// Motive exports: the AnimFace capture written in Motive's layout, with a rigid body, its expected
// markers, an unlabelled marker and occluded cells, reads back to the capture's markers; broken Motive
// headers are reported with the line.
#include "geometry/mocap_csv.h"

#include <bit>
#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "motive_export.h"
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

// The AnimFace capture (41 facial markers, cm, 60 Hz) as Motive would export it, with occlusions.
MarkerTake animface_excerpt() {
  auto trc = load_trc(test::data_dir() / "mocap/animface/JawMoCap.trc");
  EXPECT_TRUE(trc.ok()) << (trc.ok() ? "" : trc.error().message);
  if (!trc.ok()) return {};
  MarkerTake take = *trc;
  take.frames.resize(150);
  take.first_frame = 0;                                                                 // Motive counts frames from 0
  for (size_t f = 20; f < 35; ++f) take.frames[f][3] = glm::dvec3(nan);                 // an occluded marker
  for (size_t m = 0; m < take.names.size(); ++m) take.frames[90][m] = glm::dvec3(nan);  // a frame with none
  return take;
}

TEST(MocapCsv, MotiveExportReadsItsLabelledMarkers) {
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  const MarkerTake source = animface_excerpt();
  ASSERT_EQ(source.names.size(), 41u);
  const std::string text = test::motive_csv(source);
  auto take = load_csv_take(write("motive.csv", text));
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ(take->names, source.names);
  ASSERT_EQ(take->labels.size(), source.names.size());
  for (size_t m = 0; m < source.names.size(); ++m) EXPECT_EQ(take->labels[m], "Subject:" + source.names[m]);
  EXPECT_EQ(take->label(3), "Subject:" + source.names[3]);
  EXPECT_EQ(take->rate, 60.0);
  EXPECT_EQ(take->units, "cm");
  EXPECT_EQ(take->first_frame, 0);
  EXPECT_TRUE(same_bits(*take, source));  // values in shortest round-trip form: exact, gaps kept
  EXPECT_TRUE(std::isnan(take->frames[25][3].x));
  EXPECT_EQ(take->warnings,
            (std::vector<std::string>{
                "4 Motive column group(s) that are not marker positions are left out: Rigid Body 'Head' (Rotation, "
                "Position, Mean Marker Error); Rigid Body Marker 'Head:Marker1' (Position, Marker Quality); Rigid "
                "Body Marker 'Head:Marker2' (Position, Marker Quality); Rigid Body Marker 'Head:Marker3' (Position, "
                "Marker Quality)",
                "1 unlabelled marker(s) are left out: Unlabeled 1000"}));

  // Motive's own six decimals, millimetres, CRLF, the capture rate only and no subject prefix.
  MarkerTake mm = source;
  convert_units(mm, "mm");
  std::string plain = test::motive_csv(mm, {.prefix = "", .extras = false});
  plain = test::replace_all(plain, "Export Frame Rate,60.000000,", "");
  plain = test::replace_all(plain, "\n", "\r\n");
  auto read = parse_csv_take(plain, "plain.csv");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read->names, source.names);
  EXPECT_TRUE(read->labels.empty());
  EXPECT_EQ(read->units, "mm");
  EXPECT_EQ(read->rate, 60.0);
  EXPECT_TRUE(read->warnings.empty());
  EXPECT_TRUE(same_bits(*read, mm));
}

// Two subjects with the same marker names keep their prefixes, with a warning.
TEST(MocapCsv, MotiveSubjectsWhoseMarkersShareNamesKeepTheirPrefixes) {
  const std::string text =
      "Format Version,1.23,Take Name,t,Capture Frame Rate,120.000000,Export Frame Rate,120.000000,Rotation "
      "Type,Quaternion,Length Units,Meters,Coordinate Space,Global\n"
      "\n"
      ",Type,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker\n"
      ",Name,A:LBRO,A:LBRO,A:LBRO,B:LBRO,B:LBRO,B:LBRO,A:Chin,A:Chin,A:Chin\n"
      ",ID,1,1,1,2,2,2,3,3,3\n"
      ",Parent,,,,,,,,,\n"
      ",,Position,Position,Position,Position,Position,Position,Position,Position,Position\n"
      "Frame,Time (Seconds),X,Y,Z,X,Y,Z,X,Y,Z\n"
      "7,0.000000,1,2,3,4,5,6,7,8,9\n"
      "8,0.008333,1,2,3,,,,7,8,9\n";
  auto take = parse_csv_take(text, "two.csv");
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ(take->names, (std::vector<std::string>{"A:LBRO", "B:LBRO", "Chin"}));
  EXPECT_EQ(take->labels, (std::vector<std::string>{"A:LBRO", "B:LBRO", "A:Chin"}));
  EXPECT_EQ(take->units, "m");
  EXPECT_EQ(take->first_frame, 7);
  EXPECT_TRUE(std::isnan(take->frames[1][1].y));
  EXPECT_EQ(take->warnings, (std::vector<std::string>{"2 label(s) keep their subject prefix, as their names "
                                                      "without it would be equal: A:LBRO, B:LBRO"}));
}

TEST(MocapCsv, BrokenMotiveFilesNameTheLine) {
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  MarkerTake source = animface_excerpt();
  source.frames.resize(5);
  const std::string good = test::motive_csv(source);
  ASSERT_TRUE(parse_csv_take(good, "m.csv").ok());
  // Frame 3's row with its first marker's x (column 23, after the rigid body's columns) not a number.
  const size_t row = good.find("\n3,0.050000,") + 1;
  const std::string frame3 = good.substr(row, good.find('\n', row) - row);
  size_t x = 0;
  for (int comma = 0; comma < 22; ++comma) x = frame3.find(',', x) + 1;
  const std::string bad_frame3 = frame3.substr(0, x) + "a" + frame3.substr(frame3.find(',', x));
  struct Case {
    std::string from, to, expected;
  };
  const std::vector<Case> cases = {
      {",Name,", ",Nmae,",
       "m.csv:4: expected a Motive header row (Type, Name, ID, Parent, the row of Position and Rotation, or "
       "Frame,Time (Seconds),X,Y,Z,...), found 'Nmae'"},
      {",ID,", ",Type,", "m.csv:5: a second type row (the first is line 3)"},
      {",Name,", ",,", "m.csv:6: a second Position/Rotation row (the first is line 4)"},
      {"Length Units,Centimeters,", "", "m.csv:1: the Motive metadata row has no Length Units"},
      {"Length Units,Centimeters", "Length Units,Furlongs", "m.csv:1: Length Units 'Furlongs' is not supported"},
      {"Capture Frame Rate,60.000000,Export Frame Rate,60.000000", "Export Frame Rate,fast",
       "m.csv:1: Export Frame Rate 'fast' is not a positive number"},
      {"Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z",
       "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Z,Y",
       "m.csv:7: columns 23 to 25 (marker 'Subject:" + source.names[0] + "', Position) are 'X,Z,Y'"},
      {frame3, bad_frame3, "m.csv:11: frame 3, marker 'Subject:" + source.names[0] + "' X: 'a' is not a number"},
      {"\n3,0.050000,", "\n4,0.050000,", "m.csv:11: frame 4 follows frame 2; frames must be consecutive"},
  };
  for (const auto& c : cases) {
    ASSERT_NE(good.find(c.from), std::string::npos) << c.from;
    auto take = parse_csv_take(test::replace_all(good, c.from, c.to, 1), "m.csv");
    ASSERT_FALSE(take.ok()) << c.from;
    EXPECT_NE(take.error().message.find(c.expected), std::string::npos)
        << "got: " << take.error().message << "\nexpected: " << c.expected;
  }
  // A header cut before its column row, and one with no Type row.
  const std::string head = good.substr(0, good.find("\nFrame,") + 1);
  auto cut = parse_csv_take(head, "m.csv");
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().message.find("m.csv:6: file ends before the Motive column row"), std::string::npos)
      << cut.error().message;
  auto no_type = parse_csv_take(test::replace_all(good, ",Type,", ",Parent,", 1), "m.csv");
  ASSERT_FALSE(no_type.ok());
  EXPECT_NE(no_type.error().message.find("m.csv:7: the Motive header has no Type row"), std::string::npos)
      << no_type.error().message;
}

}  // namespace
}  // namespace facewarp
