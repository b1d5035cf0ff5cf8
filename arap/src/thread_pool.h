#pragma once
// A fork-join pool for the solver's loops: parallel_for splits [0, n) into contiguous chunks, 16 per
// thread, which the caller and the workers take in turn from a shared counter until none is left, and
// returns when all are done. On this shared machine one core can run a third slower than the other for
// minutes (armadillo's iteration pinned to each in turn: 2.55-2.65 against 3.53-3.55 ms); with one fixed
// share each, the fast thread then waits for the slow one (416k vertices, two threads: 49-56 -> 48-52 ms
// per iteration, alternating). The solve's subtrees stay one per thread (factor.h). An iteration calls
// it four times within a few milliseconds, so both sides spin briefly before sleeping (a futex wake-up
// costs tens of microseconds, as much as a whole loop on a small mesh); workers sleep between solves.
// Spinning is off when there are more threads than cores.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace arap {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(parts_); }
  // From the next parallel_for on, only `k` of the threads take part (1: the caller alone; at least 1, at
  // most threads()); the others sleep. Results do not depend on it (nor on the thread count). Call it
  // between parallel_fors, from the thread that calls them (the editor's worker while the user drags).
  void set_active(int k) { active_ = std::clamp<std::size_t>(static_cast<std::size_t>(std::max(k, 1)), 1, parts_); }
  int active() const { return static_cast<int>(active_); }
  // fn(begin, end) over chunks of [0, n); below `serial_below` items it runs on the caller alone.
  void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& fn, std::size_t serial_below = 2048);

 private:
  static constexpr std::size_t chunks_per_thread = 16;
  void work(std::size_t index);  // worker `index` (1 ..): the caller is 0
  void run_chunks(const std::function<void(std::size_t, std::size_t)>& fn, std::size_t n, std::size_t chunks);
  // Spins until `done` holds or the spin budget is spent; true if it holds.
  template <class Done>
  bool spin_until(const Done& done) const;

  std::size_t parts_ = 1;  // the caller and the workers (set before any worker starts)
  std::size_t active_ = 1;  // of them, those that take part (the caller's; set_active)
  std::vector<std::thread> workers_;
  bool spin_ = false;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0, chunks_ = 0, job_parts_ = 0;  // job_parts_: the threads of the job (under mutex_)
  std::atomic<std::size_t> next_chunk_{0};
  std::atomic<std::size_t> generation_{0};
  std::atomic<std::size_t> pending_{0};
  std::atomic<bool> stop_{false};
};

// Sums over fixed blocks of [0, n): f(first, last, sums) writes block [first, last)'s `k` sums into sums[0, k).
// The blocks run on the pool when one is given (the caller alone below `serial_below` blocks), and out[0, k)
// gets their sums added in block order, so the totals are the same for any thread count. `partial` is the
// caller's scratch, kept so that a call allocates nothing.
template <class F>
void block_sums(std::size_t n, std::size_t block, int k, ThreadPool* pool, std::vector<double>& partial, double* out,
                const F& f, std::size_t serial_below = 8) {
  const std::size_t blocks = (n + block - 1) / block, width = static_cast<std::size_t>(k);
  partial.assign(blocks * width, 0.0);
  const auto run = [&](std::size_t begin, std::size_t end) {
    // (data() + offset: with k = 0 the scratch is empty, and indexing it would bind a null reference.)
    for (std::size_t b = begin; b < end; ++b) f(b * block, std::min(n, (b + 1) * block), partial.data() + b * width);
  };
  if (pool) pool->parallel_for(blocks, run, serial_below);
  else run(0, blocks);
  std::fill(out, out + k, 0.0);
  for (std::size_t b = 0; b < blocks; ++b)
    for (std::size_t j = 0; j < width; ++j) out[j] += partial[b * width + j];
}

}  // namespace arap
