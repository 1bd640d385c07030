// Live OSC streams on this machine's loopback: a take sent and recorded frame for frame (single
// precision, order kept), frames dropped or reordered on the way recorded as gaps (exactly those), bad
// packets counted and ignored, a sender that restarts picked up; and `facewarp stream` into `facewarp
// record` at 120 Hz, as two processes.
#include "app/live_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <lo/lo.h>

#include "app/studio_session.h"
#include "geometry/take_formats.h"
#include "test_support.h"

namespace facewarp {
namespace {

MarkerTake default_take() {
  auto take = load_take_file(test::source_dir() / "scenes/default_take.trc");
  if (!take) throw std::runtime_error(take.error().message);
  return std::move(*take);
}

std::string to_port(int port) {
  return "osc.udp://127.0.0.1:" + std::to_string(port);
}

// Sends `order` (frame indices of `take`, in the order given), polling after each send so that the
// loopback's buffer never fills; returns what the receiver took, recorded.
MarkerTake send_and_record(const MarkerTake& take, const std::vector<size_t>& order, OscReceiver& receiver,
                           int32_t session = 7) {
  auto sender = OscSender::open(to_port(receiver.port()));
  EXPECT_TRUE(sender.ok());
  TakeRecorder recorder;
  for (size_t f : order) {
    EXPECT_TRUE((*sender)->send(live_frame(take, f, session)).ok());
    for (const auto& frame : receiver.poll(20)) recorder.add(frame);
  }
  for (int idle = 0; idle < 5; ++idle)
    for (const auto& frame : receiver.poll(20)) recorder.add(frame);
  return recorder.take();
}

// Whether frame g of `recorded` is frame f of `original` in single precision, every marker by name.
bool same_frame(const MarkerTake& recorded, size_t g, const MarkerTake& original, size_t f) {
  for (size_t m = 0; m < original.names.size(); ++m) {
    const int r = recorded.marker_index(original.names[m]);
    if (r < 0) return false;
    if (recorded.frames[g][static_cast<size_t>(r)] != glm::dvec3(glm::vec3(original.frames[f][m]))) return false;
  }
  return true;
}

bool all_missing(const std::vector<glm::dvec3>& row) {
  return std::none_of(row.begin(), row.end(), [](const glm::dvec3& p) { return is_measured(p); });
}

TEST(LiveStream, ATakeIsRecordedFrameForFrame) {
  const MarkerTake take = default_take();
  auto receiver = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(receiver.ok()) << receiver.error().message;
  ASSERT_GT((*receiver)->port(), 0);
  std::vector<size_t> order(take.frames.size());
  for (size_t f = 0; f < order.size(); ++f) order[f] = f;
  const MarkerTake recorded = send_and_record(take, order, **receiver);
  EXPECT_EQ(recorded.names, take.names);
  EXPECT_EQ(recorded.first_frame, take.first_frame);
  EXPECT_EQ(recorded.rate, take.rate);
  EXPECT_EQ(recorded.units, take.units);
  ASSERT_EQ(recorded.frames.size(), take.frames.size());
  for (size_t f = 0; f < take.frames.size(); ++f) EXPECT_TRUE(same_frame(recorded, f, take, f)) << f;
  EXPECT_EQ((*receiver)->stats().frames, static_cast<long>(take.frames.size()));
  EXPECT_EQ((*receiver)->stats().malformed, 0);
}

TEST(LiveStream, DroppedAndReorderedFramesAreExactlyTheGaps) {
  const MarkerTake take = default_take();
  auto receiver = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(receiver.ok()) << receiver.error().message;
  // 1 % of the frames never sent (one in a hundred, starting at 17), and every 25th pair swapped: the
  // later one overtakes, the earlier arrives late and is dropped.
  std::vector<size_t> order;
  std::set<size_t> gaps;
  for (size_t f = 0; f < take.frames.size(); ++f) {
    if (f % 100 == 17) {
      gaps.insert(f);
      continue;
    }
    if (f % 25 == 4 && f + 1 < take.frames.size() && (f + 1) % 100 != 17) {
      order.push_back(f + 1);
      order.push_back(f);
      gaps.insert(f);
      ++f;
      continue;
    }
    order.push_back(f);
  }
  ASSERT_GE(gaps.size(), 6u);
  const MarkerTake recorded = send_and_record(take, order, **receiver);
  ASSERT_EQ(recorded.frames.size(), take.frames.size());
  for (size_t f = 0; f < take.frames.size(); ++f) {
    if (gaps.count(f))
      EXPECT_TRUE(all_missing(recorded.frames[f])) << f;
    else
      EXPECT_TRUE(same_frame(recorded, f, take, f)) << f;
  }
  EXPECT_EQ((*receiver)->stats().out_of_order, static_cast<long>(gaps.size()) - 2);  // frames 17 and 117 not sent
  // A marker occluded in a frame is a gap of that marker only.
  MarkerTake occluded = take;
  occluded.frames[3][5] = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  auto again = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(again.ok());
  const MarkerTake with_gap = send_and_record(occluded, {2, 3, 4}, **again);
  ASSERT_EQ(with_gap.frames.size(), 3u);
  EXPECT_FALSE(is_measured(with_gap.frames[1][static_cast<size_t>(with_gap.marker_index(take.names[5]))]));
  EXPECT_TRUE(is_measured(with_gap.frames[1][static_cast<size_t>(with_gap.marker_index(take.names[6]))]));
}

TEST(LiveStream, BadPacketsAreCountedAndIgnoredAndARestartIsPickedUp) {
  const MarkerTake take = default_take();
  auto receiver = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(receiver.ok()) << receiver.error().message;
  const int port = (*receiver)->port();
  // Not OSC at all, through a plain UDP socket.
  const int socket = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char garbage[] = "\x01\x02not an OSC packet";
  ::sendto(socket, garbage, sizeof garbage, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  ::close(socket);
  // A marker outside a bundle, an address of another space (twice: listed once), and a frame whose
  // header announces more markers than it holds.
  lo_address address = lo_address_new("127.0.0.1", std::to_string(port).c_str());
  lo_send(address, "/facewarp/marker", "sfff", "chin", 1.0f, 2.0f, 3.0f);
  lo_send(address, "/tracker/blendshapes", "f", 0.5f);
  lo_send(address, "/tracker/blendshapes", "f", 0.25f);
  lo_bundle short_bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message header = lo_message_new();
  lo_message_add_int32(header, 1);
  lo_message_add_double(header, 0.0);
  lo_message_add_double(header, 30.0);
  lo_message_add_string(header, "cm");
  lo_message_add_int32(header, 3);
  lo_message_add_int32(header, 2);
  lo_bundle_add_message(short_bundle, "/facewarp/frame", header);
  lo_send_bundle(address, short_bundle);
  lo_bundle_free_recursive(short_bundle);
  lo_address_free(address);
  for (int k = 0; k < 5; ++k) EXPECT_TRUE((*receiver)->poll(20).empty());
  const LiveStats& stats = (*receiver)->stats();
  EXPECT_GE(stats.malformed, 4);
  EXPECT_EQ(stats.frames, 0);
  EXPECT_EQ(stats.unknown_addresses, std::vector<std::string>{"/tracker/blendshapes"});
  // Then real frames; then the sender restarts (a new session) from the take's start again: both runs
  // are taken, the second after the first in the recording.
  auto sender = OscSender::open(to_port(port));
  ASSERT_TRUE(sender.ok());
  TakeRecorder recorder;
  for (int32_t session : {11, 12})
    for (size_t f = 0; f < 10; ++f) {
      ASSERT_TRUE((*sender)->send(live_frame(take, f, session)).ok());
      for (const auto& frame : (*receiver)->poll(20)) recorder.add(frame);
    }
  for (const auto& frame : (*receiver)->poll(50)) recorder.add(frame);
  EXPECT_EQ(stats.frames, 20);
  EXPECT_EQ(stats.restarts, 1);
  const MarkerTake recorded = recorder.take();
  ASSERT_EQ(recorded.frames.size(), 20u);
  for (size_t f = 0; f < 20; ++f) EXPECT_TRUE(same_frame(recorded, f, take, f % 10)) << f;
}

TEST(LiveStream, UrlsAreChecked) {
  EXPECT_FALSE(OscSender::open("udp://127.0.0.1:9000").ok());
  EXPECT_FALSE(OscSender::open("osc.udp://:9000").ok());
  auto bad_port = OscReceiver::listen("osc.udp://:99999");
  ASSERT_FALSE(bad_port.ok());
  EXPECT_NE(bad_port.error().message.find("the port must be a number up to 65535"), std::string::npos);
  // A port already taken is refused by name.
  auto first = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(first.ok());
  auto taken = OscReceiver::listen("osc.udp://:" + std::to_string((*first)->port()));
  ASSERT_FALSE(taken.ok());
  EXPECT_NE(taken.error().message.find("cannot listen there"), std::string::npos);
}

// The Python sender of the docs (tools/osc_sender_example.py, pyliblo from Debian's python3-liblo, run by
// Debian's python3) into the receiver: its three markers on their circles, every frame.
TEST(LiveStream, ThePythonSenderExampleIsReceived) {
  auto receiver = OscReceiver::listen("osc.udp://:0");
  ASSERT_TRUE(receiver.ok()) << receiver.error().message;
  const std::string command = "/usr/bin/python3 " + test::quoted(test::source_dir() / "tools/osc_sender_example.py") +
                              " " + std::to_string((*receiver)->port()) + " --frames 40 --rate 200 2>&1";
  FILE* sender = ::popen(command.c_str(), "r");
  ASSERT_NE(sender, nullptr);
  TakeRecorder recorder;
  for (int k = 0; k < 200 && recorder.frames() < 40; ++k)
    for (const auto& frame : (*receiver)->poll(20)) recorder.add(frame);
  std::string output;
  char line[256];
  while (std::fgets(line, sizeof line, sender)) output += line;
  ASSERT_EQ(::pclose(sender), 0) << output << "(tools/setup.sh installs python3-liblo)";
  const MarkerTake take = recorder.take();
  ASSERT_EQ(take.frames.size(), 40u);
  EXPECT_EQ(take.names, (std::vector<std::string>{"chin", "nose_tip", "brow_L"}));
  EXPECT_EQ(take.rate, 200.0);
  EXPECT_EQ(take.units, "cm");
  for (size_t f = 0; f < take.frames.size(); ++f) {
    const double angle = 0.1 * static_cast<double>(f);
    auto single = [](double v) { return static_cast<double>(static_cast<float>(v)); };
    EXPECT_EQ(take.frames[f][0].x, single(std::cos(angle))) << f;
    EXPECT_EQ(take.frames[f][0].y, single(-8.0 + std::sin(angle))) << f;
    EXPECT_EQ(take.frames[f][0].z, 10.0) << f;
    EXPECT_EQ(take.frames[f][2].y, single(4.0 + 0.25 * std::cos(angle))) << f;
  }
}

// The two commands as a user runs them: record listening (its first line says on which port), the default
// take streamed into it at 120 Hz, the recording equal to the take frame for frame.
TEST(LiveStream, StreamIntoRecordAt120Hz) {
  const auto dir = test::temporary_dir();
  const auto out = dir / "recorded.trc";
  const std::string command = std::string(FACEWARP_BINARY) + " record --listen osc.udp://:0 --out " +
                              test::quoted(out) + " --frames 144 --idle 20 2>&1";
  FILE* record = ::popen(command.c_str(), "r");
  ASSERT_NE(record, nullptr);
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof line, record), nullptr);
  int port = 0;
  ASSERT_EQ(std::sscanf(line, "listening on osc.udp://:%d", &port), 1) << line;
  const auto sent = test::run("stream " + test::quoted(test::source_dir() / "scenes/default_take.trc") +
                              " --to osc.udp://127.0.0.1:" + std::to_string(port) + " --rate 120");
  EXPECT_EQ(sent.exit_code, 0) << sent.output;
  EXPECT_NE(sent.output.find("sent 144 frames of 82 markers"), std::string::npos) << sent.output;
  std::string output;
  while (std::fgets(line, sizeof line, record)) output += line;
  const int status = ::pclose(record);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
  EXPECT_NE(output.find("144 frames of 82 markers from frame 1 at 120 Hz in cm; 0 frames never arrived"),
            std::string::npos)
      << output;
  auto recorded = load_take_file(out);
  ASSERT_TRUE(recorded.ok()) << recorded.error().message;
  const MarkerTake take = default_take();
  ASSERT_EQ(recorded->frames.size(), take.frames.size());
  for (size_t f = 0; f < take.frames.size(); ++f) EXPECT_TRUE(same_frame(*recorded, f, take, f)) << f;
  // A stream in units a take cannot hold: refused at its first frame, naming them, no file.
  const std::string strange = std::string(FACEWARP_BINARY) + " record --listen osc.udp://:0 --out " +
                              test::quoted(dir / "strange.trc") + " --idle 10 2>&1";
  FILE* strange_record = ::popen(strange.c_str(), "r");
  ASSERT_NE(strange_record, nullptr);
  ASSERT_NE(std::fgets(line, sizeof line, strange_record), nullptr);
  ASSERT_EQ(std::sscanf(line, "listening on osc.udp://:%d", &port), 1) << line;
  auto strange_sender = OscSender::open(to_port(port));
  ASSERT_TRUE(strange_sender.ok());
  LiveFrame in_feet = live_frame(take, 0, 1);
  in_feet.units = "ft";
  ASSERT_TRUE((*strange_sender)->send(in_feet).ok());
  std::string refused_output;
  while (std::fgets(line, sizeof line, strange_record)) refused_output += line;
  const int refused_status = ::pclose(strange_record);
  EXPECT_TRUE(WIFEXITED(refused_status) && WEXITSTATUS(refused_status) != 0) << refused_output;
  EXPECT_NE(refused_output.find("frame 1: the stream's units"), std::string::npos) << refused_output;
  EXPECT_NE(refused_output.find("ft"), std::string::npos) << refused_output;
  EXPECT_FALSE(std::filesystem::exists(dir / "strange.trc"));
  // Nothing to listen with: a clear error and a non-zero exit, no file.
  const auto refused =
      test::run("record --listen osc.udp://:" + std::to_string(port) + "x --out " + test::quoted(dir / "never.trc"));
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("the port must be a number"), std::string::npos) << refused.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "never.trc"));
}

// The studio's session listening: each frame streamed drives the scene's markers as the same frame of the
// take played from its file does (the neutral the first frame sent, as the scene's is its first frame),
// through the scene's name table, stabilisation and retargeting. `frames`: those of the take to send.
void expect_live_equals_file(const std::filesystem::path& scene_file, const std::vector<size_t>& frames,
                             double tolerance) {
  auto session = StudioSession::open(scene_file);
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  ASSERT_TRUE(s.load_animation().ok());
  const SceneAnimation from_file = *s.animation();
  auto read = load_take(s.scene().resolve(s.scene().animation), s.scene().animation_format);
  ASSERT_TRUE(read.ok());
  const MarkerTake& as_read = *read;
  auto listening = s.listen("osc.udp://:0");
  ASSERT_TRUE(listening.ok()) << listening.error().message;
  auto sender = OscSender::open(to_port(s.live_status()->port));
  ASSERT_TRUE(sender.ok());
  for (size_t f : frames) {
    ASSERT_TRUE((*sender)->send(live_frame(as_read, f, 5)).ok());
    bool shown = false;
    for (int k = 0; k < 200 && !shown; ++k) {
      auto updated = s.update_live();
      ASSERT_TRUE(updated.ok()) << updated.error().message;
      shown = *updated;
      if (!shown) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_TRUE(shown) << "frame " << f << ": " << s.live_status()->problem;
    const auto markers = s.frame_markers();
    ASSERT_EQ(markers.size(), from_file.take.frames[f].size());
    double worst = 0.0;
    for (size_t m = 0; m < markers.size(); ++m)
      worst = std::max(worst, glm::distance(markers[m], from_file.take.frames[f][m]));
    EXPECT_LT(worst, tolerance) << "frame " << f;
    EXPECT_EQ(s.live_status()->shown, as_read.first_frame + static_cast<int>(f));
  }
  const auto status = *s.live_status();
  EXPECT_EQ(status.neutral, as_read.first_frame + static_cast<int>(frames.front()));
  EXPECT_EQ(status.frames, static_cast<long>(frames.size()));
  EXPECT_TRUE(status.problem.empty()) << status.problem;
  s.stop_listening();
  EXPECT_FALSE(s.live_status());
  EXPECT_EQ(s.frame_markers(), from_file.take.frames[static_cast<size_t>(s.frame())]);
}

TEST(LiveStream, TheStudioSessionPlaysAStreamAsItsTake) {
  expect_live_equals_file(test::source_dir() / "scenes/default.json", {0, 10, 70, 143}, 1e-5);
}

// A real capture, stabilised and retargeted (41 performer markers onto the ICT head's 100).
TEST(LiveStream, AStabilisedRetargetedStreamPlaysAsItsTake) {
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  expect_live_equals_file(test::source_dir() / "scenes/ict_jawmocap.json", {0, 200, 441, 900}, 1e-4);
}

// The neutral is the stream's first frame even when the studio took a later one first, and Take neutral
// makes the next frame taken the neutral.
TEST(LiveStream, TheNeutralIsTheFirstFrameOrTheOneTakenAfterTakeNeutral) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  auto read = load_take_file(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(read.ok());
  ASSERT_TRUE(s.listen("osc.udp://:0").ok());
  auto sender = OscSender::open(to_port(s.live_status()->port));
  ASSERT_TRUE(sender.ok());
  long sent = 0;
  auto send_and_show = [&](std::vector<size_t> frames) {
    for (size_t f : frames) ASSERT_TRUE((*sender)->send(live_frame(*read, f, 9)).ok());
    sent += static_cast<long>(frames.size());
    // All received before the session looks: it shows the newest.
    for (int k = 0; k < 500 && s.live_status()->frames < sent; ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    auto updated = s.update_live();
    ASSERT_TRUE(updated.ok() && *updated);
  };
  send_and_show({3, 4, 5});
  EXPECT_EQ(s.live_status()->shown, 6);
  EXPECT_TRUE(s.live_status()->warnings.empty());
  EXPECT_EQ(s.live_status()->neutral, 4);
  EXPECT_GE(s.live_status()->skipped, 2);
  s.take_live_neutral();
  send_and_show({20});
  EXPECT_EQ(s.live_status()->neutral, 21);
  EXPECT_EQ(s.live_status()->shown, 21);
  // A sender whose units are wrong (the cm values sent as metres): the fit is questioned.
  LiveFrame in_metres = live_frame(*read, 30, 9);
  in_metres.units = "m";
  ASSERT_TRUE((*sender)->send(in_metres).ok());
  for (int k = 0; k < 500 && s.live_status()->frames < sent + 1; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(s.update_live().ok());
  ASSERT_EQ(s.live_status()->warnings.size(), 1u);
  EXPECT_NE(s.live_status()->warnings[0].find("units"), std::string::npos) << s.live_status()->warnings[0];
  // Nothing new: nothing changes.
  auto again = s.update_live();
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(*again);
}

// Recording in the studio keeps every frame that arrives, drawn or not (none is taken here), and
// stopping to listen writes a recording still running.
TEST(LiveStream, TheStudioRecordsEveryFrameThatArrives) {
  const auto dir = test::temporary_dir();
  const auto scene_file = test::copy_default_scene(dir);
  auto session = StudioSession::open(scene_file);
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  const MarkerTake take = default_take();
  EXPECT_FALSE(s.start_live_recording("live.trc").ok());  // not listening
  ASSERT_TRUE(s.listen("osc.udp://:0").ok());
  auto refused = s.start_live_recording("live.fbx");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("the take must be .trc, .c3d or .csv"), std::string::npos);
  ASSERT_TRUE(s.start_live_recording("live.c3d").ok());
  auto sender = OscSender::open(to_port(s.live_status()->port));
  ASSERT_TRUE(sender.ok());
  for (size_t f = 0; f < 40; ++f) {
    ASSERT_TRUE((*sender)->send(live_frame(take, f, 3)).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (int k = 0; k < 100 && s.live_status()->recorded < 40; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(s.live_status()->recording, (dir / "live.c3d").string());
  const std::string said = s.stop_listening();
  EXPECT_NE(said.find("wrote " + (dir / "live.c3d").string() + ": 40 frames of 82 markers from frame 1"),
            std::string::npos)
      << said;
  auto recorded = load_take_file(dir / "live.c3d");
  ASSERT_TRUE(recorded.ok()) << recorded.error().message;
  ASSERT_EQ(recorded->frames.size(), 40u);
  for (size_t f = 0; f < 40; ++f) EXPECT_TRUE(same_frame(*recorded, f, take, f)) << f;
}

}  // namespace
}  // namespace facewarp
