#pragma once
/// The plant node's work without DDS: the joint commands that arrived since the last tick in, one
/// 420 Hz PD tick (PlantController: playout, PD, MuJoCo), the tick's latency records and state out.
/// The node (plant_node.h) only moves samples and runs the TickScheduler; tests drive this class
/// with a fake clock.
///
/// Per Step:
/// * each command, in order (its age at the tick's wake-up times the playout: TargetInterpolator):
///   - the writer: the plant follows one writer of mimic/joint_command, the first it hears; a
///     command from another writer is rejected (counted foreign) while the one it follows has been
///     heard within the hold timeout (PlantConfig::hold_timeout); after that silence the next
///     writer heard is followed (a restarted limiter). With exclusive ownership (the reader's QoS;
///     DDS then delivers only the strongest writer's samples) a new writer is followed at once;
///   - the values: a command with the wrong number of joints, a non-finite position or velocity, a
///     position more than kMaxOutsideLimits outside DB's limits, a period outside
///     (0, kMaxPeriodNs] or an unknown status is rejected (counted invalid); targets slightly outside
///     DB's limits are clamped and counted;
///   - the sequence (SeqTracker, per followed writer): a duplicate or an older number is rejected
///     (counted stale); a JointCommand.seq gap counts as lost commands (their motion time is added
///     to this command's period, taken to be theirs too, for gaps of up to kMaxGapRepaired); a jump
///     no real loss explains (more than kMaxCommandRateHz times the time since the writer's last
///     command, plus kGapSlack) or a number going back is a restart of the writer's numbering, not
///     a loss;
///   - the playout takes the rest; a tracking command (COMMAND_TRACKING) gets a pending latency
///     record, stamped plant_receive_ns on arrival;
/// * the PD tick, then `clock.NowNs()`: plant_apply_ns of the commands this tick applied first
///   (LatencyRecord.superseded when a newer command was applied in the same tick);
/// * PlantState.transition: the reference's current vertex is a command of status
///   COMMAND_TRANSITION (also while it waits there for the next sample; false once the next command
///   is not a transition's, or the plant holds); PlantState.transitions counts its rising edges.
/// Latency records are made for tracking commands only (held commands carry no capture stamp).
/// Nothing allocates after construction.

#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "core/kinematics/kinematic_model.h"
#include "core/timing/seq_tracker.h"
#include "idl/joint_command.h"
#include "idl/latency_record.h"
#include "idl/plant_state.h"
#include "sim/plant/plant_controller.h"
#include "sim/plant/tick_clock.h"
#include "sim/plant/tick_scheduler.h"

namespace mimic::nodes {

namespace msg = mimic_msgs::msg;

/// The DDS writer a sample came from (its GUID, the SampleInfo's publication handle); all zeros
/// when unknown (one writer).
using WriterId = std::array<uint8_t, 16>;

/// A joint command as it reached the plant: the message, when (CLOCK_MONOTONIC ns), from whom.
struct PlantCommand {
  msg::JointCommand command;
  int64_t receive_ns = 0;
  WriterId writer{};
};

/// Counters since construction.
struct PlantCounters {
  uint64_t received = 0;           ///< commands taken (rejected ones included)
  uint64_t lost = 0;               ///< gaps in the followed writer's JointCommand.seq: lost on the
                                   ///< way, in a full queue, or rejected as invalid
  uint64_t clamped = 0;            ///< commands with a target outside DB's limits
  uint64_t rejected = 0;           ///< commands not applied: foreign + invalid + stale
  uint64_t foreign = 0;            ///< from a writer other than the one followed
  uint64_t invalid = 0;            ///< bad values (file comment)
  uint64_t stale = 0;              ///< the followed writer's duplicates and older numbers
  uint64_t seq_restarts = 0;       ///< the followed writer's numbering began again (or jumped)
  uint64_t writers = 0;            ///< writers followed (1 + switches)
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
  /// A seq gap counts as losses only up to this command rate times the time since the writer's
  /// previous command, plus kGapSlack (above any capture rate: DESIGN section 6).
  static constexpr double kMaxCommandRateHz = 5000.0;
  static constexpr uint64_t kGapSlack = 1000;
  /// Commands with a position further than this outside DB's limits are rejected, rad.
  static constexpr double kMaxOutsideLimits = 2.0 * M_PI;
  /// The longest JointCommand.period_ns accepted.
  static constexpr int64_t kMaxPeriodNs = 1'000'000'000;

  /// Loads DB into MuJoCo (PlantController); `clock` stamps plant_apply_ns and must outlive the
  /// core. Throws std::invalid_argument (a model with more joints than the messages hold, a bad
  /// config) or MujocoLoadError.
  PlantNodeCore(const KinematicModel& db, const PlantConfig& config, TickClock& clock);

  /// Whether the command reader's QoS has EXCLUSIVE ownership (DDS delivers only the strongest
  /// writer's samples; a new writer is then followed at once: file comment). Default false.
  void set_exclusive_ownership(bool exclusive) { exclusive_ownership_ = exclusive; }

  /// One tick: `commands` (those that arrived since the last Step, in arrival order) into the
  /// playout, the PD tick (and the physics of the `tick.skipped` ticks missed before it), the
  /// latency records of the commands it applied first and the state (file comment).
  PlantTickOutput Step(const Tick& tick, std::span<const PlantCommand> commands);

  const PlantCounters& counters() const { return counters_; }
  const PlantController& controller() const { return controller_; }
  const msg::PlantState& state() const { return state_; }
  /// JointCommand.seq of the newest command taken (0 before any).
  uint64_t last_command_seq() const { return last_command_seq_; }
  /// The writer followed (all zeros before any).
  const WriterId& followed_writer() const { return writer_; }

 private:
  struct Pending {  // a tracking command waiting for the tick that applies it
    int64_t vertex = 0;
    msg::LatencyRecord record;
  };
  static constexpr size_t kPending = 128;

  void Take(const PlantCommand& in, int64_t now_ns);
  bool FromFollowedWriter(const PlantCommand& in);
  bool Valid(const msg::JointCommand& c) const;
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
  // the writer followed, its sequence numbers, when it was last heard
  bool exclusive_ownership_ = false;
  const int64_t switch_after_ns_;
  bool have_writer_ = false;
  WriterId writer_{};
  int64_t writer_heard_ns_ = 0;  // any command of it
  int64_t seq_heard_ns_ = 0;     // its last command that passed the value checks
  SeqTracker seq_;
  // JointCommand.status of the playout's vertices, by vertex id modulo the size (only the newest
  // vertex is ever current, so a slot is not reused while its vertex can be)
  std::array<uint8_t, 128> vertex_status_{};
  bool in_transition_ = false;
  PlantCounters counters_;
};

}  // namespace mimic::nodes
