#pragma once
/// The clock the plant's PD loop runs on, as an interface so a test can drive the loop's timing with
/// a fake clock (no wall-clock time in tests).

#include <cstdint>

namespace mimic {

class TickClock {
 public:
  virtual ~TickClock() = default;
  /// Now, ns (CLOCK_MONOTONIC for the real clock).
  virtual int64_t NowNs() = 0;
  /// Returns once NowNs() >= `deadline_ns` (at once if it has passed).
  virtual void SleepUntilNs(int64_t deadline_ns) = 0;
};

/// CLOCK_MONOTONIC, sleeping with clock_nanosleep(TIMER_ABSTIME): absolute deadlines, so sleeping
/// late once does not shift the later ticks.
class MonotonicTickClock final : public TickClock {
 public:
  int64_t NowNs() override;
  void SleepUntilNs(int64_t deadline_ns) override;
};

}  // namespace mimic
