#pragma once
// A fork-join pool for the solver's loops: parallel_for splits [0, n) into one contiguous chunk per
// thread, runs the first on the caller, and returns when all are done. An iteration calls it four times
// within a few milliseconds, so both sides spin briefly before sleeping (a futex wake-up costs tens of
// microseconds, as much as a whole loop on a small mesh); workers sleep between solves. Spinning is off
// when there are more threads than cores.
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
  // fn(begin, end) over chunks of [0, n); below `serial_below` items it runs on the caller alone.
  void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& fn,
                    std::size_t serial_below = 2048);

 private:
  void work(std::size_t index);
  // Spins until `done` holds or the spin budget is spent; true if it holds.
  template <class Done>
  bool spin_until(const Done& done) const;

  std::size_t parts_ = 1;  // the caller and the workers (set before any worker starts)
  std::vector<std::thread> workers_;
  bool spin_ = false;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> generation_{0};
  std::atomic<std::size_t> pending_{0};
  std::atomic<bool> stop_{false};
};

}  // namespace arap
