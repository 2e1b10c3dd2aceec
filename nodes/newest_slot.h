#pragma once
/// The single-slot, newest-wins hand-over from a DDS callback to a processing loop (STYLE habit 6).
///
/// A triple buffer: the writer fills its back buffer and swaps it with the middle one; the reader
/// swaps the middle one with its front buffer when it is newer. Neither side ever waits for the
/// other; a value the reader did not take before the next Put is overwritten (counted). Writers
/// serialise among themselves on a mutex the reader never takes (Fast DDS may call one listener from
/// more than one thread); the reader side is lock-free and allocation-free. T is copied by
/// assignment: the fixed-size message types copy without allocating.

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>

#include "nodes/wakeup.h"

namespace mimic::nodes {

template <class T>
class NewestSlot {
 public:
  NewestSlot() = default;
  NewestSlot(const NewestSlot&) = delete;
  NewestSlot& operator=(const NewestSlot&) = delete;

  /// Writer side: publishes a copy of `value` as the newest and wakes a waiting reader.
  void Put(const T& value) {
    std::lock_guard<std::mutex> lock(writer_mutex_);
    buffers_[back_] = value;
    const uint8_t previous = middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = previous & kIndexMask;
    puts_.fetch_add(1, std::memory_order_relaxed);
    if (previous & kFresh) {
      overwritten_.fetch_add(1, std::memory_order_relaxed);  // the reader never saw that one
    } else {
      wakeup_.Post();
    }
  }

  /// Reader side: the newest value if one arrived since the last call, else nullptr. The pointer
  /// stays valid until the next TakeNewest.
  const T* TakeNewest() {
    if (!(middle_.load(std::memory_order_acquire) & kFresh)) return nullptr;
    const uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndexMask;
    return &buffers_[front_];
  }

  /// Reader side: waits until a value may be fresh or CLOCK_MONOTONIC reaches `deadline_ns`; then
  /// call TakeNewest (which may still return nullptr after a spurious wake-up).
  bool WaitUntil(int64_t deadline_ns) { return wakeup_.WaitUntil(deadline_ns); }

  /// Values put, and values overwritten before the reader took them (dropped, newest wins).
  uint64_t puts() const { return puts_.load(std::memory_order_relaxed); }
  uint64_t overwritten() const { return overwritten_.load(std::memory_order_relaxed); }

 private:
  static constexpr uint8_t kIndexMask = 0x3;
  static constexpr uint8_t kFresh = 0x4;

  std::array<T, 3> buffers_{};
  std::mutex writer_mutex_;
  uint8_t back_ = 0;                  // writer's buffer
  std::atomic<uint8_t> middle_{1};    // hand-over buffer index | kFresh
  uint8_t front_ = 2;                 // reader's buffer
  std::atomic<uint64_t> puts_{0};
  std::atomic<uint64_t> overwritten_{0};
  Wakeup wakeup_;
};

}  // namespace mimic::nodes
