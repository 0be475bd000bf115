// core::ForkJoinPool: every worker index runs exactly once per run, late-started workers do
// not miss their first task, runs after the workers fell asleep wake them, nested runs are
// inline, and an exception in any worker reaches the caller after all have finished.
#include "core/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

using stmc::core::ForkJoinPool;

TEST(ForkJoinPool, EveryWorkerRunsOncePerRun) {
  ForkJoinPool pool;
  for (int round = 0; round < 2000; ++round) {
    const int n = 1 + round % 5;  // more and fewer workers than the pool has started
    std::vector<std::atomic<int>> hits(8);
    pool.run(n, [&](int w) { hits[static_cast<size_t>(w)].fetch_add(1); });
    for (int w = 0; w < 8; ++w)
      ASSERT_EQ(hits[static_cast<size_t>(w)].load(), w < n ? 1 : 0) << round;
  }
  EXPECT_EQ(pool.workers(), 4);
}

TEST(ForkJoinPool, WakesSleepingWorkers) {
  ForkJoinPool pool;
  for (int round = 0; round < 5; ++round) {
    std::atomic<int> sum{0};
    pool.run(3, [&](int w) { sum += w + 1; });
    EXPECT_EQ(sum.load(), 6);
    // Longer than the spin: the workers are asleep on the condition variable now.
    std::this_thread::sleep_for(std::chrono::microseconds(20 * ForkJoinPool::kSpinMicroseconds));
  }
}

TEST(ForkJoinPool, NestedRunsAreInline) {
  ForkJoinPool pool;
  std::atomic<int> inner{0};
  pool.run(2, [&](int) {
    const auto me = std::this_thread::get_id();
    pool.run(3, [&](int) {
      EXPECT_EQ(std::this_thread::get_id(), me);
      ++inner;
    });
  });
  EXPECT_EQ(inner.load(), 6);
}

TEST(ForkJoinPool, AWorkersExceptionReachesTheCaller) {
  ForkJoinPool pool;
  std::atomic<int> finished{0};
  EXPECT_THROW(pool.run(3,
                        [&](int w) {
                          if (w == 2) throw std::runtime_error("worker 2 failed");
                          std::this_thread::sleep_for(std::chrono::milliseconds(5));
                          ++finished;
                        }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 2);  // the others ran to the end first
  std::atomic<int> again{0};
  pool.run(3, [&](int) { ++again; });  // still usable
  EXPECT_EQ(again.load(), 3);
}
