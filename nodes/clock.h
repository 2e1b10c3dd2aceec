#pragma once
/// Monotonic time for the nodes: CLOCK_MONOTONIC nanoseconds (DESIGN section 8), absolute sleeps.

#include <cstdint>

namespace mimic::nodes {

inline constexpr int64_t kNsPerSecond = 1'000'000'000;

/// Now on CLOCK_MONOTONIC, ns. Every stage stamp of the messages is one of these.
int64_t MonotonicNs();

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (clock_nanosleep, TIMER_ABSTIME), resuming
/// after signals; returns at once if the deadline has passed.
void SleepUntilNs(int64_t deadline_ns);

/// Seconds to ns, rounded to the nearest ns.
constexpr int64_t SecondsToNs(double s) {
  return static_cast<int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}
/// ns to seconds.
constexpr double NsToSeconds(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace mimic::nodes
