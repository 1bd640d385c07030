// C3D takes: the c3d.org sample01 capture in all six encodings (Intel, MIPS, DEC x integer, float) reads
// to the same labels, frames and positions; missing samples follow the residual word; broken and
// truncated files are reported as errors naming the file (and the frame, for a cut-short file). Vicon
// files: subject prefixes come off the names, model outputs (angles, forces, ...) are left out. The
// writer: what it writes reads back to the same take.
#include "geometry/c3d.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "geometry/trc.h"
#include "test_support.h"

namespace facewarp {
namespace {

const std::filesystem::path samples = "c3d/btkdata/Input/C3DSamples";
const std::filesystem::path sample01 = samples / "c3d.org/sample01";
const char* const encodings[] = {"Eb015pi.c3d", "Eb015pr.c3d", "Eb015si.c3d",
                                 "Eb015sr.c3d", "Eb015vi.c3d", "Eb015vr.c3d"};
// Eb015?i.c3d stores POINT:SCALE 0.0833333 (mm per integer step).
const double integer_step = 0.0833334;

bool missing(const glm::dvec3& p) {
  return std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z);
}

MarkerTake load(const std::filesystem::path& relative) {
  auto take = load_c3d(test::data_dir() / relative);
  EXPECT_TRUE(take.ok()) << (take.ok() ? "" : take.error().message);
  return take.ok() ? *take : MarkerTake{};
}

std::string error_of(const std::filesystem::path& path) {
  auto take = load_c3d(path);
  EXPECT_FALSE(take.ok());
  return take.ok() ? "" : take.error().message;
}

TEST(C3d, AllSixEncodingsOfSample01AgreeOnTheTake) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  const MarkerTake reference = load(sample01 / "Eb015pr.c3d");
  ASSERT_EQ(reference.names.size(), 26u);
  EXPECT_EQ(reference.names.front(), "RFT1");
  EXPECT_EQ(reference.names[22], "PV1");
  EXPECT_EQ(reference.names.back(), "pv4");  // the file's own spelling
  for (const char* name : encodings) {
    SCOPED_TRACE(name);
    const MarkerTake take = load(sample01 / name);
    EXPECT_EQ(take.names, reference.names);
    EXPECT_EQ(take.rate, 50.0);
    EXPECT_EQ(take.units, "mm");
    EXPECT_EQ(take.first_frame, 1);
    ASSERT_EQ(take.frames.size(), 450u);
    bool integer = name[6] == 'i';
    size_t differing = 0;
    for (size_t f = 0; f < take.frames.size(); ++f) {
      ASSERT_EQ(take.frames[f].size(), 26u);
      for (size_t m = 0; m < 26; ++m) {
        const glm::dvec3& a = take.frames[f][m];
        const glm::dvec3& b = reference.frames[f][m];
        if (missing(a) || missing(b)) {
          differing += missing(a) != missing(b);
          continue;
        }
        for (int axis = 0; axis < 3; ++axis)
          differing += integer ? std::abs(a[axis] - b[axis]) > integer_step : a[axis] != b[axis];
      }
    }
    EXPECT_EQ(differing, 0u);
  }
}

TEST(C3d, SameTypeEncodingsAgreeExactly) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  const MarkerTake intel = load(sample01 / "Eb015pi.c3d");
  for (const char* name : {"Eb015si.c3d", "Eb015vi.c3d"}) {
    SCOPED_TRACE(name);
    const MarkerTake take = load(sample01 / name);
    ASSERT_EQ(take.frames.size(), intel.frames.size());
    size_t differing = 0;
    for (size_t f = 0; f < take.frames.size(); ++f)
      for (size_t m = 0; m < 26; ++m)
        for (int axis = 0; axis < 3; ++axis) {
          double a = take.frames[f][m][axis], b = intel.frames[f][m][axis];
          differing += !(a == b || (std::isnan(a) && std::isnan(b)));
        }
    EXPECT_EQ(differing, 0u);
  }
}

TEST(C3d, SpotValuesAndMissingSamples) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015vr.c3d");
  for (const char* name : {"Eb015pr.c3d", "Eb015sr.c3d", "Eb015vr.c3d"}) {
    SCOPED_TRACE(name);
    const MarkerTake take = load(sample01 / name);
    ASSERT_EQ(take.frames.size(), 450u);
    EXPECT_EQ(take.frames[0][0], glm::dvec3(248.58334f, 226.83334f, 37.416668f));
    EXPECT_EQ(take.frames[200][7], glm::dvec3(272.58334f, 793.16669f, 303.33334f));
    // LFT1 is occluded at the start and pv4 at the end: their residual words are negative.
    EXPECT_TRUE(missing(take.frames[0][3]));
    EXPECT_TRUE(missing(take.frames[1][3]));
    EXPECT_TRUE(missing(take.frames[449][25]));
    size_t missing_count = 0;
    for (const auto& frame : take.frames)
      for (const auto& p : frame) missing_count += missing(p);
    EXPECT_EQ(missing_count, 226u);
  }
}

// BTK rewrote one capture as float and integer; the integer file flags invalid samples with residual
// word 0x8000 (low byte 0), the float file with -32768.0: both must give the same missing samples.
TEST(C3d, NegativeResidualWordMarksMissingInIntegerData) {
  FACEWARP_REQUIRE_DATA(samples / "others/ADemo1_rewrite_c3d_pc_integer.c3d");
  const MarkerTake integer = load(samples / "others/ADemo1_rewrite_c3d_pc_integer.c3d");
  const MarkerTake real = load(samples / "others/ADemo1_rewrite_c3d_pc_float.c3d");
  ASSERT_EQ(integer.frames.size(), real.frames.size());
  EXPECT_EQ(integer.names, real.names);
  size_t missing_count = 0, disagreeing = 0;
  for (size_t f = 0; f < integer.frames.size(); ++f)
    for (size_t m = 0; m < integer.names.size(); ++m) {
      missing_count += missing(integer.frames[f][m]);
      disagreeing += missing(integer.frames[f][m]) != missing(real.frames[f][m]);
    }
  EXPECT_EQ(missing_count, 85u);
  EXPECT_EQ(disagreeing, 0u);
}

TEST(C3d, BrokenFilesAreErrors) {
  FACEWARP_REQUIRE_DATA(samples / "others/parameterOverflow.c3d");
  // README: "Parameter ANALYSIS:VALUES is outside of the parameter section."
  std::string message = error_of(test::data_dir() / samples / "others/parameterOverflow.c3d");
  EXPECT_NE(message.find("parameterOverflow.c3d"), std::string::npos) << message;
  EXPECT_NE(message.find("bad parameter section"), std::string::npos) << message;
  // c3d.org readme: an "empty" group record whose offset to the next record is -1.
  message = error_of(test::data_dir() / samples / "c3d.org/sample18/bad_parameter_section.c3d");
  EXPECT_NE(message.find("bad parameter section"), std::string::npos) << message;
  // c3d.org readme: "a 3D data block but no parameters to describe the data".
  message = error_of(test::data_dir() / samples / "c3d.org/sample20/phasespace_sample.c3d");
  EXPECT_NE(message.find("bad parameter section"), std::string::npos) << message;
  // c3d.org readme: POINT:DATA_START is 0 and string parameters have length 0 (critical errors).
  EXPECT_FALSE(error_of(test::data_dir() / samples / "c3d.org/sample13/Dance.c3d").empty());
}

// README: POINT:LABELS lacks its description length byte; records are found by their offsets, so the
// take still reads.
TEST(C3d, MissingDescriptionLengthByteStillReads) {
  FACEWARP_REQUIRE_DATA(samples / "others/mocap36.c3d");
  const MarkerTake take = load(samples / "others/mocap36.c3d");
  EXPECT_EQ(take.names.size(), 36u);
  EXPECT_EQ(take.frames.size(), 1380u);
  EXPECT_EQ(take.rate, 100.0);
}

// Equal frames, a missing sample (NaN) equal to a missing one.
bool same_frames(const std::vector<std::vector<glm::dvec3>>& a, const std::vector<std::vector<glm::dvec3>>& b) {
  if (a.size() != b.size()) return false;
  for (size_t f = 0; f < a.size(); ++f) {
    if (a[f].size() != b[f].size()) return false;
    for (size_t m = 0; m < a[f].size(); ++m)
      if (!(a[f][m] == b[f][m]) && !(missing(a[f][m]) && missing(b[f][m]))) return false;
  }
  return true;
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::filesystem::path write(const std::string& name, const std::string& content) {
  auto path = test::temporary_dir() / name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

// A file that declares more frames than it holds is read as far as its frames are whole, as mainstream
// readers return the frames present, with a warning naming the count and the missing frames.
TEST(C3d, TruncatedFileReadsTheWholeFramesWithAWarning) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  std::string bytes = read_bytes(test::data_dir() / sample01 / "Eb015pi.c3d");
  const MarkerTake whole = load(sample01 / "Eb015pi.c3d");
  EXPECT_TRUE(whole.warnings.empty());
  // Data starts at block 11; a frame is 26 points x 4 words + 64 analog words, 2 bytes each. Cutting
  // 10 bytes into the 101st frame also checks that the analog samples were skipped.
  const size_t data_start = 10 * 512, frame_bytes = (26 * 4 + 64) * 2;
  for (size_t extra : {size_t{10}, size_t{0}}) {
    auto cut = load_c3d(write("cut.c3d", bytes.substr(0, data_start + 100 * frame_bytes + extra)));
    ASSERT_TRUE(cut.ok()) << cut.error().message;
    ASSERT_EQ(cut->frames.size(), 100u);
    EXPECT_TRUE(same_frames({cut->frames[99]}, {whole.frames[99]}));
    ASSERT_EQ(cut->warnings.size(), 1u);
    EXPECT_EQ(cut->warnings[0],
              "the file declares 450 frames but holds 100 whole: frames 101 to 450 are missing (is it cut short?)");
  }
  // Not even one whole frame: an error naming the first.
  std::string message = error_of(write("cut.c3d", bytes.substr(0, data_start + 10)));
  EXPECT_NE(message.find("truncated file: frame 1 (1 of 450) is cut short"), std::string::npos) << message;
}

// POINT:DATA_START 0 with the header's data start right: the header's is used (mainstream readers do),
// with a warning; both 0 is an error naming both fields.
TEST(C3d, DataStartZeroFallsBackOnTheHeader) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  std::string bytes = read_bytes(test::data_dir() / sample01 / "Eb015pi.c3d");
  const MarkerTake whole = load(sample01 / "Eb015pi.c3d");
  // The DATA_START record: name, offset word, type byte, dimension count (0), then the word itself.
  const size_t name = bytes.find("DATA_START", 512);
  ASSERT_NE(name, std::string::npos);
  const size_t value = name + 10 + 2 + 1 + 1;
  ASSERT_EQ(bytes[name + 10 + 2 + 1], 0) << "a scalar";
  ASSERT_EQ(static_cast<unsigned char>(bytes[value]) | static_cast<unsigned char>(bytes[value + 1]) << 8, 11);
  bytes[value] = bytes[value + 1] = 0;
  auto zero = load_c3d(write("zero_start.c3d", bytes));
  ASSERT_TRUE(zero.ok()) << zero.error().message;
  EXPECT_TRUE(same_frames(zero->frames, whole.frames));
  ASSERT_EQ(zero->warnings.size(), 1u);
  EXPECT_EQ(zero->warnings[0], "POINT:DATA_START is 0; the header's data start (block 11) is used");
  bytes[16] = bytes[17] = 0;  // the header's word 9
  std::string message = error_of(write("zero_both.c3d", bytes));
  EXPECT_NE(message.find("the data start block is 0 (POINT:DATA_START and the header's word 9)"), std::string::npos)
      << message;
}

TEST(C3d, NotAC3dFileAndUnknownProcessor) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  std::string message = error_of(write("text.c3d", "PathFileType\t4\t(X/Y/Z)\n"));
  EXPECT_NE(message.find("text.c3d"), std::string::npos) << message;
  EXPECT_NE(message.find("not a C3D file"), std::string::npos) << message;

  std::string bytes = read_bytes(test::data_dir() / sample01 / "Eb015pi.c3d");
  bytes[512 + 3] = 90;  // processor type byte of the parameter section (block 2)
  message = error_of(write("cpu.c3d", bytes));
  EXPECT_NE(message.find("unknown processor type 90"), std::string::npos) << message;
}

TEST(C3d, UnsupportedUnitsAreNamed) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pi.c3d");
  std::string bytes = read_bytes(test::data_dir() / sample01 / "Eb015pi.c3d");
  // A UNITS record: name, offset word, type, dimension count, dimensions, then the characters. ANALOG
  // has a UNITS parameter too ("nt  "); POINT's is the one holding "mm".
  size_t text = std::string::npos;
  for (size_t at = bytes.find("UNITS"); at != std::string::npos && text == std::string::npos;
       at = bytes.find("UNITS", at + 1)) {
    size_t candidate = at + 5 + 4 + static_cast<unsigned char>(bytes[at + 5 + 3]);
    if (bytes.compare(candidate, 2, "mm") == 0) text = candidate;
  }
  ASSERT_NE(text, std::string::npos);
  bytes[text] = 'f';
  bytes[text + 1] = 't';
  std::string message = error_of(write("feet.c3d", bytes));
  EXPECT_NE(message.find("POINT:UNITS 'ft"), std::string::npos) << message;
}

// c3d.org sample04 (Vicon, subject "Matt"): prefixed labels, Plug-in Gait angles, forces, moments and
// powers listed in POINT:ANGLES, FORCES, MOMENTS, POWERS (named by POINT:TYPE_GROUPS).
TEST(C3d, ViconSubjectPrefixesAndModelOutputs) {
  FACEWARP_REQUIRE_DATA(samples / "c3d.org/sample04/sub_labels.c3d");
  const MarkerTake take = load(samples / "c3d.org/sample04/sub_labels.c3d");
  ASSERT_FALSE(take.names.empty());
  EXPECT_EQ(take.names.front(), "C7");
  EXPECT_EQ(take.label(0), "Matt:C7");
  ASSERT_EQ(take.labels.size(), take.names.size());
  for (size_t m = 0; m < take.names.size(); ++m) {
    EXPECT_EQ(take.names[m].find(':'), std::string::npos) << take.labels[m];
    EXPECT_EQ(take.names[m].find("Angles"), std::string::npos) << take.labels[m];
    EXPECT_EQ(take.names[m].find("Force"), std::string::npos) << take.labels[m];
  }
  EXPECT_GE(take.marker_index("RKNE"), 0);
  EXPECT_GE(take.marker_index("N"), 0);  // a label without prefix stays as it is
  EXPECT_EQ(take.label(static_cast<size_t>(take.marker_index("N"))), "N");
  ASSERT_EQ(take.warnings.size(), 1u);
  EXPECT_EQ(take.warnings[0].find("28 point(s) that are not markers (listed in POINT:ANGLES, FORCES, MOMENTS, "
                                  "POWERS) are left out: Matt:LHipAngles, Matt:LKneeAngles"),
            0u)
      << take.warnings[0];
  for (const auto& frame : take.frames) ASSERT_EQ(frame.size(), take.names.size());
}

// Equal frames to float precision, missing samples where the other's are.
size_t differing_samples(const MarkerTake& a, const MarkerTake& b) {
  size_t differing = 0;
  for (size_t f = 0; f < a.frames.size(); ++f)
    for (size_t m = 0; m < a.names.size(); ++m) {
      const glm::dvec3 &p = a.frames[f][m], &q = b.frames[f][m];
      if (missing(p) || missing(q)) {
        differing += missing(p) != missing(q);
        continue;
      }
      for (int axis = 0; axis < 3; ++axis)
        differing += static_cast<float>(p[axis]) != static_cast<float>(q[axis]) || q[axis] != double(float(q[axis]));
    }
  return differing;
}

TEST(C3d, WrittenTakesReadBack) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pr.c3d");
  // A real float file: written again, it reads back the same, sample for sample.
  const MarkerTake sample = load(sample01 / "Eb015pr.c3d");
  auto path = test::temporary_dir() / "Eb015.c3d";
  ASSERT_TRUE(save_c3d(path, sample).ok());
  auto again = load_c3d(path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->names, sample.names);
  EXPECT_EQ(again->rate, 50.0);
  EXPECT_EQ(again->units, "mm");
  EXPECT_EQ(again->first_frame, 1);
  EXPECT_TRUE(again->warnings.empty());
  EXPECT_TRUE(same_frames(again->frames, sample.frames));
  EXPECT_EQ(std::filesystem::file_size(path) % 512, 0u);

  // The AnimFace capture (cm, 60 Hz): 41 markers, more than 255 with copies (LABELS2), first frame 0.
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  auto trc = load_trc(test::data_dir() / "mocap/animface/JawMoCap.trc");
  ASSERT_TRUE(trc.ok());
  MarkerTake wide = *trc;
  wide.frames.resize(40);
  wide.first_frame = 0;
  const size_t base = wide.names.size();
  for (int copy = 1; wide.names.size() < 300; ++copy)
    for (size_t m = 0; m < base && wide.names.size() < 300; ++m) {
      wide.names.push_back(fmt::format("{}_{}", trc->names[m], copy));
      for (auto& frame : wide.frames) frame.push_back(frame[m] + glm::dvec3(copy));
    }
  wide.frames[7][299] = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  auto read = parse_c3d(c3d_bytes(wide), "wide.c3d");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read->names, wide.names);
  EXPECT_EQ(read->units, "cm");
  EXPECT_EQ(read->rate, 60.0);
  EXPECT_EQ(read->first_frame, 0);
  ASSERT_EQ(read->frames.size(), 40u);
  EXPECT_TRUE(missing(read->frames[7][299]));
  EXPECT_EQ(differing_samples(wide, *read), 0u);

  // Frame numbers beyond the header's 16 bits.
  wide.first_frame = 70000;
  read = parse_c3d(c3d_bytes(wide), "late.c3d");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read->first_frame, 70000);
  EXPECT_EQ(read->frames.size(), 40u);
}

TEST(C3d, SaveRefusesTakesItCannotWrite) {
  MarkerTake take;
  take.names = {"a", "b"};
  take.rate = 100;
  take.units = "mm";
  take.frames = {{glm::dvec3(1), glm::dvec3(2)}};
  auto path = test::temporary_dir() / "refused.c3d";
  auto refused = [&](const MarkerTake& bad) {
    auto saved = save_c3d(path, bad);
    EXPECT_FALSE(saved.ok());
    EXPECT_THROW(c3d_bytes(bad), std::invalid_argument);
    EXPECT_FALSE(std::filesystem::exists(path));
    return saved.ok() ? std::string() : saved.error().message;
  };
  MarkerTake bad = take;
  bad.names[1] = "a";
  EXPECT_NE(refused(bad).find("refused.c3d: cannot write: marker name 'a' is used twice"), std::string::npos);
  bad = take;
  bad.first_frame = -3;
  EXPECT_NE(refused(bad).find("first frame -3 is negative"), std::string::npos);
  bad = take;
  bad.frames[0][1].x = 1e39;
  EXPECT_NE(refused(bad).find("frame 1, marker 'b': a value is beyond a float"), std::string::npos);
  bad = take;
  bad.labels = {"S:a"};
  EXPECT_NE(refused(bad).find("the take has 1 labels for 2 markers"), std::string::npos);
  bad.names[0] = std::string(256, 'x');
  bad.labels.clear();
  EXPECT_NE(refused(bad).find("longer than 255 characters"), std::string::npos);
  ASSERT_TRUE(save_c3d(path, take).ok());
}

// Records appended to a C3D file's parameter section (before the record with no name that ends it):
// a POINT:ANGLES list, as Vicon Nexus writes one.
std::string with_angles_list(std::string bytes, const std::vector<std::string>& angles) {
  const size_t section = 512, end_field = bytes.find("ACTUAL_END_FIELD", section);
  EXPECT_NE(end_field, std::string::npos);
  // name, offset word, type, one dimension (2), two words, no description.
  const size_t end = end_field + 16 + 2 + 1 + 1 + 1 + 4 + 1;
  size_t length = 0;
  for (const auto& name : angles) length = std::max(length, name.size());
  std::string record = "\x06\x01";
  record += "ANGLES";
  std::string body = "\xFF\x02";
  body += static_cast<char>(length);
  body += static_cast<char>(angles.size());
  for (const auto& name : angles) body += name + std::string(length - name.size(), ' ');
  body += '\0';
  record += static_cast<char>((body.size() + 2) & 0xFF);
  record += static_cast<char>((body.size() + 2) >> 8);
  record += body;
  const size_t data_start = 512 * (static_cast<unsigned char>(bytes[512 + 2]) + 1);
  EXPECT_LT(end + record.size() + 2, data_start) << "room left in the parameter section";
  EXPECT_EQ(bytes.substr(end, record.size() + 2), std::string(record.size() + 2, '\0'));
  bytes.replace(end, record.size(), record);
  return bytes;
}

// A Vicon-style file made from sample01: every label with the subject prefix, four angle points.
TEST(C3d, ViconStyleFileMadeFromSample01) {
  FACEWARP_REQUIRE_DATA(sample01 / "Eb015pr.c3d");
  const MarkerTake sample = load(sample01 / "Eb015pr.c3d");
  MarkerTake vicon = sample;
  std::vector<std::string> angles = {"Subject:LHipAngles", "Subject:LKneeAngles", "Subject:RHipAngles",
                                     "Subject:RKneeAngles"};
  for (auto& name : vicon.names) name = "Subject:" + name;
  for (const auto& name : angles) vicon.names.push_back(name);
  for (auto& frame : vicon.frames)
    for (size_t k = 0; k < angles.size(); ++k) frame.push_back(glm::dvec3(10.0 * static_cast<double>(k), -5.0, 90.0));
  const std::string bytes = with_angles_list(c3d_bytes(vicon), angles);
  auto take = parse_c3d(bytes, "vicon.c3d");
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ(take->names, sample.names);
  ASSERT_EQ(take->labels.size(), sample.names.size());
  EXPECT_EQ(take->labels.front(), "Subject:RFT1");
  EXPECT_EQ(take->rate, 50.0);
  EXPECT_EQ(take->units, "mm");
  EXPECT_EQ(take->first_frame, 1);
  EXPECT_TRUE(same_frames(take->frames, sample.frames));
  EXPECT_EQ(take->warnings, (std::vector<std::string>{"4 point(s) that are not markers (listed in POINT:ANGLES) are "
                                                      "left out: Subject:LHipAngles, Subject:LKneeAngles, "
                                                      "Subject:RHipAngles, Subject:RKneeAngles"}));

  // Written again, the labels keep their prefix.
  auto again = parse_c3d(c3d_bytes(*take), "again.c3d");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->labels, take->labels);
  EXPECT_EQ(again->names, take->names);

  // Two subjects with equal marker names keep their prefixes.
  MarkerTake two = sample;
  two.names[0] = "A:LBRO";
  two.names[1] = "B:LBRO";
  two.names[2] = "A:RBRO";
  auto both = parse_c3d(c3d_bytes(two), "two.c3d");
  ASSERT_TRUE(both.ok()) << both.error().message;
  EXPECT_EQ(both->names[0], "A:LBRO");
  EXPECT_EQ(both->names[1], "B:LBRO");
  EXPECT_EQ(both->names[2], "RBRO");
  EXPECT_EQ(both->warnings, (std::vector<std::string>{"2 label(s) keep their subject prefix, as their names without "
                                                      "it would be equal: A:LBRO, B:LBRO"}));
  // Only model outputs: no markers.
  MarkerTake only_angles = vicon;
  only_angles.names.erase(only_angles.names.begin(), only_angles.names.end() - 4);
  for (auto& frame : only_angles.frames) frame.erase(frame.begin(), frame.end() - 4);
  auto none = parse_c3d(with_angles_list(c3d_bytes(only_angles), angles), "angles.c3d");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("angles.c3d: the file holds no markers: all 4 points are listed in "
                                      "POINT:ANGLES"),
            std::string::npos)
      << none.error().message;
}

}  // namespace
}  // namespace facewarp
