#pragma once
/// Options of the per-frame motion estimator (paper Section 6): every field documented here and
/// validated in one place (IkOptions::Validate). Units: metres, radians, seconds.

#include <span>
#include <stdexcept>
#include <vector>

namespace mimic {

/// Thresholds of a flip (flip_detector.h): a jump of a joint angle between consecutive estimates
/// that the markers do not show.
struct FlipOptions {
  /// A joint-angle change between consecutive estimates above this is a jump (rad). 0.25 rad a
  /// frame is 30 rad/s at 120 Hz, beyond DB's velocity limits. > 0.
  double angle_jump = 0.25;
  /// A jump is a flip when no marker of the parts the joint moves travelled more than this (m). > 0.
  double marker_travel = 0.02;
};

/// Which box bounds Eq. 10 uses for the estimated joint angles.
enum class IkBounds {
  kHuman,  ///< the performer's range of motion (Joint::human_lower / human_upper)
  kDb,     ///< DB's own, stricter limits (Joint::lower / upper): the robot sees only feasible postures
};

/// Which nonlinear least-squares solver runs the per-frame problem.
enum class IkSolver {
  kTiny,   ///< ceres::TinySolver (dense Levenberg-Marquardt, allocation-free), bounds by projection
  kCeres,  ///< ceres::Solve over one CostFunction, problem built once, bounds by SetParameter*Bound
};

/// Thrown by IkOptions::Validate and the estimator's constructor; the message names the field.
class IkConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct IkOptions {
  /// Bounds of Eq. 10: human limits (default) or DB's limits (Section 6).
  IkBounds bounds = IkBounds::kHuman;
  /// The per-frame solver; see motion_estimator.h for the measurements behind the default.
  IkSolver solver = IkSolver::kTiny;

  /// Warm start from the previous frame's solution moved on at constant velocity (from the two
  /// previous solved frames, the root rotation on SO(3)) instead of the previous solution itself.
  bool extrapolate_warm_start = true;
  /// Levenberg-Marquardt iterations allowed per solve (>= 2).
  int max_iterations = 50;
  /// Stop when an accepted step lowers the cost by less than this fraction of the current cost
  /// (Ceres) or of the previous frame's final cost (TinySolver, whose test is absolute). In (0, 1).
  /// The step that meets the test is kept, and what it leaves is of its order: at 1e-3 the cost is
  /// within 0.1 % of its minimum, far below the noise's share (measured: joint angles unchanged to
  /// 1e-4 deg against 1e-6, one solver iteration less per frame).
  double function_tolerance = 1e-3;
  /// Stop when the step is shorter than this times (|x| + this). In (0, 1).
  double parameter_tolerance = 1e-8;
  /// TinySolver only: how many times a solve restarts from the projected point after a coordinate
  /// hit a bound (the bound-handling scheme of tiny_ik_solver.h). >= 0.
  int max_bound_restarts = 4;

  /// Per-marker weights w_i >= 0 of the cost sum_i w_i |h_i - y_i|^2; empty means all 1. When not
  /// empty it must have one entry per marker.
  std::vector<double> marker_weights;
  /// Weak prior, m/rad: a joint that no visible marker observes in a frame gets the residual
  /// prior_stiffness * (theta - theta_previous), so it keeps its previous angle. > 0.
  double prior_stiffness = 0.01;

  /// Continuity prior at singular joints (continuity_prior.h, DESIGN section 10): near the gimbal
  /// lock of a 3-axis joint (DB's shoulder at 90 deg abduction), where markers cannot tell apart the
  /// angle sets that turn the part the same way, the solve adds the residual s (v . (theta -
  /// theta_previous)) along the lock's null direction v, s^2 = singularity_damping * K *
  /// (epsilon^2 - sigma^2) while the smallest singular value sigma of the joint's axis matrix is
  /// below epsilon = singularity_conditioning, else 0 (K: the markers' squared distances from the
  /// joint centre, m^2): of the near-equivalent solutions, the one nearest the previous frame.
  /// Damping: a dimensionless gain >= 0 (1: the cost's curvature along v kept at that of sigma =
  /// epsilon; 0: off). Conditioning in (0, 1).
  double singularity_damping = 1.0;
  double singularity_conditioning = 0.2;
  /// The prior's hold of the split fades in time, not faster than exp(-dt / this) (s) from the
  /// previous accepted frame: a lag held at the lock is let go over about this long when the joint
  /// leaves it, not in one frame (continuity_prior.h). 0: the hold follows the conditioning alone.
  /// >= 0.
  double singularity_release_time = 0.05;
  /// Random-walk prior on every estimated joint (rad per frame, 0: off): each gets the residual
  /// (rms / continuity_step) (theta - theta_previous), rms the running RMS marker residual (m).
  /// With markers of noise rms, a step of this size costs as much as one marker off by the noise:
  /// a poorly fitting model's flat valleys are crossed slowly, not jumped. >= 0.
  double continuity_step = 0.25;

  /// What counts as a flip (flip_detector.h), counted in IkResult::flipped and IkStats::flips.
  FlipOptions flips;

  /// A coordinate whose magnitude exceeds this (m) is absurd: the marker counts as missing. > 0.
  double absurd_coordinate = 100.0;
  /// Frames with fewer valid markers than this are skipped (status held). >= 3.
  int min_markers = 10;

  /// Re-initialise (Section 6 first-frame method) when more than this many source frames passed
  /// since the last solved frame (skipped or dropped frames). >= 0.
  int max_gap_frames = 10;
  /// A solution whose RMS marker residual exceeds this (m) is diverged: it is re-initialised, and if
  /// the re-initialised solution exceeds it too the frame fails. > 0.
  double max_rms_residual = 0.05;
  /// Re-initialise also when the RMS residual jumps above residual_jump_ratio times its running
  /// average over recent solved frames, provided it is above residual_jump_floor (m). ratio > 1,
  /// floor > 0.
  double residual_jump_ratio = 4.0;
  double residual_jump_floor = 0.002;

  /// Correct for OPTOTRAK strobe offsets (each marker's own sampling instant within the frame, given
  /// per frame by the caller): the measurement is moved back to the frame instant along the marker's
  /// velocity predicted from the two previous solved frames. See motion_estimator.h.
  bool strobe_correction = false;

  /// Throws IkConfigError naming the first invalid field. `num_markers` checks marker_weights.
  void Validate(int num_markers) const;
};

}  // namespace mimic
