#pragma once
/// Zero configuration (paper Section 3, Eq. 4-7), generalised to a known reference pose
/// (DESIGN section 5): the body frame B from the shoulder markers and the vertical, the part frames
/// from marker centroids, and the local coordinates of every marker.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/capture/marker_trial.h"
#include "core/kinematics/body_part.h"
#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// The trial's columns for the model's markers: marker i is named names[i], is attached to parts[i]
/// and is column columns[i] of the trial (-1: the trial lacks it).
struct LabelledMarkers {
  std::vector<std::string> names;
  std::vector<BodyPart> parts;
  std::vector<int> columns;
  int left_shoulder = -1;   ///< index (into names) of the left shoulder marker of Eq. 4-6
  int right_shoulder = -1;  ///< index of the right shoulder marker
  /// Weight w_i of each marker's residual in the chain fits (w |h - y|^2); empty: all 1.
  std::vector<double> weights;

  int size() const { return static_cast<int>(names.size()); }
  /// Marker i's weight.
  double weight(int i) const { return weights.empty() ? 1.0 : weights[i]; }
  /// Marker i's position in frame f of `trial`, NaN when missing.
  Eigen::Vector3d Position(const MarkerTrial& trial, int f, int i) const {
    return columns[i] < 0 ? Eigen::Vector3d::Constant(kMissing) : Eigen::Vector3d(trial.frames[f].col(columns[i]));
  }
};

/// Thrown when calibration cannot proceed; the message names the trial, frames, marker, chain or
/// joint, and the problem.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A window of frames (0-based indices into the trial, inclusive).
struct FrameWindow {
  int first = 0;
  int last = -1;
  double mean_speed = 0.0;  ///< mean marker speed in the window (m/s)
  bool automatic = false;   ///< found by FindReferenceWindow rather than given
};

/// Finds the stillest window of at least `min_seconds` in which the performer holds the reference
/// pose: upright trunk, legs extended, and for the named poses the arms as the pose has them
/// (hanging for "zero", horizontal for "tpose", about 45 deg down for "apose"). A window that is
/// still but not in the pose (a crouch) is passed over. Throws CalibrationError naming the trial
/// and the pose when no window qualifies.
FrameWindow FindReferenceWindow(const MarkerTrial& trial, const LabelledMarkers& markers,
                                const std::string& pose_name, double min_seconds = 0.5);

/// Checks that frames [first, last] hold the reference pose (as FindReferenceWindow does); returns
/// an empty string when they do, else the reason ("the trunk leans 30 deg from vertical", ...).
std::string ReferencePoseProblem(const MarkerTrial& trial, const LabelledMarkers& markers, int first,
                                 int last, const std::string& pose_name);

/// The zero configuration measured in a reference trial.
struct ZeroConfiguration {
  Eigen::Isometry3d X_world_B = Eigen::Isometry3d::Identity();  ///< B in the trial's world
  std::vector<Eigen::Vector3d> p_ref_B;  ///< (markers) mean position in B in the reference pose
  std::vector<bool> seen;                ///< (markers) whether the marker was seen enough to use
  FrameWindow window;
  std::vector<std::string> warnings;
};

/// Eq. 4-6 over a window: B's y axis from the right to the left shoulder marker, z from the world
/// vertical made orthogonal to y, x = y x z, origin midway between the shoulder markers; and every
/// marker's mean position in B. The markers' shape comes from the frames aligned rigidly (Arun) to
/// a template (the middle frame, then the mean shape: generalised Procrustes), so sway does not
/// blur it; the shape is placed at the window's mean posture (the mean of the frames' rigid poses),
/// so B inherits no single frame's sway. Throws CalibrationError when a shoulder marker
/// is missing or the shoulders are not level within 20 deg.
ZeroConfiguration MeasureZeroConfiguration(const MarkerTrial& trial, const LabelledMarkers& markers,
                                           const FrameWindow& window);

/// Eq. 7 generalised: given the model's axes and the reference pose theta_ref, sets each body part's
/// zero-configuration frame G_x in `model` (origin: the part's markers' centroid carried back from
/// the reference pose, axes parallel to B) and returns every marker's local coordinates y_j.
/// With theta_ref = 0 this is the paper's Eq. 7.
std::vector<Eigen::Vector3d> SetPartFramesAndLocalCoordinates(KinematicModel& model,
                                                              const ZeroConfiguration& zero,
                                                              const LabelledMarkers& markers,
                                                              const Eigen::VectorXd& theta_ref);

/// The position of every marker in B at zero configuration: E(theta_ref)^-1 applied to its
/// position in the reference pose, with the model's current axes.
std::vector<Eigen::Vector3d> ZeroPositions(const KinematicModel& model, const ZeroConfiguration& zero,
                                           const LabelledMarkers& markers, const Eigen::VectorXd& theta_ref);

}  // namespace mimic
