#pragma once
/// The marker error of a posture (DESIGN section 10): the performer model's markers (Eq. 3) placed
/// by a root pose g(r, d) and a set of joint angles (the robot's), against the measured markers.
/// With the ik's root pose of a frame and DB's measured angles at that frame's capture instant, it
/// says in millimetres how far the robot's posture is from what the performer did.
///
/// Model / workspace split (STYLE.md): built once per model; Median() allocates nothing.

#include <vector>

#include <Eigen/Core>

#include "core/fidelity/joint_series.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/model/performer_model.h"

namespace mimic {

class PostureMarkerError {
 public:
  /// Takes the kinematics and markers of `model` (copied: `model` need not outlive this object).
  explicit PostureMarkerError(const PerformerModel& model);

  int num_markers() const { return static_cast<int>(points_.size()); }
  int num_joints() const { return model_.num_joints(); }

  /// The median over the measured markers of |h_i(r, d, theta) - y_i| (m): `r_world_B`, `p_world_B`
  /// the root pose (rotation vector, rad; position, m), `theta` (num_joints, rad, model order),
  /// `y_world` (3 x num_markers, model marker order, m) with a non-finite column for a marker not
  /// seen. NaN when no marker was seen. Throws FidelityError for wrong sizes.
  double Median(const Eigen::Vector3d& r_world_B, const Eigen::Vector3d& p_world_B,
                const Eigen::Ref<const Eigen::VectorXd>& theta, const Eigen::Ref<const Eigen::Matrix3Xd>& y_world);

 private:
  KinematicModel model_;
  std::vector<BodyPoint> points_;  // (num_markers)
  KinematicsWorkspace ws_;
  std::vector<double> errors_;     // (num_markers) scratch
};

/// One measured frame with the ik's estimate of it.
struct PoseFrame {
  int64_t capture_ns = 0;                                ///< the frame's capture instant (CLOCK_MONOTONIC)
  Eigen::Vector3d r_world_B = Eigen::Vector3d::Zero();  ///< the ik's root rotation vector (rad)
  Eigen::Vector3d p_world_B = Eigen::Vector3d::Zero();  ///< the ik's root position (m)
  double ik_residual_median = 0.0;                       ///< the ik's own median marker residual (m)
  Eigen::Matrix3Xd y_world;  ///< (3 x num_markers) measured markers, model order, non-finite: not seen
};

/// The marker error of the robot's posture over a take.
struct MarkerErrorFigures {
  int frames = 0;                       ///< frames with a robot posture and a marker seen
  double median = 0.0, p95 = 0.0, max = 0.0;  ///< of the per-frame medians (m)
  double ik_median = 0.0;               ///< median over the same frames of the ik's own residual (m)
  std::vector<int64_t> t_ns;            ///< (frames) capture instants
  std::vector<double> per_frame;        ///< (frames) per-frame medians (m)
};

/// For every frame: the robot's angles at capture_ns + lag (the robot series interpolated linearly;
/// frames outside it skipped) with the ik's root pose, against the frame's markers (Median above).
/// `frames` in any order. Throws FidelityError when the robot series has other than the model's
/// number of joints or a frame's markers are not the model's.
MarkerErrorFigures PostureMarkerErrors(const PerformerModel& model, std::vector<PoseFrame> frames,
                                       const JointSeries& robot, double lag);

}  // namespace mimic
