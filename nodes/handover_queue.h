#pragma once
/// A bounded FIFO hand-over for when every value counts (the plant's joint commands, each of which
/// gets a latency record; records and states going from the PD loop to the publishing thread).
///
/// A ring of N preallocated slots. Producers serialise among themselves on a mutex the consumer never
/// takes; the consumer is lock-free. A push into a full ring fails and is counted (never blocks, never
/// allocates). N must be a power of two.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>

#include "nodes/wakeup.h"

namespace mimic::nodes {

template <class T, size_t N>
class HandoverQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

 public:
  HandoverQueue() = default;
  HandoverQueue(const HandoverQueue&) = delete;
  HandoverQueue& operator=(const HandoverQueue&) = delete;

  /// Producer side: appends a copy of `value`; false (and counted) when full. Wakes the consumer.
  bool Push(const T& value) {
    std::lock_guard<std::mutex> lock(producer_mutex_);
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) == N) {
      overflows_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    slots_[tail & (N - 1)] = value;
    tail_.store(tail + 1, std::memory_order_release);
    wakeup_.Post();
    return true;
  }

  /// Consumer side: the oldest value, or nullptr when empty. Valid until Pop().
  const T* Front() const {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[head & (N - 1)];
  }
  /// Consumer side: drops the value Front() returned.
  void Pop() { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Consumer side: waits until something may have been pushed or CLOCK_MONOTONIC reaches
  /// `deadline_ns`.
  bool WaitUntil(int64_t deadline_ns) { return wakeup_.WaitUntil(deadline_ns); }

  /// Values pushed into a full ring (lost).
  uint64_t overflows() const { return overflows_.load(std::memory_order_relaxed); }
  static constexpr size_t capacity() { return N; }

 private:
  std::array<T, N> slots_{};
  std::mutex producer_mutex_;
  std::atomic<uint64_t> head_{0};  // next to pop (consumer)
  std::atomic<uint64_t> tail_{0};  // next to push (producers)
  std::atomic<uint64_t> overflows_{0};
  Wakeup wakeup_;
};

}  // namespace mimic::nodes
