// ParallelFor, the library's one thread pool: every index runs exactly once, on a slot below
// `threads`, one job at a time per slot; the first exception stops new jobs and is rethrown.
// Also run under ThreadSanitizer by `make sanitize`.
#include "fleetrhc/common/parallel_for.h"

#include <atomic>
#include <stdexcept>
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
  std::atomic<int> started{0};
  EXPECT_THROW(ParallelFor(100000, 2,
                           [&](int index, int) {
                             ++started;
                             if (index == 10) throw std::runtime_error("job 10");
                           }),
               std::runtime_error);
  EXPECT_LT(started.load(), 100000);  // the rest never started
}

}  // namespace
}  // namespace fleetrhc
