#pragma once
/// The replayer: plays a recorded trial as an OPTOTRAK would deliver it (DESIGN section 6), frame by
/// frame on absolute deadlines, as mimic/markers; and the performer model on mimic/model.
///
/// Time: frame k's capture instant is the moment its last marker is strobed (the frame is complete);
/// marker i was sampled (i - (N - 1)) / f_marker before it (strobe_offset_ns <= 0). The frame is
/// published at capture + the collection latency. Wall time runs at `speed` times trial time.
/// The frame-building logic here knows no DDS (tested in tests/nodes/replayer_test.cc).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/capture/marker_trial.h"
#include "core/model/performer_model.h"
#include "core/timing/optotrak_sampler.h"
#include "idl/marker_frame.h"
#include "idl/performer_model.h"

namespace mimic::nodes {

/// The replayer's configuration; Validate() names the field of a bad value.
struct ReplayerConfig {
  std::string trial;           ///< C3D or TRC file of marker trajectories
  std::string model;           ///< performer model YAML: marker names and order, published on mimic/model
  std::string system = "certus";  ///< "certus" (4600 Hz markers) or "3020" (3500 Hz)
  double marker_frequency = 0.0;  ///< Hz; 0: the system's maximum
  double rate = 0.0;              ///< frame rate, Hz; 0: the maximum for the marker count, f / (N + 2)
  double speed = 1.0;             ///< wall time per trial time
  bool loop = false;              ///< restart the trial at its end
  double start = 0.0;             ///< trial time to start from, s
  double seconds = 0.0;           ///< stop after this much wall time, s; 0: the trial's end (or never with loop)
  double noise_mm = 0.0;          ///< Gaussian noise per coordinate, mm
  double occlusion = 0.0;         ///< fraction of samples dropped in bursts
  double burst_frames = 10.0;     ///< mean burst length, frames
  double latency_ms = 0.0;        ///< collection latency from frame complete to publish, ms
  int seed = 1;                   ///< noise and occlusions
  bool trc_y_up = false;          ///< the TRC file is Y up

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// Frames of the trial as mimic/markers messages, without DDS.
class ReplayerCore {
 public:
  /// Reads the trial and the model, matches the trial's labels to the model's markers (by name, or
  /// after a subject prefix "name:"), and sizes everything. Throws (naming the file) for an
  /// unreadable trial or model, a model marker the trial lacks entirely, too many markers.
  explicit ReplayerCore(const ReplayerConfig& config);

  const OptotrakTiming& timing() const { return sampler_->timing(); }
  double frame_rate() const { return sampler_->timing().frame_rate; }
  /// Frames in one pass of the trial.
  int64_t frames_per_pass() const { return sampler_->num_frames(); }
  int num_markers() const { return sampler_->num_markers(); }
  const PerformerModel& model() const { return model_; }
  const std::string& model_yaml() const { return model_yaml_; }
  /// Trial-column labels, one per model marker ("" when the trial lacks it).
  const std::vector<std::string>& matched_labels() const { return matched_labels_; }

  /// Wall-clock offset (ns, from the start instant) of frame k's capture instant (last strobe).
  int64_t CaptureOffsetNs(int64_t k) const;

  /// Fills `out` with frame k (k counts every published frame; with loop it wraps the trial):
  /// positions in metres with NDI's BAD_FLOAT where not seen, strobe offsets, seq = k, frame and
  /// loop counters, rate, capture_ns = start_ns + CaptureOffsetNs(k). Allocates nothing. Returns
  /// false past the end of a non-looping trial.
  bool Fill(int64_t k, int64_t start_ns, mimic_msgs::msg::MarkerFrame& out);

  /// The mimic/model message (marker names in frame order, parts, the model's YAML text).
  void FillModel(uint64_t seq, int64_t stamp_ns, mimic_msgs::msg::PerformerModel& out) const;

 private:
  ReplayerConfig config_;
  PerformerModel model_;
  std::string model_yaml_;
  std::vector<std::string> matched_labels_;
  std::vector<int64_t> strobe_offset_ns_;  // (N) marker i's sampling instant - capture instant
  std::unique_ptr<OptotrakSampler> sampler_;
  OptotrakFrame frame_;
  int64_t period_ns_ = 0;
};

}  // namespace mimic::nodes
