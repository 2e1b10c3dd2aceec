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

/// CLOCK_MONOTONIC, waiting on absolute deadlines, so that waking late once does not shift the later
/// ticks. A wait sleeps with clock_nanosleep(TIMER_ABSTIME) until `spin_ns` before the deadline and
/// then polls clock_gettime until the deadline: the timer's wake-up latency (tens to hundreds of us
/// on a virtual machine, even under SCHED_FIFO) is hidden as long as it is below the spin margin, at
/// the cost of a CPU busy for about spin_ns + that latency per tick (about 8 % of a core at 420 Hz
/// with the default). A wait shorter than the margin only spins; spin_ns = 0 only sleeps.
class MonotonicTickClock final : public TickClock {
 public:
  /// The default spin margin, ns: above the p99 wake-up latency of SCHED_FIFO timers measured on the
  /// project's 2-core VM under a build's load (cyclictest -m -p 80 -i 2381: p99 159 us).
  static constexpr int64_t kDefaultSpinNs = 200'000;

  /// `spin_ns` >= 0 (negative counts as 0), ns before each deadline at which sleeping ends.
  explicit MonotonicTickClock(int64_t spin_ns = kDefaultSpinNs);

  int64_t NowNs() override;
  void SleepUntilNs(int64_t deadline_ns) override;

  int64_t spin_ns() const { return spin_ns_; }

 private:
  int64_t spin_ns_;
};

}  // namespace mimic
