#pragma once
/// Deterministic random numbers for the timing model: std::mt19937_64 (fully specified by the
/// standard) with mimic's own transforms to uniform, normal and geometric variates, so a seed gives
/// the same sequence with any standard library (up to the last bit of std::log / std::cos).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>

namespace mimic {

/// SplitMix64's finaliser: a bijective mix of 64 bits (to derive independent stream seeds).
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// The seed of stream `stream`, element `index` under the user seed `seed`: distinct inputs give
/// unrelated seeds, so e.g. frame k's noise does not depend on which other frames were drawn.
constexpr std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ stream) ^ index);
}

/// Uniform in (0, 1] with 53 random bits.
inline double UniformOpenClosed(std::mt19937_64& rng) {
  return static_cast<double>((rng() >> 11) + 1) * 0x1.0p-53;
}

/// Uniform in [0, 1) with 53 random bits.
inline double UniformClosedOpen(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// A geometric variate on {1, 2, ...} with mean `mean` (>= 1): P(n) = p (1 - p)^(n - 1), p = 1/mean.
/// Returns 1 for mean <= 1.
inline std::int64_t Geometric(std::mt19937_64& rng, double mean) {
  if (!(mean > 1.0)) return 1;
  const double u = UniformOpenClosed(rng);
  const double n = std::floor(std::log(u) / std::log1p(-1.0 / mean));
  constexpr double kMax = static_cast<double>(std::numeric_limits<std::int64_t>::max() / 2);
  return 1 + static_cast<std::int64_t>(std::min(n, kMax));
}

/// Standard normal variates by the Box-Muller transform, two per pair of uniforms (the second is
/// kept for the next call). Reseed together with the engine through Reset().
class NormalSampler {
 public:
  /// Forgets a kept variate (call after reseeding the engine).
  void Reset() { has_spare_ = false; }
  double operator()(std::mt19937_64& rng) {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(UniformOpenClosed(rng)));
    const double phi = 2.0 * std::numbers::pi * UniformClosedOpen(rng);
    spare_ = r * std::sin(phi);
    has_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace mimic
