// TRC takes: real files (BTK samples, AnimFace facial capture) read to the exact values in their text,
// save then load is bit-exact, bad files are reported with file and line. Gap filling is tested in
// gap_fill_test.cpp.
#include "geometry/trc.h"
#include "geometry/file_io.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <sys/stat.h>

#include <gtest/gtest.h>

#include "test_support.h"

namespace facewarp {
namespace {

const std::filesystem::path btk_samples = "c3d/btkdata/Input/TRCSamples";
const std::filesystem::path animface = "mocap/animface";
const double nan = std::numeric_limits<double>::quiet_NaN();

std::filesystem::path write(const std::string& name, const std::string& content) {
  auto path = test::temporary_dir() / name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

std::string error_of(const std::filesystem::path& path) {
  auto take = load_trc(path);
  EXPECT_FALSE(take.ok());
  return take.ok() ? "" : take.error().message;
}

bool missing(const glm::dvec3& p) {
  return std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z);
}

// Counts components whose bits differ, so one failure does not print a million lines.
void expect_identical(const MarkerTake& a, const MarkerTake& b) {
  EXPECT_EQ(a.names, b.names);
  EXPECT_EQ(std::bit_cast<uint64_t>(a.rate), std::bit_cast<uint64_t>(b.rate));
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.first_frame, b.first_frame);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  size_t differing = 0;
  for (size_t f = 0; f < a.frames.size(); ++f) {
    ASSERT_EQ(a.frames[f].size(), b.frames[f].size());
    for (size_t m = 0; m < a.frames[f].size(); ++m)
      for (int axis = 0; axis < 3; ++axis)
        differing += std::bit_cast<uint64_t>(a.frames[f][m][axis]) != std::bit_cast<uint64_t>(b.frames[f][m][axis]);
  }
  EXPECT_EQ(differing, 0u);
}

// A header for crafted files: two markers A and B, `keys`/`values` replace lines 2 and 3.
std::string header(const std::string& keys = "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
                   const std::string& values = "100\t100\t2\t2\tmm", const std::string& names = "A\t\t\tB\t\t") {
  return "PathFileType\t4\t(X/Y/Z)\tcrafted.trc\n" + keys + "\n" + values + "\nFrame#\tTime\t" + names +
         "\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n";
}

TEST(Trc, AnimFaceCapturesReadToTheirExactValues) {
  FACEWARP_REQUIRE_DATA(animface / "JawMoCap.trc");
  auto jaw = load_trc(test::data_dir() / animface / "JawMoCap.trc");
  ASSERT_TRUE(jaw.ok()) << jaw.error().message;
  EXPECT_EQ(jaw->frames.size(), 1590u);
  ASSERT_EQ(jaw->names.size(), 41u);
  EXPECT_EQ(jaw->rate, 60.0);
  EXPECT_EQ(jaw->units, "cm");
  EXPECT_EQ(jaw->first_frame, 1);
  EXPECT_EQ(jaw->names[0], "ForeHead_M");
  EXPECT_EQ(jaw->names[40], "Chin_L2");
  EXPECT_EQ(jaw->marker_index("Mouth_Up"), 28);
  EXPECT_EQ(jaw->marker_index("Nose"), -1);
  EXPECT_EQ(jaw->frames[0][0], glm::dvec3(14.123840000000001, 84.155664, 3.480625));
  EXPECT_EQ(jaw->frames[0][1], glm::dvec3(18.404329, 82.53656600000001, 2.237247));
  EXPECT_EQ(jaw->frames[1589][0], glm::dvec3(14.113577000000001, 84.04170500000001, 3.3388950000000004));
  size_t missing_samples = 0;
  for (const auto& frame : jaw->frames)
    for (const auto& p : frame) missing_samples += !std::isfinite(p.x + p.y + p.z);
  EXPECT_EQ(missing_samples, 0u);

  FACEWARP_REQUIRE_DATA(animface / "CheeksMoCap.trc");
  auto cheeks = load_trc(test::data_dir() / animface / "CheeksMoCap.trc");
  ASSERT_TRUE(cheeks.ok()) << cheeks.error().message;
  EXPECT_EQ(cheeks->frames.size(), 1499u);
  EXPECT_EQ(cheeks->names, jaw->names);
  EXPECT_EQ(cheeks->frames[0][0], glm::dvec3(13.701833, 84.08521100000002, 3.542926));
  EXPECT_EQ(cheeks->frames[1][1], glm::dvec3(18.032466, 82.555566, 2.338289));
  EXPECT_EQ(cheeks->frames[0][1], glm::dvec3(18.038712, 82.555206, 2.335716));
}

TEST(Trc, BtkSamplesReadToTheirExactValues) {
  FACEWARP_REQUIRE_DATA(btk_samples / "Knee.trc");
  auto dir = test::data_dir() / btk_samples;

  auto t_pose = load_trc(dir / "MOTEK/T.trc");
  ASSERT_TRUE(t_pose.ok()) << t_pose.error().message;
  EXPECT_EQ(t_pose->frames.size(), 89u);
  EXPECT_EQ(t_pose->names.size(), 41u);
  EXPECT_EQ(t_pose->rate, 30.0);
  EXPECT_EQ(t_pose->units, "mm");
  EXPECT_EQ(t_pose->names[1], "LBHD");
  EXPECT_EQ(t_pose->frames[3][1].x, -171.03949);

  auto ballet = load_trc(dir / "MOTEK/ballet_reduced.trc");
  ASSERT_TRUE(ballet.ok()) << ballet.error().message;
  EXPECT_EQ(ballet->frames.size(), 100u);
  EXPECT_EQ(ballet->frames[82][40].z, -112.24601);

  // Occlusions as empty fields, a name with an inner space, a name padded with spaces.
  auto knee = load_trc(dir / "Knee.trc");
  ASSERT_TRUE(knee.ok()) << knee.error().message;
  EXPECT_EQ(knee->frames.size(), 200u);
  ASSERT_EQ(knee->names.size(), 71u);
  EXPECT_EQ(knee->rate, 200.0);
  EXPECT_EQ(knee->names[0], "genou1_ NewMarker");
  EXPECT_EQ(knee->names[3], "genou1_NewMarker3");
  EXPECT_EQ(knee->frames[83][1].x, 301.65476);
  EXPECT_EQ(knee->frames[82][1], glm::dvec3(301.65577, 84.11646, 132.87466));
  EXPECT_TRUE(missing(knee->frames[82][70]));

  auto anto = load_trc(dir / "Anto.trc");
  ASSERT_TRUE(anto.ok()) << anto.error().message;
  EXPECT_EQ(anto->frames.size(), 128u);
  EXPECT_EQ(anto->names.size(), 34u);
  EXPECT_EQ(anto->names[0], "R.Poignee");
  EXPECT_EQ(anto->frames[0][0], glm::dvec3(-200.79666, -116.65780, 721.55182));

  auto res16 = load_trc(dir / "Res16bits.trc");
  ASSERT_TRUE(res16.ok()) << res16.error().message;
  EXPECT_EQ(res16->frames.size(), 100u);
  EXPECT_EQ(res16->names.size(), 44u);
  EXPECT_EQ(res16->frames[0][0], glm::dvec3(221.49382, -284.70554, 1509.52161));
  ASSERT_EQ(res16->marker_index("L.MAINInt"), 19);
  EXPECT_EQ(res16->frames[4][19].x, 234.89435);
  EXPECT_EQ(res16->frames[4][19].y, -0.62810);
  EXPECT_TRUE(missing(res16->frames[5][19]));
}

// The BTK samples that cannot be read as they stand, each refused where the problem is.
TEST(Trc, BrokenBtkSamplesAreReportedWithFileAndLine) {
  FACEWARP_REQUIRE_DATA(btk_samples / "Truncated.trc");
  auto dir = test::data_dir() / btk_samples;
  EXPECT_EQ(error_of(dir / "Empty.trc"), (dir / "Empty.trc").string() + ": empty file (not a TRC file)");
  // The header stops after the keyword line.
  EXPECT_EQ(
      error_of(dir / "Truncated.trc"),
      (dir / "Truncated.trc").string() + ":3: file ends in the header; expected the values of the keywords on line 2");
  // 33 names for NumMarkers 66, and values out to column 310: its columns cannot be attributed.
  EXPECT_EQ(error_of(dir / "Gait.trc"),
            (dir / "Gait.trc").string() + ":4: 33 marker names, but NumMarkers on line 3 says 66");
  // Ten rows carry a 35th, unnamed trajectory.
  EXPECT_EQ(error_of(dir / "UpperLimbStatic.trc"),
            (dir / "UpperLimbStatic.trc").string() +
                ":14: value '139.60410' in column 105 lies beyond the 34 markers named on line 4");
  // NumMarkers 0 and no names, yet up to 181 markers' worth of values.
  auto unnamed = dir / "10002-20130626160334-Unnamed.trc";
  EXPECT_EQ(error_of(unnamed), unnamed.string() + ":4: no marker names");
}

TEST(Trc, SaveThenLoadIsBitExact) {
  FACEWARP_REQUIRE_DATA(animface / "JawMoCap.trc");
  FACEWARP_REQUIRE_DATA(btk_samples / "Knee.trc");
  for (auto source : {test::data_dir() / animface / "JawMoCap.trc", test::data_dir() / btk_samples / "Knee.trc"}) {
    auto take = load_trc(source);
    ASSERT_TRUE(take.ok()) << take.error().message;
    auto path = test::temporary_dir() / source.filename();
    ASSERT_TRUE(save_trc(path, *take).ok());
    auto again = load_trc(path);
    ASSERT_TRUE(again.ok()) << again.error().message;
    expect_identical(*take, *again);
  }
}

TEST(Trc, SaveThenLoadIsBitExactForExtremeValues) {
  // Values no real file holds: extremes, a negative first frame, an irrational rate, gaps.
  MarkerTake take;
  take.names = {"left eye", "Chin"};
  take.rate = 1.0 / 3.0;
  take.units = "in";
  take.first_frame = -7;
  take.frames = {{{1e-300, -1e300, 0.1}, {nan, nan, nan}},
                 {{-0.0, 5e-324, 1.7976931348623157e308}, {std::nextafter(1.0, 2.0), 2.0 / 3.0, -3.0}}};
  auto path = test::temporary_dir() / "extremes.trc";
  ASSERT_TRUE(save_trc(path, take).ok());
  auto again = load_trc(path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  expect_identical(take, *again);

  std::string text = trc_text(take, "extremes.trc");
  EXPECT_EQ(text.substr(0, text.find('\n')), "PathFileType\t4\t(X/Y/Z)\textremes.trc");
  EXPECT_NE(text.find("\n-7\t0.000000\t1e-300\t-1e+300\t0.1\t\t\t\n"), std::string::npos) << text;
}

TEST(Trc, SaveRefusesTakesItCouldNotReadBack) {
  MarkerTake take;
  take.names = {"A", "A"};
  take.rate = 60;
  take.units = "mm";
  take.frames = {{{0, 0, 0}, {1, 1, 1}}};
  auto path = test::temporary_dir() / "refused.trc";
  auto saved = save_trc(path, take);
  ASSERT_FALSE(saved.ok());
  EXPECT_EQ(saved.error().message, path.string() + ": cannot write: marker name 'A' is used twice (markers 1 and 2)");
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_THROW(trc_text(take), std::invalid_argument);

  take.names = {"A", "B\tC"};
  EXPECT_EQ(save_trc(path, take).error().message,
            path.string() + ": cannot write: marker name 'B\tC' has a tab, a line break or surrounding spaces");
  take.names = {"A", "B"};
  take.frames.push_back({{0, 0, 0}});
  EXPECT_EQ(save_trc(path, take).error().message,
            path.string() + ": cannot write: frame index 1 has 1 samples for 2 markers");
  take.frames.pop_back();
  take.units = "ft";
  EXPECT_EQ(save_trc(path, take).error().message,
            path.string() + ": cannot write: unknown units 'ft' (expected mm, cm, m or in)");
}

TEST(Trc, ToleratesWhatRealExportersWrite) {
  // CRLF, no blank line before the data, names with spaces, trailing empty columns, a short row, empty
  // fields, NaN and inf literals, a sample with one component absent, spaces around values.
  const std::string tabbed =
      "PathFileType\t4\t(X/Y/Z)\ttabs.trc\t\r\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\t\r\n"
      "120.00\t120.00\t9\t3\tm\t\r\n"
      "Frame#\tTime\tLeft Eye\t\t\t Right Eye \t\t\tChin\t\t\t\r\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\t\r\n"
      "10\t0.0\t1\t2\t3\t4\t5\t6\t7\t8\t9\t\t\r\n"
      "11\t0.01\t-1.5e1\t+2\t3\r\n"
      "12\t0.02\tnan\tNaN\tnan\t4\tinf\t6\t 7 \t8\t\t\r\n"
      "\r\n";
  auto tabs = load_trc(write("tabs.trc", tabbed));
  ASSERT_TRUE(tabs.ok()) << tabs.error().message;
  EXPECT_EQ(tabs->names, (std::vector<std::string>{"Left Eye", "Right Eye", "Chin"}));
  EXPECT_EQ(tabs->rate, 120.0);
  EXPECT_EQ(tabs->units, "m");
  EXPECT_EQ(tabs->first_frame, 10);
  ASSERT_EQ(tabs->frames.size(), 3u);  // NumFrames says 9: the rows are trusted
  EXPECT_EQ(tabs->frames[0][2], glm::dvec3(7, 8, 9));
  EXPECT_EQ(tabs->frames[1][0], glm::dvec3(-15, 2, 3));
  EXPECT_TRUE(missing(tabs->frames[1][1]));
  EXPECT_TRUE(missing(tabs->frames[2][0]));
  EXPECT_TRUE(missing(tabs->frames[2][1]));
  EXPECT_TRUE(missing(tabs->frames[2][2]));

  // The same with classic Mac line ends (a lone CR).
  std::string mac = tabbed;
  for (size_t at; (at = mac.find("\r\n")) != std::string::npos;) mac.erase(at + 1, 1);
  auto cr_only = load_trc(write("mac.trc", mac));
  ASSERT_TRUE(cr_only.ok()) << cr_only.error().message;
  expect_identical(*tabs, *cr_only);

  // Space separated, a truncated last row: the markers it does not reach are missing.
  auto spaces = load_trc(write("spaces.trc",
                               "PathFileType 4 (X/Y/Z) spaces.trc\n"
                               "DataRate CameraRate NumFrames NumMarkers Units\n"
                               "  60  60  3  2  cm\n"
                               "Frame# Time A B\n"
                               "X1 Y1 Z1 X2 Y2 Z2\n"
                               "\n"
                               "1 0 1 2 3 4 5 6\n"
                               "2 0.0167 1 2 3 4 5 6\n"
                               "3 0.0333 1 2 3 4"));
  ASSERT_TRUE(spaces.ok()) << spaces.error().message;
  EXPECT_EQ(spaces->names, (std::vector<std::string>{"A", "B"}));
  ASSERT_EQ(spaces->frames.size(), 3u);
  EXPECT_EQ(spaces->frames[1][1], glm::dvec3(4, 5, 6));
  EXPECT_EQ(spaces->frames[2][0], glm::dvec3(1, 2, 3));
  EXPECT_TRUE(missing(spaces->frames[2][1]));
}

// A file cut short is read as far as its rows are whole, and says so: with fewer rows than NumFrames, a
// last row without its line break is left out, and the shortfall is warned (as C3D and CSV takes).
TEST(Trc, CutShortFilesReadTheirWholeRowsWithAWarning) {
  const std::string row = "1\t0\t1\t2\t3\t4\t5\t6\n";
  auto cut = parse_trc(header("DataRate\tNumFrames\tUnits", "60\t3\tmm") + row + "2\t0.1\t1\t2\t3\t4", "cut.trc");
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  EXPECT_EQ(cut->frames.size(), 1u);
  EXPECT_EQ(cut->warnings,
            (std::vector<std::string>{
                "the last row (frame 2) ends without a line break: cut short, it is left out",
                "the header declares 3 frames (NumFrames) but the file holds 1 whole rows: reading those (is it cut "
                "short?)"}));
  // Whole rows, fewer than declared: read, and warned.
  auto fewer = parse_trc(header("DataRate\tNumFrames\tUnits", "60\t3\tmm") + row, "fewer.trc");
  ASSERT_TRUE(fewer.ok()) << fewer.error().message;
  EXPECT_EQ(fewer->frames.size(), 1u);
  EXPECT_EQ(fewer->warnings.size(), 1u);
  // More rows than declared: all read, and warned (the header is out of date).
  auto more =
      parse_trc(header("DataRate\tNumFrames\tUnits", "60\t1\tmm") + row + "2\t0.1\t1\t2\t3\t4\t5\t6\n", "more.trc");
  ASSERT_TRUE(more.ok()) << more.error().message;
  EXPECT_EQ(more->frames.size(), 2u);
  EXPECT_EQ(more->warnings, (std::vector<std::string>{"the header declares 1 frames (NumFrames) but the file holds 2 "
                                                      "rows: reading them all (is the header out of date?)"}));
  // As declared: nothing to say.
  auto whole = parse_trc(header("DataRate\tNumFrames\tUnits", "60\t1\tmm") + row, "whole.trc");
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_TRUE(whole->warnings.empty());
  // Nothing whole at all: an error.
  auto none = parse_trc(header("DataRate\tNumFrames\tUnits", "60\t3\tmm") + "1\t0\t1\t2", "none.trc");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, "none.trc: no data rows (the header says 3 frames)");
}

TEST(Trc, BadFilesAreReportedWithFileAndLine) {
  struct Case {
    std::string content;
    std::string message;  // after "path"
  };
  const std::string row = "1\t0\t1\t2\t3\t4\t5\t6\n";
  std::vector<Case> cases = {
      {"hello\n", ":1: not a TRC file (line 1 does not start with 'PathFileType')"},
      {"PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n60\tmm\n",
       ":4: file ends in the header; expected the marker names ('Frame#  Time  name ...')"},
      {header("CameraRate\tNumMarkers\tUnits", "100\t2\tmm") + row, ":2: no DataRate keyword"},
      {header("DataRate\tUnits", "fast\tmm") + row, ":3: DataRate 'fast' is not a positive number"},
      {header("DataRate\tUnits", "0\tmm") + row, ":3: DataRate '0' is not a positive number"},
      {header("DataRate\tUnits", "\tmm") + row, ":3: DataRate '' is not a positive number"},
      {header("DataRate\tNumMarkers", "100\t2") + row, ":2: no Units keyword"},
      {header("DataRate\tUnits", "100\tft") + row, ":3: unknown Units 'ft' (expected mm, cm, m or in)"},
      {header("DataRate\tNumMarkers\tUnits", "100\ttwo\tmm") + row, ":3: NumMarkers 'two' is not a count"},
      {header("DataRate\tNumMarkers\tUnits", "100\t3\tmm") + row,
       ":4: 2 marker names, but NumMarkers on line 3 says 3"},
      {header("DataRate\tUnits", "100\tmm", "A\t\t\tA\t\t") + row,
       ":4: marker name 'A' is used twice (markers 1 and 2)"},
      {header("DataRate\tUnits", "100\tmm", "") + row, ":4: no marker names"},
      {"PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n60\tmm\nA\tB\n\n",
       ":4: expected the marker names line ('Frame#  Time  name ...')"},
      {header() + row + "2\t0.01\t1\t2\t3\t4\t1.2.3\t6\n", ":8: frame 2, marker 'B' Y: '1.2.3' is not a number"},
      {header() + row + "2\t0.01\t1\t2\t3\t4\t5\tabc\n", ":8: frame 2, marker 'B' Z: 'abc' is not a number"},
      {header() + row + "2\t0.01\tx\t\t\t4\t5\t6\n", ":8: frame 2, marker 'A' X: 'x' is not a number"},
      {header() + row + "3\t0.02\t1\t2\t3\t4\t5\t6\n", ":8: frame 3 follows frame 1; frames must be consecutive"},
      {header() + "one\t0\t1\t2\t3\n", ":7: frame number 'one' is not an integer"},
      {header() + "1\tnoon\t1\t2\t3\n", ":7: frame 1: time 'noon' is not a number"},
      {header() + "1\t0\t1\t2\t3\t4\t5\t6\t7\n", ":7: value '7' in column 9 lies beyond the 2 markers named on line 4"},
      {header(), ": no data rows (the header says 2 frames)"},
      {header("DataRate\tUnits", "100\tmm") + "\n\n", ": no data rows"},
  };
  for (size_t c = 0; c < cases.size(); ++c) {
    auto path = write(fmt::format("bad{}.trc", c), cases[c].content);
    EXPECT_EQ(error_of(path), path.string() + cases[c].message) << "case " << c;
  }
  auto absent = test::temporary_dir() / "absent.trc";
  EXPECT_NE(error_of(absent).find(absent.string() + ": cannot open"), std::string::npos);
}

// A scene's mesh may be at no standard scale: its unit a multiple of one ("0.29 cm": one mesh unit is
// 0.29 cm), which converts like the others and is shown with the length it stands for.
TEST(Trc, AUnitMayBeAMultipleOfOne) {
  EXPECT_NEAR(*unit_scale("0.29 cm", "mm"), 2.9, 1e-15);
  EXPECT_NEAR(*unit_scale("mm", "0.29 cm"), 1.0 / 2.9, 1e-15);
  EXPECT_NEAR(*unit_scale("2 in", "cm"), 5.08, 1e-15);
  EXPECT_EQ(millimetres_per_unit("1e-3 m"), 1.0);
  for (const char* bad :
       {"0 cm", "-1 cm", "x cm", "0.29cm", "0.29  cm", "0.29 ft", "inf cm", "nan cm", "1e999 cm", " cm", "0.29 "})
    EXPECT_FALSE(millimetres_per_unit(bad).has_value()) << bad;
  EXPECT_EQ(scaled_unit(0.2935, "cm"), "0.2935 cm");
  EXPECT_EQ(scaled_unit(1.0, "cm"), "cm");
  EXPECT_EQ(length_text(0.478, "cm"), "0.478 cm");
  EXPECT_EQ(length_text(2.0, "0.29 cm"), "2 units (0.58 cm)");
}

// A take may be gzipped, as meshes may (the name says so); a FIFO or a folder is refused by name before
// anything blocks on it; a gzip that inflates past the stated limit is refused with the limit.
TEST(Trc, GzippedTakesAndOnlyRegularFiles) {
  const std::string row = "1\t0\t1\t2\t3\t4\t5\t6\n";
  const auto plain = write("zipped.trc", header("DataRate\tNumFrames\tUnits", "60\t1\tmm") + row);
  ASSERT_EQ(std::system(("gzip -kf " + plain.string()).c_str()), 0);
  auto zipped = load_trc(plain.string() + ".gz");
  ASSERT_TRUE(zipped.ok()) << zipped.error().message;
  auto unzipped = load_trc(plain);
  ASSERT_TRUE(unzipped.ok());
  EXPECT_EQ(zipped->frames, unzipped->frames);
  EXPECT_EQ(zipped->names, unzipped->names);
  EXPECT_EQ(without_gz("a/take.trc.GZ"), std::filesystem::path("a/take.trc"));

  const auto fifo = plain.parent_path() / "pipe.trc";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto from_fifo = load_trc(fifo);
  ASSERT_FALSE(from_fifo.ok());
  EXPECT_EQ(from_fifo.error().message, fifo.string() + ": not a regular file (a FIFO)");
  auto from_folder = load_trc(plain.parent_path());
  ASSERT_FALSE(from_folder.ok());
  EXPECT_NE(from_folder.error().message.find("not a regular file (a folder)"), std::string::npos);

  ::setenv("FACEWARP_MAX_INPUT_MB", "0.00001", 1);
  auto too_large = load_trc(plain.string() + ".gz");
  ::unsetenv("FACEWARP_MAX_INPUT_MB");
  ASSERT_FALSE(too_large.ok());
  EXPECT_NE(too_large.error().message.find("decompresses to more than 0 MB (FACEWARP_MAX_INPUT_MB raises the limit)"),
            std::string::npos)
      << too_large.error().message;
  EXPECT_EQ(max_input_megabytes(), 4096.0);
}

TEST(Trc, UnitsConvertExactlyWhereTheRatioIsExact) {
  EXPECT_EQ(*unit_scale("mm", "cm"), 0.1);
  EXPECT_EQ(*unit_scale("cm", "mm"), 10.0);
  EXPECT_EQ(*unit_scale("m", "mm"), 1000.0);
  EXPECT_EQ(*unit_scale("mm", "m"), 0.001);
  EXPECT_EQ(*unit_scale("in", "mm"), 25.4);
  EXPECT_EQ(*unit_scale("in", "in"), 1.0);
  EXPECT_NEAR(*unit_scale("in", "cm"), 2.54, 1e-15);
  EXPECT_NEAR(*unit_scale("cm", "in") * *unit_scale("in", "cm"), 1.0, 1e-15);
  EXPECT_EQ(unit_scale("ft", "mm").error().message,
            "unknown unit 'ft' (expected mm, cm, m or in, or a multiple: \"0.29 cm\")");
  EXPECT_EQ(unit_scale("mm", "MM").error().message,
            "unknown unit 'MM' (expected mm, cm, m or in, or a multiple: \"0.29 cm\")");

  MarkerTake take;
  take.names = {"A", "B"};
  take.rate = 60;
  take.units = "cm";
  take.frames = {{{14.123840000000001, -2.5, 0}, {nan, nan, nan}}};
  convert_units(take, "mm");
  EXPECT_EQ(take.units, "mm");
  EXPECT_EQ(take.frames[0][0], glm::dvec3(14.123840000000001 * 10, -25, 0));
  EXPECT_TRUE(missing(take.frames[0][1]));
  convert_units(take, "m");
  EXPECT_EQ(take.units, "m");
  EXPECT_NEAR(take.frames[0][0].x, 0.1412384, 1e-15);
  EXPECT_THROW(convert_units(take, "yd"), std::invalid_argument);
  EXPECT_EQ(take.units, "m");
}

}  // namespace
}  // namespace facewarp
