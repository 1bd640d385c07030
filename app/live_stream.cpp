// Live streams: frames to and from OSC bundles through liblo, and frames gathered into a take.
#include "app/live_stream.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <lo/lo.h>

namespace facewarp {

namespace {

constexpr const char* frame_address = "/facewarp/frame";
constexpr const char* marker_address = "/facewarp/marker";

}  // namespace

LiveFrame live_frame(const MarkerTake& take, size_t f, int32_t session) {
  LiveFrame frame;
  frame.number = take.first_frame + static_cast<int>(f);
  frame.rate = take.rate;
  frame.time = take.rate > 0.0 ? static_cast<double>(f) / take.rate : 0.0;
  frame.units = take.units;
  frame.session = session;
  for (size_t m = 0; m < take.names.size(); ++m)
    if (is_measured(take.frames[f][m])) frame.markers.push_back({take.names[m], glm::vec3(take.frames[f][m])});
  return frame;
}

Expected<bool> check_osc_url(const std::string& url, bool listening) {
  const std::string scheme = "osc.udp://";
  const std::string example = listening ? "osc.udp://:PORT" : "osc.udp://HOST:PORT";
  if (!url.starts_with(scheme)) return Error{fmt::format("'{}' is not an OSC address (expected {})", url, example)};
  const std::string rest = url.substr(scheme.size());
  const size_t colon = rest.rfind(':');
  const std::string host = colon == std::string::npos ? rest : rest.substr(0, colon);
  std::string port = colon == std::string::npos ? "" : rest.substr(colon + 1);
  if (!port.empty() && port.back() == '/') port.pop_back();
  const bool numeric =
      !port.empty() && std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!numeric || std::stol(port.substr(0, 6)) > 65535)
    return Error{fmt::format("'{}': the port must be a number up to 65535 (expected {})", url, example)};
  if (!listening && host.empty()) return Error{fmt::format("'{}' names no host (expected {})", url, example)};
  return true;
}

Expected<std::unique_ptr<OscSender>> OscSender::open(const std::string& url) {
  if (auto checked = check_osc_url(url, false); !checked) return checked.error();
  std::unique_ptr<OscSender> sender(new OscSender());
  sender->address_ = lo_address_new_from_url(url.c_str());
  if (!sender->address_) return Error{fmt::format("{}: cannot make an OSC address of it", url)};
  sender->url_ = url;
  return sender;
}

OscSender::~OscSender() {
  if (address_) lo_address_free(static_cast<lo_address>(address_));
}

Expected<bool> OscSender::send(const LiveFrame& frame) {
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message header = lo_message_new();
  lo_message_add_int32(header, frame.number);
  lo_message_add_double(header, frame.time);
  lo_message_add_double(header, frame.rate);
  lo_message_add_string(header, frame.units.c_str());
  lo_message_add_int32(header, frame.session);
  lo_message_add_int32(header, static_cast<int32_t>(frame.markers.size()));
  lo_bundle_add_message(bundle, frame_address, header);
  for (const auto& [name, p] : frame.markers) {
    lo_message marker = lo_message_new();
    lo_message_add_string(marker, name.c_str());
    lo_message_add_float(marker, p.x);
    lo_message_add_float(marker, p.y);
    lo_message_add_float(marker, p.z);
    lo_bundle_add_message(bundle, marker_address, marker);
  }
  const int sent = lo_send_bundle(static_cast<lo_address>(address_), bundle);
  lo_bundle_free_recursive(bundle);
  if (sent < 0)
    return Error{fmt::format("{}: frame {} not sent: {}", url_, frame.number,
                             lo_address_errstr(static_cast<lo_address>(address_)))};
  return true;
}

// liblo's callbacks, with the receiver as their user data.
struct OscReceiver::Handlers {
  static int bundle_start(lo_timetag, void* data) {
    auto* r = static_cast<OscReceiver*>(data);
    r->in_bundle_ = true;
    r->bundle_bad_ = false;
    r->has_header_ = false;
    r->current_ = {};
    return 0;
  }
  static int bundle_end(void* data) {
    auto* r = static_cast<OscReceiver*>(data);
    r->in_bundle_ = false;
    if (r->bundle_bad_ || !r->has_header_ || static_cast<int>(r->current_.markers.size()) != r->expected_markers_) {
      ++r->stats_.malformed;
      return 0;
    }
    LiveFrame& frame = r->current_;
    if (!r->any_session_ || frame.session != r->session_) {
      if (r->any_session_) ++r->stats_.restarts;
      r->any_session_ = true;
      r->session_ = frame.session;
    } else if (frame.number <= r->newest_) {
      ++r->stats_.out_of_order;
      return 0;
    }
    r->newest_ = frame.number;
    ++r->stats_.frames;
    r->taken_.push_back(std::move(frame));
    return 0;
  }
  static int frame(const char*, const char* types, lo_arg** argv, int, lo_message, void* data) {
    auto* r = static_cast<OscReceiver*>(data);
    if (!r->in_bundle_ || r->has_header_ || std::string_view(types) != "iddsii" || argv[5]->i < 0) {
      r->mark_bad();
      return 0;
    }
    r->current_.number = argv[0]->i;
    r->current_.time = argv[1]->d;
    r->current_.rate = argv[2]->d;
    r->current_.units = &argv[3]->s;
    r->current_.session = argv[4]->i;
    r->expected_markers_ = argv[5]->i;
    r->has_header_ = true;
    return 0;
  }
  static int marker(const char*, const char* types, lo_arg** argv, int, lo_message, void* data) {
    auto* r = static_cast<OscReceiver*>(data);
    if (!r->in_bundle_ || std::string_view(types) != "sfff" ||
        static_cast<int>(r->current_.markers.size()) >= std::max(r->expected_markers_, 0) + 1024) {
      r->mark_bad();
      return 0;
    }
    r->current_.markers.push_back({&argv[0]->s, glm::vec3(argv[1]->f, argv[2]->f, argv[3]->f)});
    return 0;
  }
  static int other(const char* path, const char*, lo_arg**, int, lo_message, void* data) {
    auto* r = static_cast<OscReceiver*>(data);
    auto& unknown = r->stats_.unknown_addresses;
    if (unknown.size() < 64 && std::find(unknown.begin(), unknown.end(), path) == unknown.end())
      unknown.push_back(path);
    r->mark_bad();
    return 0;
  }
};

Expected<std::unique_ptr<OscReceiver>> OscReceiver::listen(const std::string& url) {
  if (auto checked = check_osc_url(url, true); !checked) return checked.error();
  std::unique_ptr<OscReceiver> receiver(new OscReceiver());
  // Malformed packets are counted by the handlers; liblo's own complaints are not printed.
  const auto quiet = [](int, const char*, const char*) {};
  // Port 0: any free port (port() says which).
  const bool any_port = url.ends_with(":0") || url.ends_with(":0/");
  receiver->server_ =
      any_port ? lo_server_new_with_proto(nullptr, LO_UDP, quiet) : lo_server_new_from_url(url.c_str(), quiet);
  if (!receiver->server_)
    return Error{fmt::format("{}: cannot listen there (is the port in use, or not this machine's?)", url)};
  lo_server server = static_cast<lo_server>(receiver->server_);
  lo_server_add_bundle_handlers(server, Handlers::bundle_start, Handlers::bundle_end, receiver.get());
  lo_server_add_method(server, frame_address, nullptr, Handlers::frame, receiver.get());
  lo_server_add_method(server, marker_address, nullptr, Handlers::marker, receiver.get());
  lo_server_add_method(server, nullptr, nullptr, Handlers::other, receiver.get());
  return receiver;
}

OscReceiver::~OscReceiver() {
  if (server_) lo_server_free(static_cast<lo_server>(server_));
}

int OscReceiver::port() const {
  return lo_server_get_port(static_cast<lo_server>(server_));
}

void OscReceiver::mark_bad() {
  if (in_bundle_)
    bundle_bad_ = true;
  else
    ++stats_.malformed;  // a message outside a bundle is no frame
}

std::vector<LiveFrame> OscReceiver::poll(int timeout_ms, size_t limit) {
  taken_.clear();
  lo_server server = static_cast<lo_server>(server_);
  int wait = std::max(timeout_ms, 0);
  while (taken_.size() < limit && lo_server_recv_noblock(server, wait) > 0) wait = 0;
  return std::move(taken_);
}

Expected<std::unique_ptr<LiveInput>> LiveInput::listen(const std::string& url) {
  auto receiver = OscReceiver::listen(url);
  if (!receiver) return receiver.error();
  std::unique_ptr<LiveInput> input(new LiveInput());
  input->url_ = url;
  input->port_ = (*receiver)->port();
  input->receiver_ = std::move(*receiver);
  input->thread_ = std::thread([raw = input.get()] { raw->run(); });
  return input;
}

LiveInput::~LiveInput() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void LiveInput::run() {
  while (!stop_) {
    std::vector<LiveFrame> frames = receiver_->poll(20);
    const Clock::time_point now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    for (LiveFrame& frame : frames) {
      if (!first_) first_ = frame;
      if (recorder_) recorder_->add(frame);
      if (newest_) ++skipped_;
      newest_ = Arrival{std::move(frame), now};
      recent_.push_back(now);
    }
    while (!recent_.empty() && now - recent_.front() > std::chrono::seconds(1)) recent_.pop_front();
    stats_ = receiver_->stats();
  }
}

std::optional<LiveInput::Arrival> LiveInput::take_newest() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<Arrival> taken = std::move(newest_);
  newest_.reset();
  return taken;
}

void LiveInput::start_recording() {
  std::lock_guard<std::mutex> lock(mutex_);
  recorder_ = std::make_unique<TakeRecorder>();
}

std::optional<MarkerTake> LiveInput::stop_recording() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!recorder_) return std::nullopt;
  MarkerTake take = recorder_->take();
  recorder_.reset();
  return take;
}

bool LiveInput::recording() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return recorder_ != nullptr;
}

size_t LiveInput::recorded_frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return recorder_ ? recorder_->frames() : 0;
}

std::optional<LiveFrame> LiveInput::first_frame() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_;
}

LiveInput::Figures LiveInput::figures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Figures figures;
  figures.port = port_;
  figures.rate = static_cast<double>(recent_.size());
  figures.skipped = skipped_;
  figures.stats = stats_;
  return figures;
}

void TakeRecorder::add(const LiveFrame& frame) {
  if (!started_ || frame.session != session_) {
    if (!started_) {
      rate_ = frame.rate;
      units_ = frame.units;
      take_first_ = frame.number;
    }
    base_ = frames_.size();
    first_ = frame.number;
    session_ = frame.session;
    started_ = true;
  }
  const long offset = static_cast<long>(frame.number) - first_;
  if (offset < 0) return;
  const size_t index = base_ + static_cast<size_t>(offset);
  if (index > frames_.size() + max_jump) return;
  if (index >= frames_.size()) {
    frames_.resize(index + 1);
    received_.resize(index + 1, false);
  }
  if (received_[index]) return;  // a duplicate: the first kept
  received_[index] = true;
  for (const auto& [name, p] : frame.markers) {
    auto found = std::find(names_.begin(), names_.end(), name);
    const int m = static_cast<int>(found - names_.begin());
    if (found == names_.end()) names_.push_back(name);
    frames_[index].push_back({m, p});
  }
}

MarkerTake TakeRecorder::take() const {
  MarkerTake take;
  take.names = names_;
  take.rate = rate_;
  take.units = units_;
  take.first_frame = take_first_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& samples : frames_) {
    std::vector<glm::dvec3> row(names_.size(), glm::dvec3(nan));
    for (const auto& [m, p] : samples)
      if (!is_measured(row[static_cast<size_t>(m)])) row[static_cast<size_t>(m)] = glm::dvec3(p);  // first kept
    take.frames.push_back(std::move(row));
  }
  return take;
}

}  // namespace facewarp
