#pragma once
// Single-producer single-consumer ring of trivially copyable values, lock-free and wait-free.
//
// The hand-off between a real-time thread and its non-real-time side (realtime_tools' habit): the
// producer never blocks (try_push fails when full and the caller counts the drop), the consumer
// never blocks (try_pop fails when empty). Capacity is a power of two fixed at compile time;
// nothing allocates after construction. Acquire/release on the two indices is the whole protocol.
#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace hddservo {

template <typename T, size_t Capacity>
class SpscRing {
  static_assert((Capacity & (Capacity - 1)) == 0, "Capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing holds trivially copyable values");

 public:
  bool try_push(const T& value) noexcept {
    const size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == Capacity) return false;
    slots_[head & (Capacity - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  bool try_pop(T& value) noexcept {
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    value = slots_[tail & (Capacity - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  alignas(64) std::atomic<size_t> head_{0};
  alignas(64) std::atomic<size_t> tail_{0};
  std::array<T, Capacity> slots_{};
};

}  // namespace hddservo
