#include "sim/plant/tick_clock.h"

#include <algorithm>
#include <cerrno>
#include <ctime>

namespace mimic {
namespace {

timespec ToTimespec(int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

}  // namespace

MonotonicTickClock::MonotonicTickClock(int64_t spin_ns) : spin_ns_(std::max<int64_t>(spin_ns, 0)) {}

int64_t MonotonicTickClock::NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicTickClock::SleepUntilNs(int64_t deadline_ns) {
  // sleep to the spin margin before the deadline (absolute: a signal or a late wake-up shifts nothing)
  const int64_t wake_ns = deadline_ns - spin_ns_;
  if (NowNs() < wake_ns) {
    const timespec ts = ToTimespec(wake_ns);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  // then poll the clock up to the deadline
  while (NowNs() < deadline_ns) {
  }
}

}  // namespace mimic
