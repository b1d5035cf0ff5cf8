// The fork-join pool (thread_pool.h): every index of every loop is visited exactly once, with more
// threads than cores and with workers that fell asleep between loops, and on a subset of its threads. Also
// built with ThreadSanitizer.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "thread_pool.h"

namespace {

// Three threads on this two-core machine also covers the pool without spinning (more threads than cores).
TEST(ThreadPool, EveryIndexExactlyOnceOverManyCalls) {
  for (int threads : {2, 3}) {
    arap::ThreadPool pool(threads);
    std::vector<int> visits(5000, 0);
    for (int round = 1; round <= 3000; ++round) {
      const std::size_t n = 2048 + static_cast<std::size_t>(round % 7) * 409;
      pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) ++visits[i];  // chunks are disjoint: no race
      });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << "round " << round << " index " << i;
      std::fill(visits.begin(), visits.end(), 0);
      if (round % 1000 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // let the workers sleep
    }
  }
}

// set_active: only that many threads take part (the caller among them), the rest sleep, and every index
// is still visited once; the count is clamped to [1, threads()].
TEST(ThreadPool, ASubsetOfItsThreadsRunsTheLoops) {
  arap::ThreadPool pool(3);
  std::vector<int> visits(20000, 0);
  const auto ids_of_loops = [&](int loops) {
    std::mutex mutex;
    std::set<std::thread::id> ids;
    for (int round = 0; round < loops; ++round) {
      pool.parallel_for(visits.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) ++visits[i];
        std::this_thread::sleep_for(std::chrono::microseconds(50));  // long enough for every thread to get chunks
        std::lock_guard lock(mutex);
        ids.insert(std::this_thread::get_id());
      });
      for (int& v : visits) {
        EXPECT_EQ(v, 1);
        v = 0;
      }
    }
    return ids;
  };
  pool.set_active(1);
  EXPECT_EQ(pool.active(), 1);
  const std::set<std::thread::id> alone = ids_of_loops(20);
  EXPECT_EQ(alone, std::set<std::thread::id>{std::this_thread::get_id()});
  pool.set_active(2);
  EXPECT_EQ(ids_of_loops(20).size(), 2u);
  pool.set_active(7);
  EXPECT_EQ(pool.active(), 3);
  EXPECT_EQ(ids_of_loops(20).size(), 3u);
  pool.set_active(0);
  EXPECT_EQ(pool.active(), 1);
}

}  // namespace
