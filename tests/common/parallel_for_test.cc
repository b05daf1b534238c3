// ParallelFor, the library's one thread pool: every index runs exactly once, on a slot below
// `threads`, one job at a time per slot; the first exception stops new jobs and is rethrown.
// Also run under ThreadSanitizer by `make sanitize`.
#include "fleetrhc/common/parallel_for.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace fleetrhc {
namespace {

TEST(ParallelForTest, EveryIndexRunsOnceOnASlotOfItsOwn) {
  for (int threads : {1, 2, 4, 16}) {
    constexpr int kCount = 1000;
    std::vector<std::atomic<int>> runs(kCount);
    std::vector<std::atomic<int>> busy(threads);  // jobs running on each slot right now
    std::atomic<bool> shared_slot{false}, bad_slot{false};
    ParallelFor(kCount, threads, [&](int index, int thread) {
      if (thread < 0 || thread >= threads) {
        bad_slot = true;
        return;
      }
      if (busy[thread]++ != 0) shared_slot = true;
      ++runs[index];
      --busy[thread];
    });
    EXPECT_FALSE(bad_slot) << threads;
    EXPECT_FALSE(shared_slot) << threads;
    for (int i = 0; i < kCount; ++i) ASSERT_EQ(runs[i].load(), 1) << "index " << i << ", " << threads;
  }
}

TEST(ParallelForTest, OneThreadRunsInOrderOnTheCallingThread) {
  std::vector<int> order;
  ParallelFor(5, 1, [&](int index, int thread) {
    EXPECT_EQ(thread, 0);
    order.push_back(index);
  });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
  ParallelFor(0, 4, [&](int, int) { ADD_FAILURE() << "no job for count 0"; });
}

TEST(ParallelForTest, TheFirstExceptionStopsNewJobsAndIsRethrown) {
  // One thread: exactly the jobs up to the failing one ran.
  int ran = 0;
  EXPECT_THROW(ParallelFor(100, 1,
                           [&](int index, int) {
                             ++ran;
                             if (index == 10) throw std::runtime_error("job 10");
                           }),
               std::runtime_error);
  EXPECT_EQ(ran, 11);
  // Two threads: job 0 fails at once while every other job takes 1 ms, so all 10000 (10 s of
  // work) could only run if the failure did not stop them.
  std::atomic<int> started{0};
  EXPECT_THROW(ParallelFor(10000, 2,
                           [&](int index, int) {
                             ++started;
                             if (index == 0) throw std::runtime_error("job 0");
                             std::this_thread::sleep_for(std::chrono::milliseconds(1));
                           }),
               std::runtime_error);
  EXPECT_LT(started.load(), 10000);
}

}  // namespace
}  // namespace fleetrhc
