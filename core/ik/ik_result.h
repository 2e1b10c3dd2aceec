#pragma once
/// What goes into and comes out of the per-frame motion estimator (paper Section 6, Eq. 9-10).
/// Plain, fixed-capacity types: copying an IkResult never allocates.

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/kinematics/twist.h"

namespace mimic {

/// Upper bound on the number of joints of a model the estimator accepts (DB has 30).
inline constexpr int kIkMaxJoints = 32;

/// A set of model joints: bit j for joint j (kIkMaxJoints <= 32).
using JointMask = std::uint32_t;

/// Joint angles in the model's joint order (rad), stored inline (no heap).
using IkJointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kIkMaxJoints, 1>;

/// Identifies one marker frame; passed through to the result unchanged.
struct IkFrameInfo {
  std::int64_t frame = 0;       ///< source frame index (sequence number); gaps are detected on it
  double time = 0.0;            ///< the frame's sampling instant t_k (s, trial time)
  std::int64_t capture_ns = 0;  ///< capture stamp (CLOCK_MONOTONIC ns), passed through
  std::int64_t publish_ns = 0;  ///< publish stamp (ns), passed through
  std::int64_t receive_ns = 0;  ///< receive stamp (ns), passed through
};

/// How a frame's estimate came about.
enum class IkStatus {
  kOk,             ///< warm-started from the previous frame and converged
  kReinitialised,  ///< started from the Section 6 first-frame initialiser, then refined
  kHeld,           ///< skipped (too few valid markers): the previous estimate is repeated
  kFailed,         ///< no usable estimate: nothing to hold, or the residual stayed above the limit
};

/// Why the initialiser ran (kNone when the frame was warm-started).
enum class IkReinitReason {
  kNone,
  kFirstFrame,  ///< no previous estimate (first frame, after Reset or after a failed frame)
  kGap,         ///< more than IkOptions::max_gap_frames source frames since the last solved frame
  kResidual,    ///< the warm-started residual was too large or jumped (a diverged solution)
};

/// The estimate for one frame. For a held or failed frame the pose is the last accepted estimate
/// (zero if there is none); a failed frame reports the residuals of the solution it rejected.
struct IkResult {
  IkFrameInfo source;  ///< the input frame's index and stamps
  IkStatus status = IkStatus::kFailed;
  IkReinitReason reinit_reason = IkReinitReason::kNone;

  /// Root pose g(r, d) of Eq. 3: the body frame B (torso) in the world.
  Eigen::Vector3d r_world_B = Eigen::Vector3d::Zero();  ///< rotation vector, |r| <= pi (rad)
  Eigen::Vector3d p_world_B = Eigen::Vector3d::Zero();  ///< position d (m)
  /// All joint angles in the model's order (rad); joints motion capture does not drive stay 0.
  IkJointVector theta;

  /// Marker residuals |h_i - y_i| over the markers used (m); NaN when the frame was not solved.
  double median_residual = 0.0;
  double rms_residual = 0.0;
  double max_residual = 0.0;

  int iterations = 0;        ///< solver iterations this frame (all solves: warm, re-initialised)
  double solve_time = 0.0;   ///< wall time spent in Estimate() (s)
  int markers_used = 0;      ///< valid markers that entered the solve
  int markers_missing = 0;   ///< markers with a NaN or infinite coordinate (not seen)
  int markers_absurd = 0;    ///< markers with a coordinate beyond IkOptions::absurd_coordinate
  /// Joints whose angle jumped between the previous solved frame and this one (more than
  /// FlipOptions::angle_jump), and of those the ones that flipped: a jump the markers do not show
  /// (flip_detector.h). 0 for held and failed frames.
  JointMask jumped = 0;
  JointMask flipped = 0;

  /// g(r, d) as a transform.
  Eigen::Isometry3d X_world_B() const { return PoseFromVectors(r_world_B, p_world_B); }
};

/// Counters over all frames since construction or Reset().
struct IkStats {
  std::int64_t frames = 0;
  std::int64_t ok = 0;
  std::int64_t reinitialised = 0;
  std::int64_t held = 0;   ///< frames skipped for too few valid markers
  std::int64_t failed = 0;
  std::int64_t reinit_first_frame = 0;
  std::int64_t reinit_gap = 0;
  std::int64_t reinit_residual = 0;  ///< frames where a jump in the residual triggered the initialiser
  std::int64_t markers_missing = 0;  ///< marker-frames with a NaN or infinite coordinate
  std::int64_t markers_absurd = 0;   ///< marker-frames with an absurd coordinate
  std::int64_t jumps = 0;               ///< solved frames in which some joint jumped (IkResult::jumped)
  std::int64_t flips = 0;               ///< solved frames in which some joint flipped (IkResult::flipped)
  std::int64_t flips_reinitialised = 0; ///< of those, frames that were re-initialised (kReinitialised)
};

}  // namespace mimic
