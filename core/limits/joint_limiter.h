#pragma once
/// The limiter between motion capture and DB (DESIGN sections 1, 9 and 10): maps a stream of body
/// poses (30 joint angles in DB's order, KinematicModel::Db()) to DB's joint targets and velocities
/// inside DB's position, velocity and acceleration limits, as near the performer as those limits
/// let it be; holds the last command when the upstream goes silent, and ramps back without a jump
/// when it returns.
///
/// Each step makes the command (q', v') for one target sample, from the previous command (q, v),
/// over the sample's spacing dt. Two layers, per joint:
///   1. Tracking (what to aim for). The performer's motion over a short horizon (`horizon` s) is
///      known up to the newest sample and predicted beyond it from its recent past (a quadratic
///      fit over `prediction_window` s, extrapolated, see Predict). When that motion, clamped into
///      the position limits and continued from the current command, is within DB's velocity and
///      acceleration limits over the horizon, the command lands on the (clamped) target exactly (no
///      lag, no change). Otherwise a receding-horizon least-squares problem
///      picks DB's accelerations over the horizon (piecewise constant in blocks that grow along it)
///      nearest the performer, min sum_i (q_i - x_i)^2, with |u| <= a as bounds and the velocity
///      and position limits as stiff penalties; the first step of that plan is the wanted velocity.
///      It brakes where the performer is about to turn (as far as the recent past shows it) instead
///      of overshooting the turn and coming back, and cuts the corners that DB cannot follow.
///   2. Guarantees (what is allowed), whatever layer 1 wants:
///      - the target is clamped into [lower, upper];
///      - the velocity towards the target is capped so that DB can still brake at its
///        acceleration limit to the target's own velocity before reaching it (no overshoot of a
///        target that stops), and to rest before either position limit (whatever the lengths of
///        the later steps);
///      - then the velocity limit, then the acceleration limit |v' - v| <= a dt;
///      - q' = q + v' dt, and, as a last guard against rounding, into [lower, upper].
/// A jump (the first pose, a return after silence, a glitch) becomes a velocity- and
/// acceleration-limited ramp without overshoot.
///
/// Preview (`preview` s, 0 = live): the command is made for the sample that lies `preview` s
/// before the newest (a fixed number of samples, set when a run of samples starts), with the
/// samples after it known rather than predicted. The motion is then `preview` s late, and more
/// faithful. A run begins with `preview` s of samples that make no command (command_ready()
/// false); the samples still buffered when the upstream goes silent are not played.
///
/// Saturations: a step in which the command is not the target (layer 1 planned around a limit, or
/// layer 2 cut the step) counts one saturation for that joint, by kind: position (target outside
/// the limits, braking before a limit), velocity (the velocity limit reached or cut), acceleration
/// (the rest: the acceleration limit, braking, anticipation).
///
/// Time: targets carry their own sample instants (the capture stamps), which space the motion and
/// must increase (a sample not later than the previous one is rejected and counted); the silence
/// timeout and the hold cadence run on the caller's local clock. Both are CLOCK_MONOTONIC ns.
/// Nothing allocates after construction (tests/nodes/limiter_allocation_test.cc).

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// How the limiter sets the joints motion capture does not drive (paper Table 1).
enum class NonMocapRule {
  kZero,      ///< held at 0 (DB's zero: wrists straight, eyes looking ahead)
  kFromPose,  ///< taken from the body pose like the mocap joints (still limited)
};

struct JointLimiterConfig {
  NonMocapRule wrists = NonMocapRule::kZero;  ///< the 4 wrist joints
  NonMocapRule eyes = NonMocapRule::kZero;    ///< the 4 eye joints
  double timeout = 0.1;          ///< s of silence (no new target) before holding; also the largest
                                 ///< spacing of two targets still taken as one continuous motion
  double hold_period = 0.02;     ///< s between the held commands while holding
  double nominal_period = 1.0 / 120.0;  ///< s, the motion step when the spacing is unknown (the
                                        ///< first target, after a hold); then the last good spacing
  double preview = 0.0;          ///< s of look-ahead, [0, 1]: the command is for the target this long
                                 ///< before the newest (file comment); 0 = live, no added delay
  double horizon = 0.25;         ///< s over which layer 1 plans, [0, 1]; 0 = no planning (the
                                 ///< command lands on the target whenever layer 2 allows)
  double prediction_window = 0.06;  ///< s of the recent past the prediction fits, [0, 0.5]; 0 = no
                                    ///< prediction (the newest target is held over the horizon)
  double prediction_span = 0.08;    ///< s beyond the newest target over which the prediction keeps
                                    ///< the fitted acceleration, then its velocity; [0, 1]
  int max_buffered = 1024;       ///< targets kept for preview and prediction, [16, 65536]: at a
                                 ///< frame rate f, a preview longer than max_buffered / f is shortened
  /// The planned tracker's budget: projected Newton steps per joint and step, [0, 16]; 0 = by the
  /// mode, JointLimiter::kLiveIterations live (preview 0), kPreviewIterations with preview. Fewer
  /// steps cost less per step in the worst frames (about linearly) and leave the plans less
  /// converged. Live, the default is the budget whose worst steps stay within the live path's
  /// per-frame budget (50 us p99); 4 steps bring DB a little nearer the performer through the
  /// plant (playout, PD) at a higher cost, the option for a host that has the time. With
  /// preview, latency matters less and the default is 4. The figures: tests/bench/fidelity.sh
  /// (MIMIC_BENCH_LIMITER_ARGS "--plan-iterations N") and tests/bench/limiter_offline.sh for the
  /// fidelity, tests/bench/limiter_benchmark.cc (its plan_iterations argument) for the cost.
  int plan_iterations = 0;

  /// Throws std::invalid_argument naming the field for a value out of range.
  void Validate() const;
};

/// Saturations of one joint, counted per step.
struct SaturationCount {
  uint64_t position = 0;      ///< target outside [lower, upper], or braking short of a limit
  uint64_t velocity = 0;      ///< the velocity limit reached or cut the step
  uint64_t acceleration = 0;  ///< the acceleration limit, braking towards the target, anticipation
  uint64_t total() const { return position + velocity + acceleration; }
};

class JointLimiter {
 public:
  /// Largest planning horizon, in steps, and blocks of the plan.
  static constexpr int kMaxSteps = 64;
  static constexpr int kMaxBlocks = 8;
  static constexpr int kMaxFit = 32;
  /// The planned tracker's budget when JointLimiterConfig::plan_iterations is 0 (its comment).
  static constexpr int kLiveIterations = 2;
  static constexpr int kPreviewIterations = 4;

  /// The limits are DB's: joint lower/upper, velocity and acceleration (0 = no acceleration limit).
  /// Starts at DB's zero (clamped into the limits), at rest. Throws std::invalid_argument for a bad
  /// config (see JointLimiterConfig::Validate) or more than 32 joints.
  explicit JointLimiter(const KinematicModel& db, const JointLimiterConfig& config = {});

  int num_joints() const { return static_cast<int>(lower_.size()); }
  const JointLimiterConfig& config() const { return config_; }
  /// The planned tracker's projected Newton steps per joint and step (plan_iterations resolved).
  int newton_iterations() const { return newton_iterations_; }

  /// Sets the state to `q` (clamped into the limits) at rest, and forgets the targets: the next
  /// target ramps from here. Used before the first target, e.g. from the plant's current posture.
  /// `q` must have num_joints() entries (std::invalid_argument otherwise).
  void Reset(std::span<const double> q);

  /// A new target pose (num_joints() angles, rad, DB order; non-mocap joints per the config's rules).
  /// `sample_ns` is its own sample instant (spaces the motion), `now_ns` the local clock (for the
  /// silence timeout). Returns true when the target was taken; then command_ready() says whether a
  /// command was made (always, without preview). A target with a non-finite angle (rejected()) or
  /// a sample instant not after the previous one (out_of_order()) is counted and changes nothing:
  /// returns false. Allocates nothing.
  bool OnTarget(std::span<const double> target, int64_t sample_ns, int64_t now_ns);

  /// No new target by `now_ns` (local clock). Once the last target is older than the timeout the
  /// limiter holds: the last command, at rest. Returns true when a held command is due (the first
  /// one at once, then every hold_period), false otherwise (nothing to publish).
  bool OnIdle(int64_t now_ns);

  /// Replaces the last step of the joints in `mask` (bit j: joint j) by the hardest braking DB can
  /// do from the command before it: the velocity brought towards 0 by at most a dt, within every
  /// limit. For a guard that found the commanded posture unsafe (e.g. in self-contact).
  void BrakeJoints(uint32_t mask);
  /// The posture BrakeJoints would command for every joint (rad, num_joints() entries written to
  /// `q`), without changing anything.
  void BrakedPosture(std::span<double> q) const;
  /// Where the joints of the command come to rest if DB brakes every joint at its acceleration
  /// limit from now on (rad, num_joints() entries written to `q`), inside the position limits.
  void StopPosture(std::span<double> q) const;

  // The command of the last step (OnTarget that made one, OnIdle that returned true).
  /// Joint targets, rad, inside DB's position limits (num_joints()).
  std::span<const double> position() const { return q_; }
  /// Joint velocities, rad/s, inside DB's velocity limits.
  std::span<const double> velocity() const { return v_; }
  /// The step's time, s: the plant interpolates to position() over it.
  double period() const { return period_; }
  /// Bit j set: joint j saturated in the last step.
  uint32_t saturated_mask() const { return saturated_mask_; }
  /// Whether the last OnTarget made a command (false while a preview run fills).
  bool command_ready() const { return command_ready_; }
  /// How many targets the last command's target lies before the newest (0 live; with preview, the
  /// targets taken since the commanded one).
  int command_lag_targets() const { return lag_targets_; }
  /// Whether the upstream is silent and the last command is being held.
  bool holding() const { return holding_; }
  /// Whether any command was made since construction.
  bool started() const { return started_; }

  /// Saturations per joint since construction.
  const std::vector<SaturationCount>& saturations() const { return saturations_; }
  uint64_t total_saturations() const;
  /// Targets rejected for non-finite angles.
  uint64_t rejected() const { return rejected_; }
  /// Targets rejected for a sample instant not after the previous target's.
  uint64_t out_of_order() const { return out_of_order_; }
  /// Steps in which the tracking layer planned around a limit (not the exact target), all joints.
  uint64_t planned_steps() const { return planned_steps_; }
  /// Iterations of the planned tracker's solver, all joints (its cost).
  uint64_t plan_iterations() const { return plan_iterations_; }

 private:
  /// One step towards the buffered target `index` (its spacing `dt`).
  void Step(int64_t index, double dt);
  /// Joint j's wanted velocity for this step (layer 1); sets `planned` when it is not the exact
  /// landing on the target.
  double Track(int j, int64_t index, double dt, bool& planned);
  /// Joint j's target `steps` beyond buffered index `index` (known or predicted).
  void Predict(int j, int64_t index, int steps, double dt);
  /// Rebuilds the plan matrices for step `dt` and `steps` horizon steps.
  void Prepare(double dt, int steps);
  size_t Slot(int64_t index) const { return static_cast<size_t>(index % config_.max_buffered); }
  double& Buffered(int64_t index, int j) { return ring_[Slot(index) * lower_.size() + static_cast<size_t>(j)]; }
  double Buffered(int64_t index, int j) const { return ring_[Slot(index) * lower_.size() + static_cast<size_t>(j)]; }

  JointLimiterConfig config_;
  int newton_iterations_ = 0;  // the planned tracker's budget (config_.plan_iterations, or by the mode)
  // limits (num_joints)
  std::vector<double> lower_, upper_, vmax_, amax_;
  std::vector<NonMocapRule> rule_;  // how each joint's target is chosen (mocap joints: kFromPose)
  // state: the command and the one before it
  std::vector<double> q_, v_, q_before_, v_before_;
  // buffered targets of the current run: (max_buffered x num_joints), by index = order taken
  std::vector<double> ring_;
  std::vector<double> ring_dt_;  // (max_buffered) each target's spacing from the one before, s
  int64_t run_start_ns_ = 0;     // sample instant of the run's first target
  int64_t taken_ = 0;            // targets taken in this run
  bool in_run_ = false;          // false: the next target starts a run (start, Reset, hold, gap)
  int lag_targets_ = 0;          // the run's preview, in targets
  bool lag_fixed_ = false;
  int64_t last_sample_ns_ = 0;
  int64_t last_target_now_ns_ = 0;
  int64_t last_output_now_ns_ = 0;
  double nominal_period_;
  double period_ = 0.0;
  double step_dt_ = 0.0;  // the step of the last command made (BrakeJoints redoes it)
  uint32_t saturated_mask_ = 0;
  bool command_ready_ = false;
  bool holding_ = false;
  bool started_ = false;
  std::vector<SaturationCount> saturations_;
  uint64_t rejected_ = 0, out_of_order_ = 0, planned_steps_ = 0, plan_iterations_ = 0;

  // layer 1 workspace (fixed sizes: nothing allocates per step)
  double plan_dt_ = 0.0;
  int plan_steps_ = 0, plan_blocks_ = 0;
  std::array<int, kMaxSteps> block_of_{};                 // step -> block
  using PlanVector = Eigen::Matrix<double, kMaxBlocks, 1>;            // per block
  using PlanMatrix = Eigen::Matrix<double, kMaxBlocks, kMaxBlocks>;   // block x block
  std::array<PlanVector, kMaxSteps> G_{};                 // dq_i/du_b (zero beyond the plan's blocks)
  std::array<PlanVector, kMaxSteps> F_{};                 // dv_i/du_b
  std::array<double, kMaxSteps> x_{};                     // the target over the horizon
  int plan_points_ = 0;                                   // steps scored
  std::array<int, kMaxSteps> point_{};                    // their indices
  std::array<double, kMaxSteps> weight_{};                // and weights (steps each stands for)
  int fit_n_ = 0;                                         // samples of the prediction fit
  std::array<double, kMaxFit> fit_vel_{}, fit_acc_{};     // weights of the fit (unit spacing)
  PlanMatrix H0_ = PlanMatrix::Identity();               // G^T G + regularisation (identity beyond the blocks)
  std::vector<PlanVector> warm_;                          // (num_joints) the last plan per joint
  // a joint's last factorised Hessian, by what makes it: the states beyond a limit (bit per point),
  // the blocks held at their bounds (bit per block), the velocity penalty (depends on the step)
  struct PlanFactor {
    bool valid = false;
    uint32_t beyond_q = 0, beyond_v = 0, fixed = 0;
    double mu_v = 0.0;
    PlanMatrix L;                                // the Cholesky factor (lower, the plan's blocks)
    Eigen::LDLT<PlanMatrix, Eigen::Lower> ldlt;  // when Cholesky fails (rounding)
  };
  std::vector<PlanFactor> factors_;                       // (num_joints)
};

}  // namespace mimic
