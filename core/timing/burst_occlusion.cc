#include "core/timing/burst_occlusion.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/timing/random.h"

namespace mimic {
namespace {

/// Stream id of the occlusion runs in StreamSeed (the noise of OptotrakSampler uses another).
constexpr std::uint64_t kOcclusionStream = 0x6f63636c75646521ull;  // "occlude!"

std::string Number(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

}  // namespace

std::string_view BurstLengthName(BurstLength kind) {
  return kind == BurstLength::kConstant ? "constant" : "geometric";
}

BurstOcclusion::BurstOcclusion(int num_markers, const OcclusionConfig& config) : config_(config) {
  if (num_markers < 0) {
    throw std::invalid_argument("occlusion: num_markers must be >= 0 (got " +
                                std::to_string(num_markers) + ")");
  }
  const double mean = config.mean_burst;
  if (!std::isfinite(mean) || mean < 1.0) {
    throw std::invalid_argument("occlusion: mean_burst must be >= 1 frame (got " + Number(mean) + ")");
  }
  if (config.distribution == BurstLength::kConstant && mean != std::floor(mean)) {
    throw std::invalid_argument("occlusion: mean_burst must be a whole number of frames for "
                                "constant bursts (got " + Number(mean) + ")");
  }
  const double f = config.fraction;
  const double max_fraction = mean / (mean + 1.0);
  if (!std::isfinite(f) || f < 0.0 || f >= 1.0 || f > max_fraction) {
    throw std::invalid_argument(
        "occlusion: fraction must be in [0, " + Number(max_fraction) + "] for bursts of mean " +
        Number(mean) + " frames (visible runs last at least one frame; got " + Number(f) + ")");
  }
  // fraction = mean / (mean + visible)  =>  visible = mean (1 - f) / f
  mean_visible_ = f > 0.0 ? mean * (1.0 - f) / f : std::numeric_limits<double>::infinity();
  streams_.resize(num_markers);
  for (int m = 0; m < num_markers; ++m) Restart(m);
}

std::int64_t BurstOcclusion::DrawBurst(std::mt19937_64& rng) const {
  if (config_.distribution == BurstLength::kConstant) {
    return static_cast<std::int64_t>(config_.mean_burst);
  }
  return Geometric(rng, config_.mean_burst);
}

void BurstOcclusion::Restart(int marker) {
  Stream& s = streams_[marker];
  s.rng.seed(StreamSeed(config_.seed, kOcclusionStream, static_cast<std::uint64_t>(marker)));
  s.run_start = 0;
  if (config_.fraction <= 0.0) {
    s.occluded = false;
    s.run_end = std::numeric_limits<std::int64_t>::max();
    return;
  }
  // frame 0 in the stationary state: occluded with probability `fraction`, for the rest of a run
  s.occluded = UniformClosedOpen(s.rng) < config_.fraction;
  if (!s.occluded) {
    s.run_end = Geometric(s.rng, mean_visible_);  // memoryless: the rest of a run is a run
  } else if (config_.distribution == BurstLength::kConstant) {
    // a random frame of a constant burst is equally likely to be any of its frames
    const auto length = static_cast<std::int64_t>(config_.mean_burst);
    s.run_end = 1 + static_cast<std::int64_t>(UniformClosedOpen(s.rng) * length);
  } else {
    s.run_end = DrawBurst(s.rng);
  }
}

bool BurstOcclusion::Occluded(int marker, std::int64_t frame) {
  if (frame < 0) return false;
  Stream& s = streams_[marker];
  if (frame < s.run_start) Restart(marker);
  // walk the alternating runs up to the one holding `frame`
  while (frame >= s.run_end) {
    s.occluded = !s.occluded;
    s.run_start = s.run_end;
    s.run_end += s.occluded ? DrawBurst(s.rng) : Geometric(s.rng, mean_visible_);
  }
  return s.occluded;
}

}  // namespace mimic
