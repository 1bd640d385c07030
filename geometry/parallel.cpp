#include "geometry/parallel.h"

#include <algorithm>
#include <chrono>

namespace facewarp {

namespace {

// How long a thread waits for the next loop (or the caller for the last worker) before sleeping.
constexpr std::chrono::microseconds spin_time(50);

// True when `ready` became true within spin_time, checking it between short pauses.
template <typename Ready>
bool spin_until(Ready ready) {
  const auto until = std::chrono::steady_clock::now() + spin_time;
  for (int i = 0;; ++i) {
    if (ready()) return true;
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) return false;
    __builtin_ia32_pause();
  }
}

}  // namespace

ParallelFor::ParallelFor(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

ParallelFor::~ParallelFor() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (auto& worker : workers_) worker.join();
}

void ParallelFor::take_chunks() {
  for (;;) {
    size_t begin = next_.fetch_add(chunk_);
    if (begin >= count_) return;
    (*body_)(begin, std::min(count_, begin + chunk_));
  }
}

void ParallelFor::work() {
  long seen = 0;
  for (;;) {
    auto started = [&] { return stopping_.load() || generation_.load() != seen; };
    if (!spin_until(started)) {
      std::unique_lock lock(mutex_);
      start_.wait(lock, started);
    }
    if (stopping_) return;
    seen = generation_;
    take_chunks();
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard lock(mutex_);  // so that the caller either sees 0 or is waiting when notified
      done_.notify_one();
    }
  }
}

void ParallelFor::run(size_t count, const std::function<void(size_t, size_t)>& body) {
  size_t parts = workers_.size() + 1;
  if (workers_.empty() || count < 2 * parts) {
    if (count > 0) body(0, count);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    body_ = &body;
    count_ = count;
    chunk_ = std::max<size_t>(1, count / (16 * parts));
    next_ = 0;
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  start_.notify_all();
  take_chunks();
  auto finished = [&] { return pending_.load() == 0; };
  if (spin_until(finished)) return;
  std::unique_lock lock(mutex_);
  done_.wait(lock, finished);
}

}  // namespace facewarp
