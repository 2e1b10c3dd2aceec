#pragma once
/// Per-frame human motion estimation from marker data (paper Section 6): for every frame, the root
/// pose g(r, d) of the body frame B and the joint angles that minimise Eq. 9 within the bounds of
/// Eq. 10, warm-started from the previous frame.
///
/// Per frame (Estimate):
/// 1. Markers: a marker with a NaN or infinite coordinate is missing; one with a coordinate beyond
///    IkOptions::absurd_coordinate is absurd and dropped too; both are counted. A frame with fewer
///    than IkOptions::min_markers valid markers is skipped: status kHeld, the previous estimate
///    repeated (kFailed if there is none).
/// 2. Strobe offsets (optional): OPTOTRAK samples marker i of frame k at t_k + delta_i, not at t_k.
///    Model: over one frame interval every marker moves at constant velocity, and the measurement
///    is moved back to the frame instant, y_i <- y_i - delta_i v_i. The velocity is measured, not
///    estimated: v_i = (y_i(k) - y_i(k-1)) / (t_k - t_(k-1)), the difference of the marker's own
///    raw samples, both taken at the same phase delta_i. Only a marker not seen in frame k-1 uses
///    the velocity of its model position between the two previous solutions. (Taking every
///    velocity from the previous solutions feeds each frame's error into the next through the
///    correction; with delta_i up to 0.9 frame periods that loop is unstable: on the strobe trial
///    of motion_estimator_test.cc the joint error grew to 15 deg within 13 frames.) Applied only
///    when frame k directly follows k-1.
/// 3. Occlusion: missing markers drop out of Eq. 9. An estimated joint that no valid marker
///    observes (every part it moves is hidden) gets the weak prior residual
///    prior_stiffness * (theta - theta_previous), so it keeps its previous angle (0 if there is
///    none) and the problem stays well posed; joints that any visible marker observes get no prior.
/// 4. Solve: warm start from the previous solution, moved on at constant velocity when the two
///    previous frames were solved in a row (IkOptions::extrapolate_warm_start): the start is then
///    off by the acceleration term only, so the solve usually converges one iteration sooner. The
///    Section 6 initialiser (pose_initializer.h) is used instead on the first frame, after more
///    than IkOptions::max_gap_frames source frames
///    without a solved frame (or when the frame index goes backwards), and after a failed frame. A
///    warm-started solution whose RMS residual exceeds IkOptions::max_rms_residual, or jumps above
///    residual_jump_ratio times its running average (and residual_jump_floor), is also
///    re-initialised; of the two solutions the one with the lower cost is kept, so a diverged
///    solution is not propagated. A solution still above max_rms_residual fails (kFailed) and the
///    next frame starts from the initialiser again.
///    Near the gimbal lock of a 3-axis joint (DB's shoulder at 90 deg abduction) both solves carry
///    the continuity prior of continuity_prior.h toward the previous frame, and the initialiser's
///    angles of such a joint are re-split nearest the previous frame (on a first frame, nearest
///    DB's zero angles) before they are refined: of the near-equivalent solutions, the nearest.
///    The prior's hold fades in time (IkOptions::singularity_release_time), carried from one
///    accepted frame to the next (none across a gap or a re-initialisation), so that a split held
///    while the arm rests at the lock is let go over several frames when it leaves the lock.
///    Every observed joint also gets the random-walk prior (rms / IkOptions::continuity_step)
///    (theta - theta_previous), rms the running RMS residual: where a poorly fitting model leaves a
///    flat valley (e.g. waist roll against the hip abductions of a turned-out stance), the solution
///    moves along it by steps, not by a jump; with a good fit (rms of the noise) it costs nothing.
///    After a gap or failed frames the previous estimate is not the previous frame's: the solve with
///    that prior is taken again without it (kept when the markers fit it no worse), so joints that
///    moved while their markers were hidden land where the markers put them at once instead of
///    creeping there over the next frames.
/// 5. The root rotation vector is wrapped to |r| <= pi after every solve.
/// 6. Flips (flip_detector.h): every solved frame is compared with the previous solved frame;
///    IkResult::flipped names the joints that jumped while their markers stayed, IkStats::flips
///    counts the frames, flips_reinitialised those of them that were re-initialised.
///
/// Solver (IkOptions::solver): ceres::TinySolver with projected bounds (tiny_frame_solver.h), chosen
/// by measurement (tests/bench/ik_benchmark.cc: DB's model, 46 markers, 120 Hz, 0.2 mm noise, 5 %
/// occlusion, warm-started, Release, this 2-core machine busy with other builds, load average 5-8;
/// run SCHED_FIFO, as the nodes can, so that the p99 is the solve's and not the scheduler's):
///   TinySolver,   human limits: median 65 us, p99 134 us; iterations 2 / 2.01 (median / mean),
///                 against the paper's 7 / 10 with lsqnonlin; no heap allocation;
///   ceres::Solve, human limits: median 160 us, p99 293 us; iterations 2 / 2.01; about 290 heap
///                 allocations per frame (operator new and malloc, inside ceres::Solve);
///   with DB's limits (active bounds): TinySolver median 76 us, p99 405 us, 2 / 3.2 iterations;
///                 ceres::Solve median 922 us, p99 3.9 ms, 5 / 9.3 iterations, and a higher cost
///                 (RMS residual 16.1 against 14.9 mm): its projected step stalls on active bounds,
///                 while TinySolver meets the bounded optimality conditions (frame_solver_test.cc);
///   cold start (initialiser + solve): TinySolver median 103 us, ceres::Solve 210 us.
/// Under normal scheduling on the busy machine the medians are the same and the p99 is one
/// scheduler tick (about 4.2 ms) for both. Both solvers reach the same solution where no bound is
/// active. The dense normal equations J^T J in TinySolver take half of its time.
///
/// Built once per model and marker list; Estimate() allocates nothing on the TinySolver path
/// (tests/core/ik/ik_allocation_test.cc counts it over 1,000 frames).

#include <limits>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/ik/continuity_prior.h"
#include "core/ik/flip_detector.h"
#include "core/ik/frame_solver.h"
#include "core/ik/ik_options.h"
#include "core/ik/ik_result.h"
#include "core/ik/marker_residual.h"
#include "core/ik/pose_initializer.h"
#include "core/kinematics/forward_kinematics.h"

namespace mimic {

class MotionEstimator {
 public:
  /// Copies `model` and `markers` (num_markers; a marker is a BodyPoint: link and zero-configuration
  /// position in B). Throws IkConfigError naming the field for invalid options or markers.
  MotionEstimator(const KinematicModel& model, std::span<const BodyPoint> markers,
                  const IkOptions& options = {});
  MotionEstimator(MotionEstimator&&) noexcept = default;
  MotionEstimator& operator=(MotionEstimator&&) noexcept = default;
  MotionEstimator(const MotionEstimator&) = delete;
  MotionEstimator& operator=(const MotionEstimator&) = delete;

  /// Estimates one frame. `p_world_markers` (3 x num_markers, metres, world frame) holds the
  /// measured markers, NaN where not seen; `strobe_offsets` (num_markers, seconds, or empty) each
  /// marker's sampling instant relative to info.time, used when IkOptions::strobe_correction is set.
  /// The result stays valid until the next call. Throws std::invalid_argument if a size is wrong.
  const IkResult& Estimate(const IkFrameInfo& info, const Eigen::Ref<const Eigen::Matrix3Xd>& p_world_markers,
                           std::span<const double> strobe_offsets = {});

  /// Forgets the previous frames and the counters: the next frame is a first frame.
  void Reset();

  const IkStats& stats() const { return stats_; }
  const IkOptions& options() const { return options_; }
  const KinematicModel& model() const { return *model_; }
  int num_markers() const { return residual_->num_markers(); }
  /// The joints the solver estimates (model indices, in order); the others are held at 0.
  int num_estimated_joints() const { return residual_->num_estimated(); }
  int EstimatedJoint(int e) const { return residual_->EstimatedJoint(e); }

 private:
  // RMS, median and max of the used markers' residuals at x; returns the RMS
  double ResidualStatistics(const std::vector<double>& x, double* median, double* max);
  // x_ <- the two previous solutions extrapolated to `time` at constant velocity
  void Extrapolate(double time);
  // fills result_ from x_ (or from the previous estimate for a held frame)
  void WritePose(const std::vector<double>& x);

  std::unique_ptr<const KinematicModel> model_;
  IkOptions options_;
  std::unique_ptr<MarkerResidual> residual_;
  std::unique_ptr<FrameSolver> solver_;
  std::unique_ptr<PoseInitializer> initializer_;
  std::unique_ptr<ContinuityPrior> continuity_;
  std::unique_ptr<FlipDetector> flips_;

  // per-frame buffers, sized once
  std::vector<int> used_;            // (num_markers) valid markers of the frame
  Eigen::Matrix3Xd y_world_;         // (3 x num_markers) measured (strobe-corrected) positions
  std::vector<double> x_;            // (num_unknowns) this frame's solution
  std::vector<double> x_previous_;   // (num_unknowns) last accepted solution
  std::vector<double> x_before_;     // (num_unknowns) the accepted solution before it
  std::vector<double> x_warm_;       // (num_unknowns) warm-started solution kept for comparison
  std::vector<double> x_default_;    // (num_unknowns) initialiser defaults
  std::vector<double> x_reference_;  // (num_unknowns) first frame: the continuity prior's reference
  std::vector<double> errors_;       // (num_markers) marker residuals
  Eigen::Matrix3Xd y_raw_;           // (3 x num_markers) the previous frame's valid measurements, NaN elsewhere
  Eigen::Matrix3Xd p_model_1_, p_model_2_;  // (3 x num_markers) model markers at the last two solved frames

  // state across frames
  bool has_estimate_ = false;     // x_previous_ holds an accepted solution
  bool force_init_ = false;       // the last solve failed
  std::int64_t last_solved_frame_ = 0;
  std::int64_t raw_frame_ = std::numeric_limits<std::int64_t>::min();  // index of y_raw_'s frame
  double raw_time_ = 0.0;         // its time
  int history_ = 0;               // consecutive solved frames in p_model_1_/2_ (0..2)
  double t_1_ = 0.0, t_2_ = 0.0;  // their times
  double rms_average_ = 0.0;      // running average of the RMS residual of solved frames

  IkResult result_;
  IkStats stats_;
};

}  // namespace mimic
