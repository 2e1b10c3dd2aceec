#pragma once
// A TickClock for tests: time moves only when the loop sleeps (to the deadline, plus a wake-up
// latency) or when the test says so (Work, or setting now_).

#include <cstdint>

#include "sim/plant/tick_clock.h"

namespace mimic {

class FakeTickClock final : public TickClock {
 public:
  explicit FakeTickClock(int64_t now_ns = 0) : now_(now_ns) {}
  int64_t NowNs() override { return now_; }
  void SleepUntilNs(int64_t deadline_ns) override {
    ++sleeps_;
    if (deadline_ns > now_) now_ = deadline_ns;
    now_ += wake_latency_ns_;
  }
  void Work(int64_t ns) { now_ += ns; }
  int64_t now_ = 0;
  int64_t wake_latency_ns_ = 0;
  int64_t sleeps_ = 0;
};

}  // namespace mimic
