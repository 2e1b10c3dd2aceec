#pragma once
/// The timing of the plant's PD loop: ticks at an exact integer rate (420 Hz) on absolute deadlines.
///
/// Tick k is due at D_k = start + round(k * 1e9 / rate) ns, computed from k (never by adding a
/// rounded period), so the schedule does not drift: 10^6 ticks at 420 Hz end exactly
/// 2,380,952,380,952 ns after the start. Tick k owns the slot [D_k, D_k+1). A loop that is so late
/// that a tick's whole slot has passed misses that tick: it is skipped and counted, and the loop goes
/// on with the tick whose slot contains now (no burst of catch-up ticks, no shift of the schedule).

#include <cstdint>

#include "sim/plant/tick_clock.h"

namespace mimic {

struct Tick {
  int64_t index = 0;        ///< k, from 0
  int64_t deadline_ns = 0;  ///< D_k
  int64_t wake_ns = 0;      ///< when the clock said the loop could go (>= deadline_ns)
  int64_t skipped = 0;      ///< ticks missed just before this one (their slots passed)
};

class TickScheduler {
 public:
  /// `rate_hz` > 0, integral (the PD rate). The clock must outlive the scheduler.
  TickScheduler(TickClock& clock, int64_t rate_hz);

  /// Tick 0 is due at `start_ns`.
  void Start(int64_t start_ns);
  /// Sleeps until the next tick is due and returns it (see the file comment for missed ticks).
  Tick Next();

  /// D_k.
  int64_t DeadlineNs(int64_t k) const;
  int64_t rate_hz() const { return rate_hz_; }
  /// The nominal period, s.
  double period() const { return 1.0 / static_cast<double>(rate_hz_); }
  /// Ticks returned by Next, and ticks missed, since Start.
  int64_t ticks() const { return ticks_; }
  int64_t missed() const { return missed_; }

 private:
  TickClock& clock_;
  int64_t rate_hz_;
  int64_t start_ns_ = 0;
  int64_t next_ = 0;  // index of the tick Next returns unless it is missed
  int64_t ticks_ = 0;
  int64_t missed_ = 0;
};

}  // namespace mimic
