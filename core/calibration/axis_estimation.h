#pragma once
/// Joint-axis locations from a range-of-motion trial (paper Section 4).
///
/// Six chain problems (head, torso, left/right arm, left/right leg). In every frame the chain's
/// parent part (torso or pelvis) is placed by Arun's fit of its markers (Eigen::umeyama, no
/// scaling); the unknowns are the two free location coordinates of each of the chain's
/// mocap-driven axes (Eq. 8) and the chain's joint angles in every frame, bounded by the human
/// limits. Solved with Ceres: one residual block per visible marker per frame, analytic Jacobians
/// from the kinematics core computed once per evaluation point for all frames (an
/// EvaluationCallback), and a Schur solver that eliminates the per-frame angle blocks.
///
/// Global convergence. The chain problem is not convex: per-frame angles warm-started from the
/// starting axes (DB scaled to the performer) can settle in a wrong basin, most of all where a
/// shoulder passes its singularity (90 deg abduction). So the fit starts from
///   1. the paper's Section 6 on every frame: Arun's fit of each segment with 3 markers spread in a
///      plane and the analytic IK of the body axes between consecutive segments (body_axis_ik.h);
///      rotations depend on no axis location, so these angles do not inherit the starting error;
///   2. the axis locations those angles imply: with the angles held the markers are affine in the
///      axis locations, so this is a linear least-squares problem with one solution (frames where
///      a decomposition is near its gimbal lock, or a segment cannot be posed, are left out);
///   3. every frame's angles refitted with those axes, from the analytic angles or the previous
///      frame's, whichever fits better;
/// and then solves for axes and angles together. The marker noise is estimated from the residuals
/// of the parent part's rigid fits (noise_rms). Wrong basin: a frame whose RMS exceeds
/// 4 noise_rms + 3 mm is re-solved from other starts (its neighbours', the analytic, the reference
/// pose, 0) and the problem solved again; a chain whose RMS still exceeds 3 noise_rms + 2 mm is
/// refitted from the starting axes with warm-started angles, and the fit with the lower objective (robust loss and prior included) kept. Each chain's
/// ChainReport::convergence says which happened: kConverged, kRestarted, or kNotConverged (its
/// RMS is still far above the noise; a warning says so too).
///
/// Which markers take part: wrist and eye axes are not estimated (not mocap-driven), so markers on
/// parts behind them (the hands) are left out of the chain problems, since a real wrist moves. The
/// shoulder markers sit on the acromion, which rides on the shoulder girdle when the arms are
/// raised: they are left out of the torso's Arun fit whenever 3 other torso markers are seen.
/// Each marker residual is scaled by sqrt of the marker's weight (LabelledMarkers::weights), so the
/// chain RMS reported is the weighted one (the plain RMS with unit weights).

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/calibration/zero_configuration.h"
#include "core/model/performer_model.h"

namespace ceres {
class CostFunction;
}

namespace mimic {

/// Options of the axis estimation, each validated by EstimateAxisLocations.
struct AxisEstimationOptions {
  /// Left and right axis locations mirror each other (one set of unknowns): the arms about B's x-z
  /// plane (midway between the shoulder markers); the legs' hips about the pelvis's mid-plane as
  /// its markers give it (PelvisMidPlane, anthropometry.h: it may be off B's, tilted or turned),
  /// and the rest of each leg as the other's relative to its hip, mirrored in B's y (the legs hang
  /// along B's -z at zero configuration).
  bool symmetric = false;
  double robust_loss = 0.0;          ///< > 0: Huber loss on each marker residual with this scale (m)
  int max_iterations = 100;          ///< Ceres iterations per chain problem
  int num_threads = 2;               ///< chain problems solved at once
  int frame_step = 1;                ///< use every n-th ROM frame
  double min_joint_range_deg = 5.0;  ///< a joint that moves less is reported (its axis is poorly determined)
  /// (deg) the angle bounds are the human limits widened by this much. A performer standing with
  /// knees and elbows straight sits exactly on their 0 limit; with bounds there, most frames of a
  /// ROM trial would have active bounds and the solver would crawl.
  double limit_margin_deg = 5.0;
  double min_chain_motion = 0.01;    ///< (m) a chain whose markers move less relative to its parent never moved
  /// (m) weak prior of each axis coordinate toward its starting value (DB scaled to the performer),
  /// as a Gaussian of this sigma against marker residuals of sigma `marker_sigma`: residual
  /// (a - a0) * marker_sigma / axis_prior_sigma. It settles axes the trial barely excites and is
  /// negligible for well-excited ones (thousands of marker residuals against one prior term);
  /// 0 turns it off.
  double axis_prior_sigma = 0.05;
  /// (m) the marker noise the prior is weighed against; 0: the RMS marker residual after the
  /// initialisation (steps 1-3 below), so the prior counts for more where the markers fit worse
  /// (soft tissue in real trials) and for almost nothing on clean data.
  double marker_sigma = 0.0;
  /// Chains (ChainName) whose parent's rotation in each frame is estimated with the chain: a
  /// correction of Arun's fit about the parent markers' centroid, with the parent markers'
  /// residuals in the problem, rather than Arun's fit held exact. Held, the parent's marker noise
  /// turns the parent about that centroid in every frame; the chain's angles absorb the turn, which
  /// a fixed axis cannot, and the axes are pulled toward the centroid (errors in variables). Measured
  /// on a random performer (seed 31) with 1 mm of noise on the parent's markers alone, the mean axis
  /// error over 3 draws held / estimated: waist (torso chain, its pelvis 0.5 m below the torso's
  /// markers) 2.2 / 0.5 mm, hips (legs, a 3-marker pelvis) 0.6 / < 0.25 mm, arms 0.3 mm and head
  /// < 0.25 mm held, whose range of motion dwarfs the parent's noise. The estimate adds 3 unknowns
  /// per frame: all six chains cost 1.6 times the calibration's CPU time, these three 1.2-1.4 times.
  /// A chain whose RMS is more than 1.25 times what its parent's noise alone would give it (soft
  /// tissue on real limbs) is solved again with the parent's markers weighed up by that ratio, so
  /// that the correction follows the parent's noise, not the chain's skin motion.
  std::vector<std::string> parent_correction = {"torso", "left_leg", "right_leg"};
  /// Joints (model names) whose axis location is not estimated: kept where the model has it.
  std::vector<std::string> held_joints;
  std::function<void(const std::string&)> progress;  ///< called with a line per chain as it finishes
};

/// What the estimation reports.
struct AxisEstimationResult {
  std::map<std::string, ChainReport> chains;  ///< by ChainName (symmetric pairs report both); convergence: the verdict
  std::vector<std::string> warnings;
  std::string summary;                         ///< one line per problem: iterations, cost, time
};

/// Estimates the axis locations of `model`'s mocap joints from frames [first, last] (0-based, inclusive)
/// of `rom`, whose markers are `markers` (the same set as the zero trial's). The model's current
/// axis locations are the starting point (and the weak prior's centre); the result is written into
/// `model`. theta_ref is the reference pose of the zero trial (its waist angles must be 0). Throws
/// CalibrationError naming the trial, chain or joint: a chain that never moves, or a joint that
/// moves less than 1 deg (the message names the motion the trial lacks: "shoulder abduction of the
/// left_arm"; its axes are unobservable), too few usable frames, bad options.
AxisEstimationResult EstimateAxisLocations(KinematicModel& model, const ZeroConfiguration& zero,
                                           const LabelledMarkers& markers, const Eigen::VectorXd& theta_ref,
                                           const MarkerTrial& rom, int first, int last,
                                           const AxisEstimationOptions& options = {});


namespace detail {

/// One chain problem of EstimateAxisLocations with its residual blocks exposed, for checking their
/// analytic Jacobians against numeric ones (tests/core/calibration/axis_estimation_test.cc); not for
/// calibrating. The problem is built as EstimateAxisLocations builds it for `chain` (its sides, the
/// markers taking part, the parent correction as options.parent_correction names it; with
/// options.symmetric a left arm or leg is the pair, the right side mirrored onto the left's
/// parameters) and its frames are collected from frames [first, last] of `rom` every
/// options.frame_step, before any fit. Parameters: per frame the angles (n mocap joints, rad,
/// frame_joints order), then with the parent correction its rotation vector (3, rad, world); the
/// axis parameters, 2 per joint (Eq. 8, m, B), the first side's. They start at 0 and at the
/// model's axis locations. Each block's cost function puts the parameters it is given into the
/// problem and evaluates every frame there, as the solver's EvaluationCallback does at each
/// evaluation point, then returns what the block reads from the caches, as the solver sees it.
/// The blocks refer to this object, which must outlive them. Throws CalibrationError as
/// EstimateAxisLocations does for a side that cannot be fitted, std::invalid_argument for a right
/// chain with options.symmetric (the pair is named by its left chain).
class ChainProblemBlocks {
 public:
  ChainProblemBlocks(const KinematicModel& model, const ZeroConfiguration& zero, const LabelledMarkers& markers,
                     const Eigen::VectorXd& theta_ref, const MarkerTrial& rom, int first, int last, Chain chain,
                     const AxisEstimationOptions& options);
  ~ChainProblemBlocks();

  int num_frames() const;                          ///< frames collected, all sides
  Chain frame_chain(int f) const;                  ///< the side of frame f
  std::vector<std::string> frame_joints(int f) const;  ///< its mocap joints, in the order of the angles
  bool parent_correction() const;                  ///< whether the parent's rotation is estimated
  int frame_size() const;                          ///< a frame's parameters: n angles (+ 3)
  int axis_size() const;                           ///< the axis parameters: 2 n
  int num_markers(int f) const;                    ///< frame f's marker residual blocks (its visible markers)
  int num_parent_markers(int f) const;             ///< frame f's parent markers seen
  std::vector<double> axis_parameters() const;     ///< the values the problem holds
  /// Puts frame f's parameters and the axis parameters into the problem (FrameAnglesBlock uses them).
  void SetParameters(int f, const std::vector<double>& frame, const std::vector<double>& axis);

  /// The residual of frame f's m-th visible marker (3): parameter blocks the frame's and the axes'.
  std::unique_ptr<ceres::CostFunction> MarkerBlock(int f, int m);
  /// The residuals of frame f's parent markers (3 each) against its parent correction: parameter
  /// block the frame's. nullptr without the parent correction.
  std::unique_ptr<ceres::CostFunction> ParentBlock(int f);
  /// Frame f's marker residuals as the per-frame refit with the axes held (TinySolver) sees them: in
  /// its variables phi (n), theta = mid + half sin(phi) between the widened limits, with the axes
  /// and frame f's parent correction the problem holds.
  std::unique_ptr<ceres::CostFunction> FrameAnglesBlock(int f);
  /// The weak prior of the axis parameters: (a - a0) / sigma.
  static std::unique_ptr<ceres::CostFunction> AxisPriorBlock(std::vector<double> a0, double sigma);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace detail

}  // namespace mimic
