#pragma once
/// mimic-limiter: mimic/body_pose -> LimiterCore (nodes/limiter_core.h) -> mimic/joint_command.
///
/// Threads: Fast DDS delivers body poses (and plant states) into NewestSlots; the node's loop waits
/// on the pose slot until the core's next step is due (10 ms at most), hands the newest pose (and,
/// before the first pose, the newest plant state) to LimiterCore::Step with the monotonic clock, and
/// publishes what the step made, stamping limiter_done_ns as it writes. Everything else (limits,
/// tracking, preview, hold, transitions, the collision guard, counting) is the core's.

#include <atomic>
#include <cstdint>
#include <string>

#include "core/kinematics/kinematic_model.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/limiter_core.h"
#include "nodes/newest_slot.h"
#include "nodes/node_options.h"
#include "nodes/status.h"
#include "nodes/topics.h"

namespace mimic::nodes {

/// The core's settings and the node's own.
struct LimiterNodeConfig : LimiterCoreConfig {
  NodeOptions node;  ///< DDS, status, duration
  /// mimic/body_pose with exclusive ownership: the poses of the strongest live ik only (a hot
  /// standby, mimic-ik --ownership-strength); the iks must write it so too.
  bool exclusive_poses = false;
};

class LimiterNode {
 public:
  /// Creates the core, the participant, writer and readers. Throws DdsError or std::invalid_argument
  /// naming what is wrong.
  LimiterNode(const KinematicModel& db, const LimiterNodeConfig& config);

  /// The start-up line: domain, transport and the limiter's settings.
  std::string Banner() const;
  /// Runs until a stop is requested (signal, RequestStop) or the configured duration has passed.
  void Run();
  /// One line with the totals and the saturations per joint, for the end of the run.
  std::string Summary() const { return core_.Summary(config_.node.dds.name); }

  const LimiterCore& core() const { return core_; }
  uint64_t commands() const { return core_.commands(); }
  uint64_t held_commands() const { return core_.held_commands(); }
  uint64_t rejected() const { return core_.rejected(); }
  uint64_t dropped() const { return core_.dropped(); }
  uint64_t transitions() const { return core_.transitions(); }
  uint64_t transition_failures() const { return core_.transition_failures(); }
  uint64_t transition_commands() const { return core_.transition_commands(); }
  bool transitioning() const { return core_.transitioning(); }
  const JointLimiter& limiter() const { return core_.limiter(); }
  /// The writer (tests wait for a match).
  const Writer<JointCommandTopic>& writer() const { return writer_; }
  const Reader<BodyPoseTopic>& pose_reader() const { return pose_reader_; }

 private:
  void Publish();

  LimiterNodeConfig config_;
  LimiterCore core_;
  NewestSlot<msg::BodyPose> poses_;
  NewestSlot<msg::PlantState> plant_states_;
  std::atomic<bool> wants_plant_state_{true};  // the plant-state callback stops handing over then
  Participant participant_;
  ClockResponder clock_responder_;  // the dashboard's clock round trips (clock_responder.h)
  Writer<JointCommandTopic> writer_;
  Reader<BodyPoseTopic> pose_reader_;
  Reader<PlantStateTopic> plant_reader_;
  msg::JointCommand command_;
  StatusReporter status_;
  uint64_t drops_reported_ = 0, saturations_reported_ = 0;
};

}  // namespace mimic::nodes
