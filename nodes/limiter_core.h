#pragma once
/// The limiter node's work without DDS (issue 14, item 1): body poses in, joint commands out, on an
/// injected clock. `Step(now_ns, pose, command)` is all of it; the node (limiter_node.h) only moves
/// samples between DDS and this class, and tests drive it with made-up times (no sleeps).
///
/// What a step does:
///   - Before the first pose, a plant state (OnPlantState) sets where DB stands: the limiter ramps
///     from there, not from zero (`start_from_plant`).
///   - A pose is skipped (counted as rejected) when it does not have DB's joints, is POSE_FAILED,
///     or holds a non-finite angle on a joint the limiter takes from the pose; a pose whose capture
///     stamp is not after the previous one's, from the same upstream, is counted out of order and
///     skipped. Drops are the gaps in BodyPose.seq; a seq that goes back is a restarted upstream.
///   - An accepted pose goes through the JointLimiter (core/limits): DB's position, velocity and
///     acceleration limits, tracking that keeps near the performer, `preview` s of look-ahead. A
///     command carries the stamps, seq and source_seq of the pose it was made for (with preview,
///     a pose `preview` s older than the newest).
///   - Self-collision guard (`collision_guard`): the command, and the posture DB would come to rest
///     in if it braked every joint from it at once, are checked with sim/planning's
///     CollisionChecker at `collision_margin`. If either is in contact, the joints of the chains
///     that move the two shapes against each other (the joints between each shape's body and
///     their common ancestor) brake as hard as DB can from the previous command instead, except
///     those that can take their step alone without contact (tried one at a time, so the chain
///     slides along the contact instead of freezing); if the result is not safe, the whole chains
///     brake, and if that is not safe either, every joint brakes. DB's limits hold throughout (braking is within
///     them), and since every accepted command can come to rest clear of contact, the next step
///     can always brake. A command whose predecessor was itself in contact is not guarded (there
///     is nothing clear to keep; e.g. a start in contact).
///   - Silence: no pose for the timeout: the last command is held (COMMAND_HOLDING, every
///     hold_period); the next pose ramps back.
///   - Transitions (`transitions` on): the robot is not ramped to a far pose but moved along a
///     collision-free path planned by TransitionPlanner, from the current command (clamped into
///     DB's limits) to the pose's target (clamped, non-mocap joints by the limiter's rules). A
///     transition starts at the first pose, at the first pose after more than `transition_after` s
///     without one, and at a jump (IsJump); only when the plan takes longer than one nominal period.
///     Planning runs in the step (a few ms; the caller's loop is not real-time: the plant
///     interpolates). While it plays, a step publishes the trajectory's sample due every nominal
///     period (COMMAND_TRANSITION, upstream stamps 0, source_seq of the pose that started it,
///     pose_seq of the newest pose seen); poses that arrive meanwhile are counted and dropped. At its
///     end the JointLimiter is reset to the trajectory's end at rest and tracking resumes with the
///     next pose. When planning runs out of time, the step publishes the current posture at rest
///     (COMMAND_HOLDING), logs the planner's message (at most once a second) and plans again at the
///     next pose; when an end of the request is itself in contact, the pose is tracked through the
///     rate limits instead.
/// A jump is a discontinuity of the stream, not fast motion: some joint's target (clamped into DB's
/// limits) moves more than `jump_tolerance` rad and more than its velocity limit allows in one
/// nominal period from one pose to the next, and either the stream itself says so (a re-initialised
/// pose, a restarted upstream, a capture gap longer than the timeout) or that joint's step comes out
/// of nowhere: in the stream as it comes (not clamped, so that a swing out of a limit is not taken
/// for a sudden start) it differs from the joint's previous step by more than `jump_tolerance` too;
/// and the posture itself jumps: some link of DB moves more than `jump_distance` (forward kinematics
/// of the two targets) and, unless the stream says it is discontinuous, some link's displacement
/// differs from its displacement at the pose before by more than `jump_distance` (a second
/// difference: a performer's limb keeps its velocity from frame to frame). A fast stroke, which
/// builds its speed over frames, is tracked through the rate limits; so is a fast arm swing near the
/// shoulder's singularity, whose angles step suddenly while its links do not, and a flip of the
/// angles there (flex and rot turning about the same line, the arm in place), which the IK may make
/// and which no planned path would help.
///
/// Nothing in a tracking or held step allocates (tests/nodes/limiter_allocation_test.cc); planning a
/// transition does.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/kinematic_model.h"
#include "core/limits/joint_limiter.h"
#include "core/timing/seq_tracker.h"
#include "idl/body_pose.h"
#include "idl/joint_command.h"
#include "idl/plant_state.h"
#include "sim/planning/collision_checker.h"
#include "sim/planning/transition_planner.h"

namespace mimic::nodes {

struct LimiterCoreConfig {
  JointLimiterConfig limiter;       ///< timeout, hold period, wrist and eye rules, preview, tracking
  bool start_from_plant = true;     ///< reset to the plant state's reference before the first pose
  /// Planned transitions (file comment). Off by default for the class; mimic-limiter turns them on
  /// unless --transitions=false.
  bool transitions = false;
  double transition_after = 1.0;    ///< s without a pose after which the next one is reached by a transition
  /// rad per pose: smaller steps of the stream never start a transition. 0.25 rad in one frame is
  /// 24 rad/s at 100 Hz, beyond any human joint: a discontinuity (a re-initialised IK, a new clip).
  double jump_tolerance = 0.25;
  double jump_distance = 0.03;      ///< m a link must move in one pose for a jump (file comment)
  PlannerOptions planner = DefaultTransitionPlannerOptions();
  bool collision_guard = false;     ///< keep the commanded posture out of self-contact (file comment)
  double collision_margin = 0.002;  ///< m of clearance the guard keeps, [0, 0.05]

  /// The planner settings: sim/planning's defaults with a 0.25 s search budget (the limiter retries
  /// at the next pose) and a fixed seed (repeatable runs).
  static PlannerOptions DefaultTransitionPlannerOptions() {
    PlannerOptions o;
    o.solve_time = 0.25;
    o.seed = 1;
    return o;
  }
  /// Throws std::invalid_argument naming the field for a value out of range (and the limiter's).
  void Validate() const;
};

class LimiterCore {
 public:
  /// Throws std::invalid_argument naming what is wrong (config, a model with more joints than a
  /// JointCommand holds); the planner's and checker's errors for their model.
  LimiterCore(const KinematicModel& db, const LimiterCoreConfig& config);
  ~LimiterCore();

  /// The plant's state: before the first pose the limiter starts from its reference (when
  /// start_from_plant). Returns whether it was taken.
  bool OnPlantState(const mimic_msgs::msg::PlantState& state);
  /// Whether plant states are still of use (before the first pose).
  bool wants_plant_state() const { return config_.start_from_plant && !limiter_.started() && !had_pose_; }

  /// One step at `now_ns` (the local CLOCK_MONOTONIC clock, ns): `pose` is the newest body pose
  /// since the last step, or nullptr. Returns true when it filled `command` for publishing: every
  /// field but stamps().limiter_done_ns, which the caller sets as it writes. At most one command a
  /// step; call again when next_step_ns() is due.
  bool Step(int64_t now_ns, const mimic_msgs::msg::BodyPose* pose, mimic_msgs::msg::JointCommand& command);

  /// When the next step is due without a pose (a transition sample; otherwise a check for silence
  /// 10 ms on), local clock ns.
  int64_t next_step_ns(int64_t now_ns) const;

  /// "waiting", "tracking", "holding" or "transition".
  const char* state() const;
  /// One line with the totals and the saturations per joint, for the end of the run.
  std::string Summary(const std::string& name) const;

  uint64_t commands() const { return commands_; }
  uint64_t held_commands() const { return held_; }
  /// Poses skipped: malformed, POSE_FAILED, non-finite.
  uint64_t rejected() const { return rejected_; }
  /// Poses numbered before one already taken (BodyPose.seq), or whose capture stamp was not after
  /// the previous one's.
  uint64_t out_of_order() const { return out_of_order_; }
  /// Poses missing from BodyPose.seq (lost on the way, or overwritten before a step took them).
  uint64_t dropped() const { return poses_seen_.dropped(); }
  /// The first pose's seq (the poses before it never arrived) and the highest since the last
  /// restart; 0 before any.
  uint64_t first_pose_seq() const { return first_pose_seq_; }
  uint64_t last_pose_seq() const { return poses_seen_.highest(); }
  /// Times BodyPose.seq began again (a restarted upstream: from 0, or far below or above the last).
  uint64_t restarts() const { return poses_seen_.restarts(); }
  /// Transitions started (planned and played), plans that failed, commands they made, and poses
  /// dropped while one played.
  uint64_t transitions() const { return transitions_; }
  uint64_t transition_failures() const { return transition_failures_; }
  uint64_t transition_commands() const { return transition_commands_; }
  uint64_t poses_during_transitions() const { return poses_during_transitions_; }
  /// Steps of the stream beyond the jump tolerance that moved no link more than jump_distance (e.g.
  /// a flip at the shoulder's singularity): tracked, not planned.
  uint64_t jumps_in_place() const { return jumps_in_place_; }
  /// Steps of the stream beyond the jump tolerance that moved DB's posture far but no link's
  /// displacement changed by more than jump_distance from the pose before (fast motion, e.g. an arm
  /// swinging near the shoulder's lock): tracked, not planned.
  uint64_t fast_steps() const { return fast_steps_; }
  bool transitioning() const { return transitioning_; }
  /// Commands the collision guard changed (chains braked), and of them those still in contact after
  /// every joint braked.
  uint64_t guard_interventions() const { return guard_interventions_; }
  uint64_t guard_unresolved() const { return guard_unresolved_; }
  const JointLimiter& limiter() const { return limiter_; }

 private:
  struct PoseInfo {
    uint64_t seq = 0, source_seq = 0;
    mimic_msgs::msg::StageStamps stamps;
  };
  enum class Started { kNo, kPublished, kTrackInstead };

  bool HandlePose(const mimic_msgs::msg::BodyPose& pose, int64_t now_ns, mimic_msgs::msg::JointCommand& out);
  /// Whether the pose in angles_ should be reached by a transition (sets start_, goal_).
  bool NeedsTransition(const mimic_msgs::msg::BodyPose& pose, int64_t now_ns, bool discontinuous);
  /// The stream's history moves on by one pose (stream_ and stream_step_ are this pose's).
  void ShiftStream(bool had_pose);
  Started StartTransition(const mimic_msgs::msg::BodyPose& pose, int64_t now_ns, mimic_msgs::msg::JointCommand& out);
  void PlayTransition(int64_t now_ns, mimic_msgs::msg::JointCommand& out);
  /// The self-collision guard on the limiter's newest command (file comment).
  void Guard();
  /// The body's chain: bit j set for each joint between the root and MuJoCo body `body`.
  uint32_t ChainMask(int body) const;
  /// Fills `out` with the limiter's command for the pose `info`.
  /// The next command's seq, period, joints and saturations from the JointLimiter's last step.
  void FillFromLimiter(mimic_msgs::msg::JointCommand& out);
  void FillTracking(const PoseInfo& info, mimic_msgs::msg::JointCommand& out);
  void FillHeld(mimic_msgs::msg::JointCommand& out);
  void FillPosture(const double* q, const double* qd, uint8_t status, mimic_msgs::msg::JointCommand& out);

  const KinematicModel& db_;
  LimiterCoreConfig config_;
  JointLimiter limiter_;
  std::vector<double> angles_;            // (num_joints) the pose being handled
  std::vector<bool> from_pose_;           // joint j's target taken from the pose (else 0)
  // poses behind the limiter's buffered targets, by the order taken (preview: the commanded one)
  std::vector<PoseInfo> infos_;
  uint64_t taken_ = 0;
  // a jump of the pose numbers beyond this is a new upstream, not a loss (3 h at 95.8 Hz)
  static constexpr uint64_t kMaxPoseGap = 1'000'000;
  SeqTracker poses_seen_;        ///< BodyPose.seq: gaps, reordering, restarts
  uint64_t last_source_seq_ = 0, last_command_pose_seq_ = 0;
  uint64_t first_pose_seq_ = 0;  ///< the first pose's seq (the poses before it never arrived)
  int64_t last_sample_ns_ = 0;
  bool have_sample_ = false;
  uint64_t commands_ = 0, held_ = 0, rejected_ = 0, out_of_order_ = 0;
  // self-collision guard
  std::unique_ptr<CollisionChecker> checker_;
  std::vector<uint32_t> body_chain_;      // (MuJoCo bodies) joints between the root and the body
  std::vector<double> stop_;              // (num_joints) the stop posture
  std::vector<double> candidate_, braked_, trial_;  // (num_joints) the guard's postures
  bool last_free_ = true;                 // the previous command was clear
  uint64_t guard_interventions_ = 0, guard_unresolved_ = 0;
  // transitions
  std::unique_ptr<TransitionPlanner> planner_;
  Eigen::VectorXd start_, goal_, sample_q_, sample_qd_, sample_qdd_;
  Eigen::VectorXd previous_goal_;                  // the stream's last target (clamped)
  // the stream as it comes (not clamped): this pose's angles and step, the previous two poses'
  // angles and the previous step
  Eigen::VectorXd stream_, stream_step_, previous_stream_, earlier_stream_, previous_stream_step_;
  KinematicsWorkspace fk_from_, fk_to_, fk_now_;   // the jump test's forward kinematics
  std::vector<double> zero_velocity_;
  JointTrajectory trajectory_;
  bool transitioning_ = false;
  int64_t transition_start_ns_ = 0, next_transition_ns_ = 0, transition_period_ns_ = 0;
  int64_t last_pose_ns_ = 0;  // local time of the last accepted pose
  bool had_pose_ = false;     // a pose was accepted (tracked, or reached by a transition)
  int64_t last_failure_log_ns_ = INT64_MIN;
  uint64_t transitions_ = 0, transition_failures_ = 0, transition_commands_ = 0, poses_during_transitions_ = 0;
  uint64_t jumps_in_place_ = 0;  // joint jumps that left the posture in place (no transition)
  uint64_t fast_steps_ = 0;      // joint jumps whose links kept their speed (no transition)
};

}  // namespace mimic::nodes
