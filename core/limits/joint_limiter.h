#pragma once
/// The limiter between motion capture and DB (DESIGN sections 1 and 9): maps a body pose (30 joint
/// angles in DB's order, KinematicModel::Db()) to DB's joint targets and velocities inside DB's
/// position, velocity and acceleration limits, holds the last command when the upstream goes silent,
/// and ramps back without a jump when it returns.
///
/// The limiter is a second-order rate limiter per joint. Each step moves the state (q, v) towards the
/// target over the step's time dt:
///   1. the target is clamped into [lower, upper];
///   2. the velocity that lands on it this step, (target - q) / dt, is capped so that DB can still
///      brake at its acceleration limit to the target's own velocity before reaching it, and to rest
///      before either position limit (whatever the lengths of the later steps);
///   3. then by the velocity limit, then by the acceleration limit |v' - v| <= a dt;
///   4. q' = q + v' dt (and, as a last guard against rounding, into [lower, upper]).
/// A target that moves within the limits is passed through exactly (no lag); a jump (the first pose,
/// a return after silence, a glitch) becomes a velocity- and acceleration-limited ramp without
/// overshoot. Every step that changed a joint's motion counts one saturation for that joint, by kind.
///
/// Time: targets carry their own sample instants (the capture stamps), which space the motion; the
/// silence timeout and the hold cadence run on the caller's local clock. Both are CLOCK_MONOTONIC ns.
/// Nothing allocates after construction.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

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

  /// Throws std::invalid_argument naming the field for a value out of range.
  void Validate() const;
};

/// Saturations of one joint, counted per step.
struct SaturationCount {
  uint64_t position = 0;      ///< target outside [lower, upper], or braking short of a limit
  uint64_t velocity = 0;      ///< the velocity limit cut the step
  uint64_t acceleration = 0;  ///< the acceleration limit cut the step, or braking towards the target
  uint64_t total() const { return position + velocity + acceleration; }
};

class JointLimiter {
 public:
  /// The limits are DB's: joint lower/upper, velocity and acceleration (0 = no acceleration limit).
  /// Starts at DB's zero (clamped into the limits), at rest. Throws std::invalid_argument for a bad
  /// config (see JointLimiterConfig::Validate).
  explicit JointLimiter(const KinematicModel& db, const JointLimiterConfig& config = {});

  int num_joints() const { return static_cast<int>(lower_.size()); }

  /// Sets the state to `q` (clamped into the limits) at rest, and forgets the last target: the next
  /// target ramps from here. Used before the first target, e.g. from the plant's current posture.
  /// `q` must have num_joints() entries (std::invalid_argument otherwise).
  void Reset(std::span<const double> q);

  /// A new target pose (num_joints() angles, rad, DB order; non-mocap joints per the config's rules).
  /// `sample_ns` is its own sample instant (spaces the motion), `now_ns` the local clock (for the
  /// silence timeout). Steps the state and returns true; a target with a non-finite angle is
  /// rejected (counted) and changes nothing: returns false.
  bool OnTarget(std::span<const double> target, int64_t sample_ns, int64_t now_ns);

  /// No new target by `now_ns` (local clock). Once the last target is older than the timeout the
  /// limiter holds: the last command, at rest. Returns true when a held command is due (the first
  /// one at once, then every hold_period), false otherwise (nothing to publish).
  bool OnIdle(int64_t now_ns);

  // The command of the last step (OnTarget, or OnIdle that returned true).
  /// Joint targets, rad, inside DB's position limits (num_joints()).
  std::span<const double> position() const { return q_; }
  /// Joint velocities, rad/s, inside DB's velocity limits.
  std::span<const double> velocity() const { return v_; }
  /// The step's time, s: the plant interpolates to position() over it.
  double period() const { return period_; }
  /// Bit j set: joint j saturated in the last step.
  uint32_t saturated_mask() const { return saturated_mask_; }
  /// Whether the upstream is silent and the last command is being held.
  bool holding() const { return holding_; }
  /// Whether any target was taken since construction.
  bool started() const { return started_; }

  /// Saturations per joint since construction.
  const std::vector<SaturationCount>& saturations() const { return saturations_; }
  uint64_t total_saturations() const;
  /// Targets rejected for non-finite angles.
  uint64_t rejected() const { return rejected_; }

 private:
  /// One step of the rate limiter towards `target_` over `dt`.
  void Step(double dt);

  JointLimiterConfig config_;
  // limits (num_joints)
  std::vector<double> lower_, upper_, vmax_, amax_;
  std::vector<NonMocapRule> rule_;  // how each joint's target is chosen (mocap joints: kFromPose)
  // state
  std::vector<double> q_, v_;
  std::vector<double> target_, prev_target_;
  bool have_prev_target_ = false;
  int64_t last_sample_ns_ = 0;
  int64_t last_target_now_ns_ = 0;
  int64_t last_output_now_ns_ = 0;
  double nominal_period_;
  double period_ = 0.0;
  uint32_t saturated_mask_ = 0;
  bool holding_ = false;
  bool started_ = false;
  std::vector<SaturationCount> saturations_;
  uint64_t rejected_ = 0;
};

}  // namespace mimic
