// A small persistent thread pool for data-parallel loops over index ranges: the workers are created
// once, so a per-frame loop neither allocates nor starts threads. Between loops a worker, and the
// caller at a loop's end, waits a few tens of microseconds before it sleeps, so that loops run one after
// another (the passes of one frame, and the frames of a take) do not pay for a sleep and a wake each.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace facewarp {

class ParallelFor {
 public:
  explicit ParallelFor(int threads = 0);  // 0: one per hardware thread
  ~ParallelFor();
  ParallelFor(const ParallelFor&) = delete;
  ParallelFor& operator=(const ParallelFor&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Calls body(begin, end) on contiguous chunks of [0, count), taken in turn by the threads (the
  // caller's included) so that uneven work balances, and returns when all are done. `body` must not
  // throw.
  void run(size_t count, const std::function<void(size_t, size_t)>& body);

 private:
  void work();
  void take_chunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(size_t, size_t)>* body_ = nullptr;
  size_t count_ = 0, chunk_ = 1;
  std::atomic<size_t> next_{0};
  std::atomic<long> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stopping_{false};
};

}  // namespace facewarp
