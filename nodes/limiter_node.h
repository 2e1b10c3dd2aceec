#pragma once
/// mimic-limiter: mimic/body_pose -> JointLimiter (core/limits) -> mimic/joint_command.
///
/// Threads: Fast DDS delivers body poses (and plant states) into NewestSlots; the node's loop waits
/// on the pose slot (10 ms at most), limits each newest pose and publishes its command at once, and
/// while the upstream is silent publishes the held command every hold period. Before its first pose
/// it takes the plant's current reference from mimic/plant_state, so that a (re)started limiter ramps
/// from where DB is, not from zero.
///
/// Poses are skipped (counted as rejected) when they do not have DB's 30 joints, are POSE_FAILED, or
/// hold a non-finite angle; a FAILED stream longer than the timeout is silence. Drops are the gaps in
/// BodyPose.seq the loop sees: poses lost on the way or overwritten in the slot before it took them.
///
/// Transitions (issue 8, item 2; `transitions` on): the robot is not ramped straight to a far pose
/// but moved along a collision-free path planned by sim/planning's TransitionPlanner, from the current
/// command posture (clamped into DB's limits) to the new target (clamped, non-mocap joints by the
/// limiter's rules). A transition starts
///   - at the first pose,
///   - at the first pose after more than `transition_after` s without one (a hold),
///   - when the retargeted stream itself jumps: from one pose to the next, some joint moves more
///     than `jump_tolerance` rad and more than its velocity limit allows in one nominal period (a
///     stream that merely moves faster than DB is left to the rate limits, not planned around);
/// and only when the plan takes longer than one nominal period (a target already at hand is tracked
/// at once). Planning runs synchronously in the node's loop thread (not a DDS callback; the loop is
/// not real-time: the plant interpolates), a few ms. While the trajectory plays, the loop publishes
/// commands sampled from it every nominal period with status COMMAND_TRANSITION (position, velocity
/// within DB's limits; upstream stamps 0, source_seq of the pose that started it, pose_seq of the newest pose seen); poses
/// that arrive meanwhile are counted and dropped. At its end the JointLimiter is reset to the
/// trajectory's end at rest and tracking resumes with the next pose. When planning fails, the node
/// publishes the current posture at rest (COMMAND_HOLDING), logs the planner's message (at most once
/// a second) and plans again at the next pose.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"
#include "core/limits/joint_limiter.h"
#include "nodes/endpoint.h"
#include "nodes/newest_slot.h"
#include "nodes/node_options.h"
#include "nodes/status.h"
#include "nodes/topics.h"
#include "sim/planning/transition_planner.h"

namespace mimic::nodes {

struct LimiterNodeConfig {
  NodeOptions node;                 ///< DDS, status, duration
  JointLimiterConfig limiter;       ///< timeout, hold period, wrist and eye rules
  bool start_from_plant = true;     ///< reset to mimic/plant_state's reference before the first pose
  /// Planned transitions (file comment). Off by default for the class; mimic-limiter turns them on
  /// unless --transitions=false.
  bool transitions = false;
  double transition_after = 1.0;    ///< s without a pose after which the next one is reached by a transition
  /// rad per pose: smaller steps of the stream never start a transition. 0.25 rad in one frame is
  /// 24 rad/s at 100 Hz, beyond any human joint: a discontinuity (a re-initialised IK, a new clip).
  double jump_tolerance = 0.25;
  PlannerOptions planner = DefaultTransitionPlannerOptions();

  /// The node's planner settings: sim/planning's defaults with a 0.25 s search budget (the node
  /// retries at the next pose) and a fixed seed (repeatable runs).
  static PlannerOptions DefaultTransitionPlannerOptions() {
    PlannerOptions o;
    o.solve_time = 0.25;
    o.seed = 1;
    return o;
  }
};

class LimiterNode {
 public:
  /// Creates the participant, writer and readers. Throws DdsError or std::invalid_argument naming
  /// what is wrong.
  LimiterNode(const KinematicModel& db, const LimiterNodeConfig& config);

  /// Runs until a stop is requested (signal, RequestStop) or the configured duration has passed.
  void Run();
  /// One line with the totals and the saturations per joint, for the end of the run.
  std::string Summary() const;

  uint64_t commands() const { return commands_; }
  uint64_t held_commands() const { return held_; }
  uint64_t rejected() const { return rejected_; }
  uint64_t dropped() const { return gaps_; }
  /// Transitions started (planned and played) and plans that failed.
  uint64_t transitions() const { return transitions_; }
  uint64_t transition_failures() const { return transition_failures_; }
  uint64_t transition_commands() const { return transition_commands_; }
  bool transitioning() const { return transitioning_; }
  const JointLimiter& limiter() const { return limiter_; }
  /// The writer (tests wait for a match).
  const Writer<JointCommandTopic>& writer() const { return writer_; }
  const Reader<BodyPoseTopic>& pose_reader() const { return pose_reader_; }

 private:
  void HandlePose(const msg::BodyPose& pose, int64_t now_ns);
  void PublishHeld(int64_t now_ns);
  void Fill(msg::JointCommand& command) const;
  /// Whether the pose in angles_ (accepted, finite) should be reached by a transition.
  bool NeedsTransition(int64_t now_ns);
  /// Plans from the current command to goal_; on success starts playing it and returns true. When
  /// the search runs out of time it publishes the current posture at rest and returns true (handled).
  /// When the start or the goal is itself in contact (no collision-free path exists) it returns
  /// false: the caller tracks the pose through the JointLimiter's rate limits.
  bool StartTransition(const msg::BodyPose& pose, int64_t now_ns);
  /// Publishes the trajectory's sample due at now_ns; ends the transition after its last sample.
  void PlayTransition(int64_t now_ns);
  /// Publishes q (rad), qd (rad/s) with `status`, upstream stamps 0.
  void PublishPosture(const double* q, const double* qd, uint8_t status);

  const KinematicModel& db_;
  LimiterNodeConfig config_;
  JointLimiter limiter_;
  NewestSlot<msg::BodyPose> poses_;
  NewestSlot<msg::PlantState> plant_states_;
  std::atomic<bool> limiter_started_{false};  // the plant-state callback stops handing over then
  Participant participant_;
  Writer<JointCommandTopic> writer_;
  Reader<BodyPoseTopic> pose_reader_;
  Reader<PlantStateTopic> plant_reader_;
  msg::JointCommand command_;
  StatusReporter status_;
  std::vector<double> angles_;
  uint64_t last_pose_seq_ = 0, last_source_seq_ = 0;
  bool have_pose_seq_ = false;
  uint64_t commands_ = 0, held_ = 0, rejected_ = 0, gaps_ = 0;
  uint64_t saturations_reported_ = 0;
  // transitions
  std::unique_ptr<TransitionPlanner> planner_;
  std::vector<bool> from_pose_;  // joint j's target taken from the pose (else 0), as the limiter's rules
  Eigen::VectorXd start_, goal_, sample_q_, sample_qd_, sample_qdd_;
  Eigen::VectorXd previous_goal_;  // the previous pose's target (clamped): a jump is in the stream itself
  std::vector<double> zero_velocity_;
  JointTrajectory trajectory_;
  bool transitioning_ = false;
  int64_t transition_start_ns_ = 0, next_transition_ns_ = 0, transition_period_ns_ = 0;
  int64_t last_pose_ns_ = 0;  // local time of the last accepted pose
  bool had_pose_ = false;     // a pose was accepted (tracked, or reached by a transition)
  int64_t last_failure_log_ns_ = INT64_MIN;
  uint64_t transitions_ = 0, transition_failures_ = 0, transition_commands_ = 0;
};

}  // namespace mimic::nodes
