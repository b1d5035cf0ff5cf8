// The fork-join pool (thread_pool.h): every index of every loop is visited exactly once, with more
// threads than cores and with workers that fell asleep between loops. Also built with ThreadSanitizer.
#include <gtest/gtest.h>

#include <chrono>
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

}  // namespace
