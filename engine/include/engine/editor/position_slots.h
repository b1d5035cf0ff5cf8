#pragma once
// Triple-buffered results from the solver worker to the render thread: the worker fills the write slot
// and publishes it (an atomic exchange with the ready slot); the render thread acquires the newest ready
// slot (another exchange) and reads it while the worker fills the others. No locks, no waiting, and a
// reader never sees a slot being written.
#include <array>
#include <atomic>
#include <cstdint>

namespace engine {

template <class T>
class TripleBuffer {
 public:
  // The worker's slot; publish() hands it over.
  T& write_slot() { return slots_[write_]; }
  void publish() { write_ = ready_.exchange(write_ | fresh_bit, std::memory_order_acq_rel) & index_mask; }

  // Takes the newest published slot, if one arrived since the last call; true when read_slot() changed.
  bool acquire() {
    if ((ready_.load(std::memory_order_acquire) & fresh_bit) == 0) return false;
    read_ = ready_.exchange(read_, std::memory_order_acq_rel) & index_mask;
    return true;
  }
  const T& read_slot() const { return slots_[read_]; }

 private:
  static constexpr unsigned fresh_bit = 4, index_mask = 3;
  std::array<T, 3> slots_{};
  unsigned write_ = 0, read_ = 1;
  std::atomic<unsigned> ready_{2};
};

}  // namespace engine
