#pragma once
/// The plant node's work without DDS: the joint commands that arrived since the last tick in, one
/// 420 Hz PD tick (PlantController: playout, PD, MuJoCo), the tick's latency records and state out.
/// The node (plant_node.h) only moves samples and runs the TickScheduler; tests drive this class
/// with a fake clock.
///
/// Per Step:
/// * each command, in order (its age at the tick's wake-up times the playout: TargetInterpolator):
///   a JointCommand.seq gap counts as lost commands (their motion time is
///   added to this command's period, taken to be theirs too, for gaps of up to kMaxGapRepaired);
///   a command with the wrong number of joints is rejected; the others go to the playout (targets
///   outside DB's limits clamped and counted); a tracking command (COMMAND_TRACKING) gets a pending
///   latency record, stamped plant_receive_ns on arrival;
/// * the PD tick, then `clock.NowNs()`: plant_apply_ns of the commands this tick applied first
///   (LatencyRecord.superseded when a newer command was applied in the same tick);
/// * PlantState.transition: the reference's current vertex is a command of status
///   COMMAND_TRANSITION (also while it waits there for the next sample; false once the next command
///   is not a transition's, or the plant holds); PlantState.transitions counts its rising edges.
/// Latency records are made for tracking commands only (held commands carry no capture stamp).
/// Nothing allocates after construction.

#include <array>
#include <cstdint>
#include <span>

#include "core/kinematics/kinematic_model.h"
#include "idl/joint_command.h"
#include "idl/latency_record.h"
#include "idl/plant_state.h"
#include "sim/plant/plant_controller.h"
#include "sim/plant/tick_clock.h"
#include "sim/plant/tick_scheduler.h"

namespace mimic::nodes {

namespace msg = mimic_msgs::msg;

/// A joint command as it reached the plant: the message and when (CLOCK_MONOTONIC ns).
struct PlantCommand {
  msg::JointCommand command;
  int64_t receive_ns = 0;
};

/// Counters since construction.
struct PlantCounters {
  uint64_t received = 0;           ///< commands taken (rejected ones included)
  uint64_t lost = 0;               ///< gaps in JointCommand.seq: lost on the way or in a full queue
  uint64_t clamped = 0;            ///< commands with a target outside DB's limits
  uint64_t rejected = 0;           ///< commands with the wrong number of joints
  uint64_t records = 0;            ///< latency records made
  uint64_t pending_overflows = 0;  ///< tracking commands whose record was dropped (more pending
                                   ///< than the playout can hold: not expected)
  uint64_t transitions = 0;        ///< rising edges of PlantState.transition
  int64_t missed_deadlines = 0;    ///< ticks skipped (Tick::skipped, summed)
};

/// What one Step produced; valid until the next Step.
struct PlantTickOutput {
  std::span<const msg::LatencyRecord> records;  ///< of the commands this tick applied first
  const msg::PlantState* state = nullptr;       ///< the tick's state
};

class PlantNodeCore {
 public:
  /// Seq gaps up to this many commands have their motion time added to the next command's period.
  static constexpr uint64_t kMaxGapRepaired = 10;

  /// Loads DB into MuJoCo (PlantController); `clock` stamps plant_apply_ns and must outlive the
  /// core. Throws std::invalid_argument (a model with more joints than the messages hold, a bad
  /// config) or MujocoLoadError.
  PlantNodeCore(const KinematicModel& db, const PlantConfig& config, TickClock& clock);

  /// One tick: `commands` (those that arrived since the last Step, in arrival order) into the
  /// playout, the PD tick (and the physics of the `tick.skipped` ticks missed before it), the
  /// latency records of the commands it applied first and the state (file comment).
  PlantTickOutput Step(const Tick& tick, std::span<const PlantCommand> commands);

  const PlantCounters& counters() const { return counters_; }
  const PlantController& controller() const { return controller_; }
  const msg::PlantState& state() const { return state_; }
  /// JointCommand.seq of the newest command taken (0 before any).
  uint64_t last_command_seq() const { return last_command_seq_; }

 private:
  struct Pending {  // a tracking command waiting for the tick that applies it
    int64_t vertex = 0;
    msg::LatencyRecord record;
  };
  static constexpr size_t kPending = 128;

  void Take(const PlantCommand& in, int64_t now_ns);
  void FillState(const Tick& tick);

  const KinematicModel& db_;
  PlantController controller_;
  TickClock& clock_;
  std::array<Pending, kPending> pending_{};
  size_t pending_head_ = 0, pending_count_ = 0;
  std::array<msg::LatencyRecord, kPending> records_{};  // this tick's
  size_t num_records_ = 0;
  msg::PlantState state_;
  uint64_t last_command_seq_ = 0, record_seq_ = 0;
  bool have_command_seq_ = false;
  // JointCommand.status of the playout's vertices, by vertex id modulo the size (only the newest
  // vertex is ever current, so a slot is not reused while its vertex can be)
  std::array<uint8_t, 128> vertex_status_{};
  bool in_transition_ = false;
  PlantCounters counters_;
};

}  // namespace mimic::nodes
