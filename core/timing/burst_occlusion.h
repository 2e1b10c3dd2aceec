#pragma once
/// Random marker drop-outs in bursts, as an optical system loses a marker behind a limb for a
/// while: per marker, visible and occluded runs of frames alternate; occluded runs ("bursts") have
/// a configurable length distribution, visible runs are geometric with the mean that makes the
/// long-run fraction of occluded samples equal the requested fraction. Each marker starts in the
/// stationary state, so the expected fraction is the requested one from frame 0 on.

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

namespace mimic {

/// How long a burst of occlusion lasts, in frames.
enum class BurstLength {
  kGeometric,  ///< geometric on {1, 2, ...} with the given mean (a two-state Markov chain)
  kConstant,   ///< exactly the given (integer) number of frames
};

/// "geometric" or "constant".
std::string_view BurstLengthName(BurstLength kind);

/// Parameters of the drop-outs; validated by BurstOcclusion's constructor.
struct OcclusionConfig {
  double fraction = 0.0;     ///< long-run fraction of samples occluded, in [0, mean/(mean + 1)]
  double mean_burst = 1.0;   ///< mean burst length, frames (>= 1; an integer for kConstant)
  BurstLength distribution = BurstLength::kGeometric;
  std::uint64_t seed = 1;    ///< the same seed gives the same drop-outs
};

/// Decides for each (marker, frame) whether the marker is occluded. A pure function of the seed,
/// the marker and the frame: the answer does not depend on the order of the queries. Queries with
/// non-decreasing frames per marker cost O(1) amortised and allocate nothing; a query for an
/// earlier frame than the last one of that marker replays the marker's runs from frame 0.
class BurstOcclusion {
 public:
  /// Sizes the per-marker state (the only allocation). Throws std::invalid_argument naming the
  /// field for: num_markers < 0; fraction not in [0, 1) or above mean_burst / (mean_burst + 1)
  /// (visible runs would have to be shorter than one frame); mean_burst < 1 or not finite; a
  /// non-integer mean_burst with kConstant.
  BurstOcclusion(int num_markers, const OcclusionConfig& config);

  /// Whether marker `marker` (0 <= marker < num_markers) is occluded in frame `frame` (>= 0;
  /// negative frames are never occluded).
  bool Occluded(int marker, std::int64_t frame);

  int num_markers() const { return static_cast<int>(streams_.size()); }
  const OcclusionConfig& config() const { return config_; }
  /// Mean length of a visible run, frames (infinite when fraction is 0).
  double mean_visible_run() const { return mean_visible_; }

 private:
  /// One marker's alternating runs: [run_start, run_end) is the current run.
  struct Stream {
    std::mt19937_64 rng;
    std::int64_t run_start = 0;
    std::int64_t run_end = 0;
    bool occluded = false;
  };
  void Restart(int marker);
  std::int64_t DrawBurst(std::mt19937_64& rng) const;

  OcclusionConfig config_;
  double mean_visible_ = 0.0;
  std::vector<Stream> streams_;
};

}  // namespace mimic
