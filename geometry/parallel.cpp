#include "geometry/parallel.h"

#include <algorithm>

namespace facewarp {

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
    std::unique_lock lock(mutex_);
    start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
    if (stopping_) return;
    seen = generation_;
    lock.unlock();
    take_chunks();
    lock.lock();
    if (--pending_ == 0) done_.notify_one();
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
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] { return pending_ == 0; });
}

}  // namespace facewarp
