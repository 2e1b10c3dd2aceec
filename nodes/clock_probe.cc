#include "nodes/clock_probe.h"

#include <algorithm>

namespace mimic::nodes {

ClockSample ClockSampleOf(const msg::ClockProbe& pong, int64_t t4_ns) {
  const int64_t t1 = pong.t1_ns(), t2 = pong.t2_ns(), t3 = pong.t3_ns();
  // (t2 - t1) + (t3 - t4), halved: differences first (the stamps are large, their sum overflows)
  return {((t2 - t1) + (t3 - t4_ns)) / 2, std::max<int64_t>((t4_ns - t1) - (t3 - t2), 0)};
}

void ClockOffsetFilter::Add(const ClockSample& s) {
  samples_[static_cast<size_t>(next_)] = s;
  next_ = (next_ + 1) % kSamples;
  count_ = std::min(count_ + 1, kSamples);
}

std::optional<ClockSample> ClockOffsetFilter::Estimate() const {
  if (count_ == 0) return std::nullopt;
  const auto end = samples_.begin() + count_;
  return *std::min_element(samples_.begin(), end, [](const ClockSample& a, const ClockSample& b) {
    return a.round_trip_ns < b.round_trip_ns;
  });
}

}  // namespace mimic::nodes
