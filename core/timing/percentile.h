#pragma once
/// Percentiles, defined once for mimic: the status lines' latency windows (nodes/status.h), the
/// latency tool, convert's residual and solve-time figures. Nearest rank: the p-th percentile of n
/// values is the smallest value with at least p % of them at or below it (rank ceil(p/100 n)), so
/// it is always one of the values (p99 of 100 values is the 99th smallest, p100 the largest).
/// Header-only; reorders the range it is given (std::nth_element) and allocates nothing.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>

namespace mimic {

/// The p-th percentile (p in [0, 100], clamped) of [first, last), which it reorders; `empty` when
/// the range is empty.
template <class It>
typename std::iterator_traits<It>::value_type PercentileInPlace(It first, It last, double p,
                                                                typename std::iterator_traits<It>::value_type empty = {}) {
  const auto n = static_cast<std::size_t>(std::distance(first, last));
  if (n == 0) return empty;
  const double rank = std::ceil(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(n));
  const std::size_t k = rank < 1.0 ? 0 : std::min(n, static_cast<std::size_t>(rank)) - 1;
  const It kth = std::next(first, static_cast<std::ptrdiff_t>(k));
  std::nth_element(first, kth, last);
  return *kth;
}

}  // namespace mimic
