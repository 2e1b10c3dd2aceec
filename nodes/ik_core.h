#pragma once
/// The ik node's work without DDS: a mimic/markers frame in, a mimic/body_pose out, through the
/// per-frame motion estimator (core/ik, paper Section 6).
///
/// Marker order: a frame lists markers in the order of the mimic/model message that the replayer
/// publishes. Until one arrives the frame order is taken to be the model file's; when it arrives,
/// frame marker i is matched to the model marker of the same name (names the model lacks are
/// ignored, model markers the stream lacks count as missing).

#include <cstdint>
#include <string>
#include <vector>

#include "core/ik/motion_estimator.h"
#include "core/model/performer_model.h"
#include "idl/body_pose.h"
#include "idl/marker_frame.h"
#include "idl/performer_model.h"

namespace mimic::nodes {

class IkNodeCore {
 public:
  /// Builds the estimator for `model`'s markers. Throws IkConfigError naming the field.
  IkNodeCore(const PerformerModel& model, const IkOptions& options);

  /// Takes the marker order of a mimic/model message; returns how many of its markers the model has.
  int SetStreamOrder(const mimic_msgs::msg::PerformerModel& stream_model);

  /// Solves `frame` and fills `pose` (seq, source_seq, stamps through ik_done_ns, root pose, all
  /// joint angles, residuals, iterations, solve time, status). `ik_start_ns` is when the frame was
  /// taken; `now_ns` is read after the solve by the caller through `clock`. Allocates nothing.
  /// Frames with NaN, infinite or absurd coordinates (or BAD_FLOAT) have those markers dropped and
  /// counted; frames with too few markers are held (POSE_HELD).
  template <class Clock>
  void Solve(const mimic_msgs::msg::MarkerFrame& frame, int64_t ik_start_ns, uint64_t pose_seq,
             uint64_t frames_dropped, Clock clock, mimic_msgs::msg::BodyPose& pose) {
    Load(frame);
    const IkResult& r = estimator_.Estimate(Info(frame), y_, offsets_);
    Fill(frame, r, ik_start_ns, pose_seq, frames_dropped, pose);
    pose.stamps().ik_done_ns(clock());
  }

  const IkStats& stats() const { return estimator_.stats(); }
  const IkResult& last() const { return last_; }
  int num_markers() const { return static_cast<int>(y_.cols()); }
  /// Markers of frames so far with a non-finite, BAD_FLOAT or absurd coordinate.
  uint64_t bad_coordinates() const { return bad_coordinates_; }

 private:
  void Load(const mimic_msgs::msg::MarkerFrame& frame);
  IkFrameInfo Info(const mimic_msgs::msg::MarkerFrame& frame) const;
  void Fill(const mimic_msgs::msg::MarkerFrame& frame, const IkResult& r, int64_t ik_start_ns, uint64_t pose_seq,
            uint64_t frames_dropped, mimic_msgs::msg::BodyPose& pose);

  PerformerModel model_;
  MotionEstimator estimator_;
  std::vector<int> stream_to_model_;   // (128) frame marker index -> model marker index, -1: none
  Eigen::Matrix3Xd y_;                 // (3 x model markers) this frame's positions, NaN missing
  std::vector<double> offsets_;        // (model markers) strobe offsets, s
  IkResult last_;
  uint64_t bad_coordinates_ = 0;
};

}  // namespace mimic::nodes
