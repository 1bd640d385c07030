// The thread pool: every index of every loop visited exactly once, loops run back to back (while the
// workers wait awake) and after a pause (once they sleep), small loops on the caller alone, and a pool
// destroyed while its workers wait.
#include "geometry/parallel.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace facewarp {
namespace {

void expect_each_index_once(ParallelFor& pool, size_t count, int run) {
  std::vector<std::atomic<int>> visits(count);
  pool.run(count, [&](size_t begin, size_t end) {
    ASSERT_LE(begin, end);
    ASSERT_LE(end, count);
    for (size_t i = begin; i < end; ++i) visits[i].fetch_add(1);
  });
  for (size_t i = 0; i < count; ++i) ASSERT_EQ(visits[i].load(), 1) << "run " << run << ", index " << i << " of " << count;
}

TEST(ParallelFor, EveryIndexOnceInLoopsBackToBackAndAfterPauses) {
  for (int threads : {1, 2, 3, 5}) {
    ParallelFor pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int run = 0; run < 300; ++run) {
      expect_each_index_once(pool, static_cast<size_t>(run * 37 % 1000), run);
      if (run % 50 == 49) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the workers asleep
    }
  }
}

TEST(ParallelFor, SmallLoopsRunOnTheCaller) {
  ParallelFor pool(4);
  const auto caller = std::this_thread::get_id();
  bool elsewhere = false;
  pool.run(7, [&](size_t, size_t) { elsewhere |= std::this_thread::get_id() != caller; });
  EXPECT_FALSE(elsewhere);
  int calls = 0;
  pool.run(0, [&](size_t, size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, DestroyedWhileItsWorkersWaitAwakeOrAsleep) {
  for (int pause_us : {0, 5000}) {
    auto pool = std::make_unique<ParallelFor>(3);
    expect_each_index_once(*pool, 500, 0);
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
    pool.reset();  // joins; a hang here fails the test by its time-out
  }
}

}  // namespace
}  // namespace facewarp
