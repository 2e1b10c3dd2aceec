#include "core/timing/optotrak_sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace mimic {
namespace {

/// Frames of the recorded trial the cubic spans.
constexpr int kCubicSamples = 4;
/// An instant closer than this to a recorded frame (in frame periods) takes that frame's sample.
constexpr double kOnFrameTolerance = 1e-9;
/// Stream id of the noise in StreamSeed (the occlusions use another).
constexpr std::uint64_t kNoiseStream = 0x6e6f6973655f5f21ull;  // "noise__!"

std::string FormatNumber(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

std::vector<int> ReplayedColumns(const MarkerTrial& trial, const std::vector<int>& columns) {
  std::vector<int> out = columns;
  if (out.empty()) {
    for (int c = 0; c < trial.num_markers(); ++c) out.push_back(c);
  }
  if (out.empty()) throw std::invalid_argument(trial.source + ": no markers to replay");
  std::vector<bool> seen(trial.num_markers(), false);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int c = out[i];
    if (c < 0 || c >= trial.num_markers()) {
      throw std::invalid_argument("OptotrakSamplerConfig.columns[" + std::to_string(i) + "] = " +
                                  std::to_string(c) + " is not a column of " + trial.source + " (" +
                                  std::to_string(trial.num_markers()) + " markers)");
    }
    if (seen[c]) {
      throw std::invalid_argument("OptotrakSamplerConfig.columns[" + std::to_string(i) +
                                  "]: column " + std::to_string(c) + " listed twice");
    }
    seen[c] = true;
  }
  return out;
}

OcclusionConfig SeededOcclusion(OcclusionConfig occlusion, std::uint64_t seed) {
  occlusion.seed = seed;
  return occlusion;
}

void CheckTrial(const MarkerTrial& trial) {
  if (!(trial.rate_hz > 0.0) || !std::isfinite(trial.rate_hz)) {
    throw std::invalid_argument(trial.source + ": the trial's rate_hz must be positive (got " +
                                FormatNumber(trial.rate_hz) + ")");
  }
  if (trial.num_frames() < kCubicSamples) {
    throw std::invalid_argument(trial.source + ": resampling needs at least " +
                                std::to_string(kCubicSamples) + " frames (the trial has " +
                                std::to_string(trial.num_frames()) + ")");
  }
}

const MarkerTrial& Checked(const MarkerTrial& trial) {
  CheckTrial(trial);
  return trial;
}

}  // namespace

OptotrakSampler::OptotrakSampler(const MarkerTrial& trial, const OptotrakSamplerConfig& config)
    : config_(config),
      timing_(OptotrakTiming::Make(config.system,
                                   static_cast<int>(ReplayedColumns(Checked(trial),
                                                                    config.columns).size()),
                                   config.frame_rate, config.marker_frequency)),
      occlusion_(timing_.num_markers, SeededOcclusion(config.occlusion, config.seed)) {
  if (!std::isfinite(config.start_time) || config.start_time < 0.0) {
    throw std::invalid_argument("OptotrakSamplerConfig.start_time must be >= 0 s (got " +
                                FormatNumber(config.start_time) + ")");
  }
  if (!std::isfinite(config.noise_sigma) || config.noise_sigma < 0.0) {
    throw std::invalid_argument("OptotrakSamplerConfig.noise_sigma must be >= 0 m (got " +
                                FormatNumber(config.noise_sigma) + ")");
  }
  const std::vector<int> columns = ReplayedColumns(trial, config.columns);
  const int n = timing_.num_markers;
  recorded_rate_ = trial.rate_hz;

  // copy the replayed columns, in strobe order
  recorded_.resize(trial.num_frames());
  for (int j = 0; j < trial.num_frames(); ++j) {
    recorded_[j].resize(3, n);
    for (int i = 0; i < n; ++i) recorded_[j].col(i) = trial.frames[j].col(columns[i]);
  }
  for (int c : columns) labels_.push_back(trial.labels[c]);
  strobe_offsets_.resize(n);
  for (int i = 0; i < n; ++i) strobe_offsets_[i] = timing_.StrobeOffset(i);

  // frames whose last strobe is still inside the recording (checked the way Interpolate checks)
  const double last_recorded = (trial.num_frames() - 1) / recorded_rate_;
  const double span = last_recorded - config.start_time - strobe_offsets_[n - 1];
  const double frames = std::floor(span * timing_.frame_rate + kOnFrameTolerance);
  num_frames_ = frames >= 0.0 ? static_cast<std::int64_t>(frames) + 1 : 0;
  while (num_frames_ > 0 &&
         (FrameStart(num_frames_ - 1) + strobe_offsets_[n - 1]) * recorded_rate_ >
             (trial.num_frames() - 1) + kOnFrameTolerance) {
    --num_frames_;
  }
  if (num_frames_ == 0) {
    throw std::invalid_argument(
        trial.source + ": no OPTOTRAK frame fits in the trial (" + FormatNumber(last_recorded) +
        " s from the first to the last frame; OptotrakSamplerConfig.start_time " +
        FormatNumber(config.start_time) + " s; strobe cycle of " + std::to_string(n) +
        " markers " + FormatNumber(strobe_offsets_[n - 1]) + " s)");
  }
}

OptotrakFrame OptotrakSampler::MakeFrame() const {
  OptotrakFrame frame;
  frame.positions.setConstant(3, num_markers(), kMissing);
  return frame;
}

Eigen::Vector3d OptotrakSampler::Interpolate(int marker, double t) const {
  const Eigen::Vector3d missing = Eigen::Vector3d::Constant(kMissing);
  const int n = static_cast<int>(recorded_.size());
  const double u = t * recorded_rate_;  // position in recorded frames
  if (!(u > -kOnFrameTolerance && u < (n - 1) + kOnFrameTolerance)) return missing;

  // on a recorded frame: that sample as is
  const double nearest = std::round(u);
  if (std::abs(u - nearest) <= kOnFrameTolerance) {
    return recorded_[static_cast<int>(nearest)].col(marker);
  }
  // the four samples around u (shifted inwards at the ends of the trial)
  const int j = static_cast<int>(std::floor(u));
  const int first = std::clamp(j - 1, 0, n - kCubicSamples);
  const double x = u - first;  // in [0, 3]
  // Lagrange basis on the nodes 0, 1, 2, 3
  const double w[kCubicSamples] = {
      -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0,
      x * (x - 2.0) * (x - 3.0) / 2.0,
      -x * (x - 1.0) * (x - 3.0) / 2.0,
      x * (x - 1.0) * (x - 2.0) / 6.0,
  };
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int s = 0; s < kCubicSamples; ++s) {
    const auto sample = recorded_[first + s].col(marker);
    if (!sample.allFinite()) return missing;  // a gap stays a gap
    p += w[s] * sample;
  }
  return p;
}

void OptotrakSampler::Sample(std::int64_t frame, OptotrakFrame& out) {
  const int n = num_markers();
  out.index = frame;
  out.num_visible = 0;
  // which recorded time this frame replays
  const bool inside = frame >= 0 && (config_.loop || frame < num_frames_);
  const std::int64_t replayed = config_.loop && frame >= 0 ? frame % num_frames_ : frame;
  out.time = FrameStart(replayed);
  if (!inside) {
    out.positions.setConstant(kMissing);
    return;
  }
  // noise of this frame from its own stream: 3 normals per marker, seen or not
  noise_rng_.seed(StreamSeed(config_.seed, kNoiseStream, static_cast<std::uint64_t>(frame)));
  normal_.Reset();
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p = Interpolate(i, out.time + strobe_offsets_[i]);
    Eigen::Vector3d noise;
    for (int a = 0; a < 3; ++a) noise[a] = config_.noise_sigma * normal_(noise_rng_);
    const bool occluded = occlusion_.Occluded(i, frame);
    if (occluded || !p.allFinite()) {
      p.setConstant(kMissing);
    } else {
      p += noise;
      ++out.num_visible;
    }
    out.positions.col(i) = p;
  }
}

MarkerTrial ResampleTrial(const MarkerTrial& trial, const OptotrakSamplerConfig& config) {
  OptotrakSampler sampler(trial, config);
  const std::vector<int> columns = ReplayedColumns(trial, config.columns);
  MarkerTrial out;
  out.source = trial.source;
  out.labels = sampler.labels();
  if (!trial.descriptions.empty()) {
    for (int c : columns) {
      out.descriptions.push_back(c < static_cast<int>(trial.descriptions.size())
                                     ? trial.descriptions[c]
                                     : std::string());
    }
  }
  out.rate_hz = sampler.timing().frame_rate;
  out.first_frame = 1;
  out.units_in_file = trial.units_in_file;
  out.manufacturer = "mimic OPTOTRAK emulation (" +
                     std::string(OptotrakSystemName(sampler.timing().system)) + ") of " +
                     (trial.manufacturer.empty() ? std::string("unknown") : trial.manufacturer);
  out.processor = trial.processor;
  out.storage = trial.storage;
  out.warnings = trial.warnings;
  OptotrakFrame frame = sampler.MakeFrame();
  out.frames.reserve(sampler.num_frames());
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    out.frames.push_back(frame.positions);
  }
  return out;
}

}  // namespace mimic
