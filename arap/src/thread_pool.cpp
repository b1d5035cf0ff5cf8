#include "thread_pool.h"

#include <algorithm>
#include <chrono>

namespace arap {

namespace {

void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

ThreadPool::ThreadPool(int threads) {
  parts_ = static_cast<std::size_t>(std::max(threads, 1));
  active_ = parts_;
  spin_ = threads <= static_cast<int>(std::thread::hardware_concurrency());
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { work(static_cast<std::size_t>(i)); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

template <class Done>
bool ThreadPool::spin_until(const Done& done) const {
  if (!spin_) return done();
  // About 200 microseconds: longer than the gaps between the loops of one iteration.
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
  for (int round = 0;; ++round) {
    if (done()) return true;
    cpu_relax();
    if (round % 64 == 63 && std::chrono::steady_clock::now() > until) return done();
  }
}

void ThreadPool::parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& fn, std::size_t serial_below) {
  const std::size_t parts = active_;
  if (parts == 1 || n < serial_below) {
    fn(0, n);
    return;
  }
  {
    // The job is published before the generation, under the lock that sleeping workers wait on.
    std::lock_guard lock(mutex_);
    job_ = &fn;
    n_ = n;
    chunks_ = std::min(n, parts * chunks_per_thread);
    job_parts_ = parts;
    next_chunk_.store(0, std::memory_order_relaxed);
    pending_.store(parts - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  run_chunks(fn, n, chunks_);
  const auto finished = [this] { return pending_.load(std::memory_order_acquire) == 0; };
  if (!spin_until(finished)) {
    std::unique_lock lock(mutex_);
    done_.wait(lock, finished);
  }
}

void ThreadPool::run_chunks(const std::function<void(std::size_t, std::size_t)>& fn, std::size_t n, std::size_t chunks) {
  for (std::size_t c; (c = next_chunk_.fetch_add(1, std::memory_order_relaxed)) < chunks;)
    fn(n * c / chunks, n * (c + 1) / chunks);
}

void ThreadPool::work(std::size_t index) {
  std::size_t seen = 0;
  bool spin = true;  // not after a job it had no part in: it would only keep a core from the others
  while (true) {
    const auto woken = [&] {
      return stop_.load(std::memory_order_acquire) || generation_.load(std::memory_order_acquire) != seen;
    };
    if (!(spin && spin_until(woken))) {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, woken);
    }
    if (stop_.load(std::memory_order_acquire)) return;
    const std::function<void(std::size_t, std::size_t)>* job;
    std::size_t n, chunks;
    {
      std::lock_guard lock(mutex_);
      seen = generation_.load(std::memory_order_relaxed);
      job = job_;
      n = n_;
      chunks = chunks_;
      spin = index < job_parts_;
      if (!spin) continue;  // not in this job (set_active): back to waiting
    }
    run_chunks(*job, n, chunks);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard lock(mutex_);  // the caller may be between its check and its wait
      done_.notify_one();
    }
  }
}

}  // namespace arap
