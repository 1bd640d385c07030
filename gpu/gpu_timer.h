// GPU time of a stretch of commands, measured with timer queries and read frames later, so that
// timing never makes the CPU wait for the GPU (as glFinish would). Needs a current context.
#pragma once

#include <array>

namespace facewarp {

class GpuTimer {
 public:
  GpuTimer();
  ~GpuTimer();
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;

  void begin();  // starts timing the commands that follow
  void end();
  // The GPU time of the most recent stretch whose result has arrived (0 before any has).
  double last_ms() const { return last_ms_; }

 private:
  static constexpr int ring = 4;  // stretches in flight
  std::array<unsigned, ring> queries_{};
  std::array<bool, ring> pending_{};
  int current_ = 0;
  double last_ms_ = 0.0;
};

}  // namespace facewarp
