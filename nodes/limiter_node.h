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

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "core/kinematics/kinematic_model.h"
#include "core/limits/joint_limiter.h"
#include "nodes/endpoint.h"
#include "nodes/newest_slot.h"
#include "nodes/node_options.h"
#include "nodes/status.h"
#include "nodes/topics.h"

namespace mimic::nodes {

struct LimiterNodeConfig {
  NodeOptions node;                 ///< DDS, status, duration
  JointLimiterConfig limiter;       ///< timeout, hold period, wrist and eye rules
  bool start_from_plant = true;     ///< reset to mimic/plant_state's reference before the first pose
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
  const JointLimiter& limiter() const { return limiter_; }
  /// The writer (tests wait for a match).
  const Writer<JointCommandTopic>& writer() const { return writer_; }
  const Reader<BodyPoseTopic>& pose_reader() const { return pose_reader_; }

 private:
  void HandlePose(const msg::BodyPose& pose, int64_t now_ns);
  void PublishHeld(int64_t now_ns);
  void Fill(msg::JointCommand& command) const;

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
};

}  // namespace mimic::nodes
