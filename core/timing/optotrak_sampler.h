#pragma once
/// Emulates an OPTOTRAK recording of a recorded trial (DESIGN section 6): the trial is resampled at
/// the instants an OPTOTRAK would have strobed each marker, then Gaussian noise and burst
/// occlusions are added. The replayer node uses it frame by frame (Sample into a preallocated
/// frame, no allocation); offline tools resample a whole trial (ResampleTrial).
///
/// Times are trial times in seconds: recorded frame j of a trial at rate r is at j / r. Output
/// frame k starts at t_k = start_time + k / frame_rate; marker i of the replayed set (0-based, in
/// strobe order) is sampled at t_k + i / marker_frequency.
///
/// Resampling is cubic across frames: the Lagrange cubic through the four recorded samples around
/// the instant (j - 1 .. j + 2 for an instant between frames j and j + 1; the four first or last
/// samples at the ends of the trial), exact for polynomials of degree <= 3. An instant on a
/// recorded frame (within 1e-9 frame periods) takes that sample as is. A gap stays a gap: if any
/// sample the cubic needs is missing, the output is missing (NaN).

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/capture/marker_trial.h"
#include "core/timing/burst_occlusion.h"
#include "core/timing/optotrak_timing.h"
#include "core/timing/random.h"

namespace mimic {

/// Configuration of the emulation; validated by OptotrakSampler's constructor.
struct OptotrakSamplerConfig {
  OptotrakSystem system = OptotrakSystem::kCertus;
  double marker_frequency = 0.0;  ///< Hz; 0: the system's maximum
  double frame_rate = 0.0;        ///< Hz; 0: the maximum for the marker count (f / (N + 2))
  double start_time = 0.0;        ///< s, trial time at which output frame 0 starts (>= 0)
  /// Trial columns to replay, in strobe order (e.g. the marker-set columns of MatchLabels); empty:
  /// every column in file order. Their number N sets the frame rate limit.
  std::vector<int> columns = {};
  /// false: frames past the end of the trial are all missing. true: the trial repeats, frame k
  /// replays frame k mod num_frames() (noise and occlusions still follow k, so they do not repeat).
  bool loop = false;
  double noise_sigma = 0.0;       ///< m, standard deviation of the noise of each coordinate (>= 0)
  OcclusionConfig occlusion = {}; ///< random drop-outs (fraction 0: none); its seed is ignored
  std::uint64_t seed = 1;         ///< seeds noise and occlusions: the same seed, the same output
};

/// One emulated frame. Make it with OptotrakSampler::MakeFrame (sized once), fill it with Sample.
struct OptotrakFrame {
  std::int64_t index = 0;       ///< output frame number k
  double time = 0.0;            ///< s, trial time t_k at which the frame starts (marker 0's strobe)
  Eigen::Matrix3Xd positions;   ///< (3 x N) m, in the trial's frame; NaN where not seen
  int num_visible = 0;          ///< markers seen in this frame
};

class OptotrakSampler {
 public:
  /// Copies the replayed columns of `trial` (the sampler does not keep a reference) and sizes all
  /// state. Throws std::invalid_argument naming the field for: a trial without a positive rate or
  /// with fewer than 4 frames (the cubic needs 4); a column out of range or listed twice; no
  /// columns; a timing OptotrakTiming::Make refuses; start_time negative or not finite; a start
  /// time so late that not even one frame fits the trial; noise_sigma negative or not finite; an
  /// occlusion configuration BurstOcclusion refuses.
  OptotrakSampler(const MarkerTrial& trial, const OptotrakSamplerConfig& config);

  const OptotrakTiming& timing() const { return timing_; }
  const OptotrakSamplerConfig& config() const { return config_; }
  /// Markers replayed per frame (N).
  int num_markers() const { return timing_.num_markers; }
  /// Output frames whose every strobe instant lies inside the recorded trial.
  std::int64_t num_frames() const { return num_frames_; }
  /// Labels of the replayed markers, in strobe order.
  const std::vector<std::string>& labels() const { return labels_; }
  /// Strobe offset of each replayed marker inside a frame, s: (N x 1), i / marker_frequency.
  const Eigen::VectorXd& strobe_offsets() const { return strobe_offsets_; }
  /// Trial time at which output frame k starts, s (without looping).
  double FrameStart(std::int64_t frame) const { return config_.start_time + timing_.FrameTime(frame); }

  /// A frame sized for Sample.
  OptotrakFrame MakeFrame() const;

  /// Fills `out` with output frame `frame` (>= 0): the resampled positions plus noise, with recorded
  /// gaps, occlusions and (without loop) frames past num_frames() missing. `out` must come from
  /// MakeFrame. Allocates nothing. The result depends only on the configuration and `frame`, not
  /// on earlier calls; calls with non-decreasing frames are the cheap case (see BurstOcclusion).
  void Sample(std::int64_t frame, OptotrakFrame& out);

  /// The recorded trajectory of replayed marker i resampled (cubic) at trial time t, without noise
  /// or occlusion; NaN outside the trial or where a needed sample is missing.
  Eigen::Vector3d Interpolate(int marker, double t) const;

 private:
  OptotrakSamplerConfig config_;
  OptotrakTiming timing_;
  double recorded_rate_ = 0.0;
  std::vector<Eigen::Matrix3Xd> recorded_;  ///< per recorded frame: (3 x N) m, replayed columns
  std::vector<std::string> labels_;
  Eigen::VectorXd strobe_offsets_;
  std::int64_t num_frames_ = 0;
  BurstOcclusion occlusion_;
  std::mt19937_64 noise_rng_;
  NormalSampler normal_;
};

/// Resamples a whole trial as the OPTOTRAK of `config` would have recorded it: num_frames() frames
/// at the OPTOTRAK frame rate, labels and descriptions of the replayed columns, positions of frame k
/// from OptotrakSampler::Sample(k) (so marker i of a frame is sampled i / marker_frequency after
/// the frame's start). Other fields are copied from `trial`; the manufacturer names the emulation.
/// Throws as OptotrakSampler's constructor.
MarkerTrial ResampleTrial(const MarkerTrial& trial, const OptotrakSamplerConfig& config);

}  // namespace mimic
