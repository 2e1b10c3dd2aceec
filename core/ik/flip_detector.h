#pragma once
/// Flips of an estimated joint trajectory: a jump of a joint angle between two consecutive estimates
/// that the markers do not show. Near a singularity of DB's structure (the shoulder's gimbal lock at
/// 90 deg abduction, DESIGN section 10) many angle sets give almost the same markers, and an IK that
/// hops between them makes the robot jump while the performer stands still.
///
/// Definition: joint j flips at frame k when |theta_j(k) - theta_j(k-1)| > FlipOptions::angle_jump
/// while no measured marker of the parts j moves (the markers beyond j in the torso-rooted tree),
/// seen in both frames, travelled more than FlipOptions::marker_travel (world frame). A joint none of
/// whose markers is seen in both frames is not judged. Frame k-1 is the previous estimate the
/// detector was given (the previous solved frame). A fast strike moves its markers: it is no flip.
///
/// The motion estimator runs one detector over its own estimates (IkResult::flipped, IkStats::flips);
/// it can also judge any trajectory given with its markers. Sized once; Update() allocates nothing.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/ik/ik_options.h"
#include "core/ik/ik_result.h"
#include "core/kinematics/forward_kinematics.h"

namespace mimic {

/// What FlipDetector::Update found between two consecutive estimates.
struct FlipVerdict {
  JointMask jumped = 0;   ///< joints whose angle changed by more than FlipOptions::angle_jump
  JointMask flipped = 0;  ///< of those, the ones whose markers stayed (flips)
};

class FlipDetector {
 public:
  /// `markers` (num_markers) are the model's marker points, in the order of the measurements given
  /// to Update. Throws IkConfigError for more than kIkMaxJoints joints, a marker on a link the model
  /// does not have, or invalid thresholds.
  FlipDetector(const KinematicModel& model, std::span<const BodyPoint> markers, const FlipOptions& options = {});

  /// Judges the estimate `theta` (num_joints, rad) of a frame against the previous one given, with
  /// the frame's measured markers `y_world` (3 x num_markers, m; a column with a non-finite entry
  /// is not seen). Returns the joints that jumped and flipped (none for the first frame after
  /// construction or Reset), and remembers this frame as the previous one. Throws
  /// std::invalid_argument if a size is wrong.
  FlipVerdict Update(const Eigen::Ref<const Eigen::VectorXd>& theta, const Eigen::Ref<const Eigen::Matrix3Xd>& y_world);

  /// Forgets the previous frame.
  void Reset() { has_previous_ = false; }

  /// The markers (indices) that joint j moves.
  const std::vector<int>& MarkersMovedBy(int j) const { return moved_markers_[j]; }
  const FlipOptions& options() const { return options_; }

 private:
  FlipOptions options_;
  int num_joints_ = 0;
  std::vector<std::vector<int>> moved_markers_;  // (num_joints) markers beyond each joint
  Eigen::VectorXd theta_previous_;               // (num_joints)
  Eigen::Matrix3Xd y_previous_;                  // (3 x num_markers)
  std::vector<double> travel_;                   // (num_markers) scratch: distance moved, NaN unseen
  bool has_previous_ = false;
};

/// Names of the joints in `mask` ("l_shoulder_flex l_shoulder_rot"), for reports.
std::string FlippedJointNames(const KinematicModel& model, JointMask mask);

}  // namespace mimic
