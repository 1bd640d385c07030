// `facewarp stream` and `facewarp record`: a take sent as a live OSC stream at its rate, and a live
// stream written as a take (app/live_stream.h).
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <random>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "app/cli.h"
#include "app/cli_support.h"
#include "app/live_stream.h"
#include "geometry/take_formats.h"

namespace facewarp {

namespace {

using namespace cli;

std::atomic<bool> stop_requested{false};

void request_stop(int) {
  stop_requested = true;
}

// SIGINT, SIGTERM and SIGHUP end the command's loop (a recording is then written as far as it got).
void stop_on_signals() {
  stop_requested = false;
  for (int signal : {SIGTERM, SIGINT, SIGHUP}) std::signal(signal, request_stop);
}

int stream_command(const std::vector<std::string>& words) {
  std::string file, to;
  std::optional<double> rate;
  bool loop = false;
  CommandLine command_line("stream",
                           "Send a take as a live OSC stream at its rate, one bundle per frame (docs/MOCAP.md, "
                           "\"Live streams\"): for tests, demos and rigs whose capture software can export "
                           "but not stream.");
  command_line.positional("TAKE", file, "the take (" + take_format_names(true) + ")");
  command_line.option("--to", to, "where to send it").required().value_name("osc.udp://HOST:PORT");
  command_line.option("--rate", rate, "frames per second; default: the take's").value_name("HZ");
  command_line.flag("--loop", loop, "start again after the last frame, until stopped (frame numbers go on)");
  if (auto exit = command_line.parse(words)) return *exit;
  if (rate && !(*rate > 0.0 && *rate <= 10000.0)) return command_line.usage_error("--rate must be in (0, 10000]");
  auto take = load_take_file(file);
  if (!take) return report_error(take.error());
  if (take->frames.empty()) return report_error(Error{file + ": the take has no frames"});
  const double hz = rate ? *rate : take->rate;
  if (!(hz > 0.0)) return report_error(Error{file + ": the take has no frame rate; give --rate"});
  auto sender = OscSender::open(to);
  if (!sender) return report_error(sender.error());
  const int32_t session = static_cast<int32_t>(std::random_device{}() & 0x7fffffff);
  stop_on_signals();
  const auto period = std::chrono::duration<double>(1.0 / hz);
  const auto start = std::chrono::steady_clock::now();
  Progress progress("streaming frame");
  const size_t count = take->frames.size();
  long sent = 0;
  for (size_t pass = 0; !stop_requested && (pass == 0 || loop); ++pass)
    for (size_t f = 0; f < count && !stop_requested; ++f, ++sent) {
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(static_cast<double>(sent) * period));
      LiveFrame frame = live_frame(*take, f, session);
      frame.number += static_cast<int>(pass * count);
      frame.rate = hz;
      frame.time = static_cast<double>(sent) / hz;
      if (auto ok = (*sender)->send(frame); !ok) return report_error(ok.error());
      if (!loop) progress(static_cast<int>(f + 1), static_cast<int>(count));
    }
  fmt::print("sent {} frames of {} markers to {} at {:.6g} Hz{}\n", sent, take->names.size(), to, hz,
             stop_requested ? " (stopped)" : "");
  return ok;
}

int record_command(const std::vector<std::string>& words) {
  std::string listen, out;
  std::optional<int> frames;
  std::optional<double> seconds, idle;
  CommandLine command_line("record",
                           "Write a live OSC stream (docs/MOCAP.md, \"Live streams\") as a take: frames that never "
                           "arrived, and markers a frame lacks, are gaps. Stops after --frames or --seconds, after "
                           "--idle seconds without a frame, or on Ctrl-C; what arrived is written in every case.");
  command_line.option("--listen", listen, "where to listen").required().value_name("osc.udp://:PORT");
  command_line.option("--out", out, "the take to write (" + take_format_names(true) + ")")
      .required()
      .value_name("FILE");
  command_line.option("--frames", frames, "stop once the take holds N frames").range(1, 100000000).value_name("N");
  command_line.option("--seconds", seconds, "stop S seconds after the first frame").value_name("S");
  command_line.option("--idle", idle, "stop once no frame has come for S seconds (after the first)").value_name("S");
  if (auto exit = command_line.parse(words)) return *exit;
  const TakeFormat* format = take_format_to_write(out);
  if (!format) return command_line.usage_error(fmt::format("{}: the take must be {}", out, take_format_names(true)));
  if ((seconds && !(*seconds > 0.0)) || (idle && !(*idle > 0.0)))
    return command_line.usage_error("--seconds and --idle must be positive");
  auto receiver = OscReceiver::listen(listen);
  if (!receiver) return report_error(receiver.error());
  stop_on_signals();
  fmt::print("listening on osc.udp://:{}\n", (*receiver)->port());
  std::fflush(stdout);
  TakeRecorder recorder;
  using clock = std::chrono::steady_clock;
  clock::time_point first{}, last{};
  bool any = false;
  Progress progress("recording frame");
  while (!stop_requested) {
    for (const LiveFrame& frame : (*receiver)->poll(50)) {
      if (!any) {
        // A take is in mm, cm, m or in: a stream in other units is refused before anything is recorded.
        if (auto scale = unit_scale(frame.units, "mm"); !scale)
          return report_error(
              Error{fmt::format("{}: frame {}: the stream's units: {}", listen, frame.number, scale.error().message)});
        first = clock::now();
      }
      any = true;
      last = clock::now();
      recorder.add(frame);
    }
    if (!any) continue;
    if (frames) {
      progress(static_cast<int>(std::min<size_t>(recorder.frames(), static_cast<size_t>(*frames))), *frames);
      if (recorder.frames() >= static_cast<size_t>(*frames)) break;
    }
    const auto now = clock::now();
    if (seconds && now - first >= std::chrono::duration<double>(*seconds)) break;
    if (idle && now - last >= std::chrono::duration<double>(*idle)) break;
  }
  const LiveStats& stats = (*receiver)->stats();
  if (!any) return report_error(Error{fmt::format("{}: no frame arrived (stopped)", listen)});
  MarkerTake take = recorder.take();
  if (frames && take.frames.size() > static_cast<size_t>(*frames)) take.frames.resize(static_cast<size_t>(*frames));
  size_t gaps = 0, missing_frames = 0;
  for (const auto& row : take.frames) {
    size_t missing = 0;
    for (const auto& p : row) missing += !is_measured(p);
    gaps += missing;
    missing_frames += missing == row.size();
  }
  if (auto saved = format->save(out, take); !saved) return report_error(saved.error());
  fmt::print(
      "wrote {}: {} frames of {} markers from frame {} at {:.6g} Hz in {}; {} frames never arrived, {} samples "
      "missing; {} packets malformed, {} frames out of order or repeated, {} restarts{}\n",
      out, take.frames.size(), take.names.size(), take.first_frame, take.rate, take.units, missing_frames, gaps,
      stats.malformed, stats.out_of_order, stats.restarts,
      stats.unknown_addresses.empty()
          ? std::string()
          : fmt::format("; unknown addresses: {}", fmt::join(stats.unknown_addresses, ", ")));
  return ok;
}

}  // namespace

std::vector<CliCommand> live_commands() {
  return {{"stream",
           "  stream TAKE --to osc.udp://HOST:PORT [--rate HZ] [--loop]\n"
           "      Send a take as a live OSC stream at its rate, one bundle per frame.\n",
           stream_command},
          {"record",
           "  record --listen osc.udp://:PORT --out TAKE.trc|.c3d|.csv [--frames N] [--seconds S] [--idle S]\n"
           "      Write a live OSC stream as a take; frames that never arrived are gaps.\n",
           record_command}};
}

}  // namespace facewarp
