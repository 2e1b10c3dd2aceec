#include "sim/plant/tick_scheduler.h"

#include <stdexcept>

namespace mimic {

TickScheduler::TickScheduler(TickClock& clock, int64_t rate_hz) : clock_(clock), rate_hz_(rate_hz) {
  if (rate_hz <= 0 || rate_hz > 1'000'000) throw std::invalid_argument("TickScheduler: rate_hz must be in (0, 1e6]");
}

void TickScheduler::Start(int64_t start_ns) {
  start_ns_ = start_ns;
  next_ = 0;
  ticks_ = 0;
  missed_ = 0;
}

int64_t TickScheduler::DeadlineNs(int64_t k) const {
  // exact: k * 1e9 / rate rounded to the nearest ns, in 128 bits (no overflow for any k that fits)
  const __int128 num = static_cast<__int128>(k) * 1'000'000'000 + rate_hz_ / 2;
  return start_ns_ + static_cast<int64_t>(num / rate_hz_);
}

Tick TickScheduler::Next() {
  Tick tick;
  int64_t now = clock_.NowNs();
  if (now >= DeadlineNs(next_ + 1)) {
    // the whole slot of tick next_ has passed: find the tick whose slot contains now
    int64_t j = next_ + static_cast<int64_t>((static_cast<__int128>(now - DeadlineNs(next_)) * rate_hz_) /
                                             1'000'000'000);
    while (DeadlineNs(j + 1) <= now) ++j;
    while (j > next_ && DeadlineNs(j) > now) --j;
    tick.skipped = j - next_;
    missed_ += tick.skipped;
    next_ = j;
  } else if (now < DeadlineNs(next_)) {
    clock_.SleepUntilNs(DeadlineNs(next_));
    now = clock_.NowNs();
  }
  tick.index = next_;
  tick.deadline_ns = DeadlineNs(next_);
  tick.wake_ns = now;
  ++next_;
  ++ticks_;
  return tick;
}

}  // namespace mimic
