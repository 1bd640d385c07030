// Live marker streams over Open Sound Control (UDP, liblo): one OSC bundle per frame, sent by `facewarp
// stream` (or any capture software that speaks it) and read by `facewarp record`. The address space
// (docs/MOCAP.md, "Live streams"):
//
//   /facewarp/frame   i frame number, d time (s), d rate (Hz), s units (mm, cm, m, in), i session, i markers
//   /facewarp/marker  s name, f x, f y, f z        (one per marker measured in this frame)
//
// A bundle holds one /facewarp/frame and as many /facewarp/marker messages as it says; a marker not
// measured in a frame is left out. `session` is the sender's own number, new each time it starts: a
// receiver takes a new session's frames from its first one again, so a sender that stops and restarts is
// picked up. Within a session a frame older than or equal to the newest one taken is dropped.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/trc.h"

namespace facewarp {

struct LiveFrame {
  int number = 0;
  double time = 0.0;
  double rate = 0.0;
  std::string units;
  int32_t session = 0;
  std::vector<std::pair<std::string, glm::vec3>> markers;  // those measured, single precision as sent
};

// Frame f of a take as a live frame (its missing samples left out).
LiveFrame live_frame(const MarkerTake& take, size_t f, int32_t session);

// "osc.udp://HOST:PORT" (sending) or "osc.udp://:PORT" (listening; port 0: any free one); fails naming
// the URL otherwise.
Expected<bool> check_osc_url(const std::string& url, bool listening);

class OscSender {
 public:
  static Expected<std::unique_ptr<OscSender>> open(const std::string& url);
  ~OscSender();
  OscSender(const OscSender&) = delete;
  OscSender& operator=(const OscSender&) = delete;
  Expected<bool> send(const LiveFrame& frame);

 private:
  OscSender() = default;
  void* address_ = nullptr;  // lo_address
  std::string url_;
};

struct LiveStats {
  long frames = 0;        // complete frames taken
  long malformed = 0;     // packets that are not a whole frame bundle of this address space
  long out_of_order = 0;  // frames older than or equal to the newest taken (late, duplicated), dropped
  long restarts = 0;      // new sessions after the first
  std::vector<std::string> unknown_addresses;  // each listed once
};

class TakeRecorder;

class OscReceiver {
 public:
  static Expected<std::unique_ptr<OscReceiver>> listen(const std::string& url);
  ~OscReceiver();
  OscReceiver(const OscReceiver&) = delete;
  OscReceiver& operator=(const OscReceiver&) = delete;
  int port() const;
  // Waits up to timeout_ms for packets and returns the complete frames that arrived, in arrival order,
  // each newer than the last taken of its session (at most `limit` per call: a flood stays bounded).
  std::vector<LiveFrame> poll(int timeout_ms, size_t limit = 4096);
  const LiveStats& stats() const { return stats_; }

 private:
  struct Handlers;
  OscReceiver() = default;
  void mark_bad();          // the message makes its bundle no frame (or, outside a bundle, is no frame itself)
  void* server_ = nullptr;  // lo_server
  LiveStats stats_;
  // The bundle being read, and the frames taken by this poll.
  bool in_bundle_ = false, bundle_bad_ = false, has_header_ = false;
  int expected_markers_ = 0;
  LiveFrame current_;
  std::vector<LiveFrame> taken_;
  bool any_session_ = false;
  int32_t session_ = 0;
  int newest_ = 0;
};

// A stream received on a thread of its own, so that nothing that draws ever waits on the network: the
// newest complete frame is kept with when it arrived (a newer one replaces one not yet taken, which
// counts as skipped), and the receiver's figures.
class LiveInput {
 public:
  using Clock = std::chrono::steady_clock;
  static Expected<std::unique_ptr<LiveInput>> listen(const std::string& url);
  ~LiveInput();  // stops and joins the thread
  LiveInput(const LiveInput&) = delete;
  LiveInput& operator=(const LiveInput&) = delete;

  struct Arrival {
    LiveFrame frame;
    Clock::time_point at;
  };
  // The newest frame since the last call; nullopt when none has come since.
  std::optional<Arrival> take_newest();
  // The first frame of the stream (of its first session), taken or not; nullopt before one came.
  std::optional<LiveFrame> first_frame() const;
  // Every frame that arrives from now on is kept (TakeRecorder), whether or not it is taken; stopping
  // returns them as a take (nullopt when not recording).
  void start_recording();
  std::optional<MarkerTake> stop_recording();
  bool recording() const;
  size_t recorded_frames() const;
  struct Figures {
    int port = 0;
    double rate = 0.0;  // frames received per second, over the last second
    long skipped = 0;   // replaced by a newer frame before they were taken
    LiveStats stats;
  };
  Figures figures() const;
  const std::string& url() const { return url_; }

 private:
  LiveInput() = default;
  void run();
  std::string url_;
  std::unique_ptr<OscReceiver> receiver_;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::optional<Arrival> newest_;
  std::optional<LiveFrame> first_;
  std::unique_ptr<TakeRecorder> recorder_;
  long skipped_ = 0;
  std::deque<Clock::time_point> recent_;  // arrivals within the last second
  LiveStats stats_;
  std::thread thread_;  // last: started once the rest is in place
};

// Frames as they arrive, as a take: the markers in the order they first appear, the frames from the first
// number received to the last (numbers never received, and markers absent from a frame, are gaps); the
// units and rate of the first frame. A new session continues the take after the frames it has. A frame
// numbered more than max_jump past the take's end is left out (a broken number, not a gap to fill); of a
// frame received twice, and of a marker twice in a frame, the first is kept.
class TakeRecorder {
 public:
  static constexpr int max_jump = 100000;
  void add(const LiveFrame& frame);
  size_t frames() const { return frames_.size(); }
  MarkerTake take() const;

 private:
  std::vector<std::string> names_;
  std::vector<std::vector<std::pair<int, glm::vec3>>> frames_;  // per frame index: (marker, position)
  std::vector<bool> received_;
  double rate_ = 0.0;
  std::string units_;
  bool started_ = false;
  int32_t session_ = 0;
  int take_first_ = 1;  // the first frame number received
  int first_ = 0;       // the first frame number of the current session
  size_t base_ = 0;     // the take's frame index of first_
};

}  // namespace facewarp
