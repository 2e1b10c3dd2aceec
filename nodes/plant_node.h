#pragma once
/// mimic-plant: mimic/joint_command -> PlantController (sim/plant: playout, 420 Hz PD, MuJoCo) ->
/// mimic/plant_state and mimic/latency.
///
/// Threads:
/// * Fast DDS delivers every joint command, stamped on arrival (plant_receive_ns), into a bounded
///   queue (every command counts: each gets a latency record);
/// * the PD loop (the thread that calls Run) ticks at 420 Hz on absolute deadlines (TickScheduler):
///   it drains the queue and runs one PlantNodeCore::Step (playout, PD tick, latency records and
///   state: plant_core.h), and queues the records and the state. It never waits on DDS, never
///   allocates, never prints;
/// * a publishing thread writes the records and the (decimated) states, and prints the status line:
///   rate, commands dropped (gaps in JointCommand.seq: lost on the way or in a full queue), commands
///   rejected (from a writer other than the one followed, bad values: plant_core.h), latency
///   capture -> applied, PD period jitter, missed deadlines, tracking error, and the robot's fidelity
///   over the status period: its measured angles against the performer's (mimic/body_pose, which
///   the plant reads for this alone, when it prints status lines) at lag 0 and at the best lag, RMS over DB's mocap joints
///   (FidelityFeed, as mimic-dashboard shows it). Fast DDS hands the body poses to the publishing
///   thread through a queue; the PD loop never sees them.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/kinematics/kinematic_model.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/fidelity_feed.h"
#include "nodes/handover_queue.h"
#include "nodes/node_options.h"
#include "nodes/observer_reader.h"
#include "nodes/plant_core.h"
#include "nodes/status.h"
#include "nodes/topics.h"
#include "sim/plant/tick_scheduler.h"

namespace mimic::nodes {

struct PlantNodeConfig {
  NodeOptions node;          ///< DDS, status, duration
  PlantConfig plant;         ///< PD law, physics, playout, hold timeout
  int state_every = 1;       ///< publish the state every N ticks (1: 420 Hz)
  /// ns before each tick's deadline the PD loop stops sleeping and polls the clock (MonotonicTickClock):
  /// it hides the host's timer wake-up latency up to this much, at the cost of that CPU time per tick
  int64_t spin_ns = MonotonicTickClock::kDefaultSpinNs;
  int rt_priority = 30;      ///< SCHED_FIFO priority of the PD loop, 1-99, with memory locked
                             ///< (EnterRealtime; if not permitted, a warning and the normal
                             ///< scheduler); 0 keeps the normal scheduler

  /// Throws std::invalid_argument naming the field.
  void Validate(int num_joints) const;
};

class PlantNode {
 public:
  /// Loads DB into MuJoCo and creates the participant, readers and writers. Throws DdsError,
  /// MujocoLoadError or std::invalid_argument naming what is wrong.
  PlantNode(const KinematicModel& db, const PlantNodeConfig& config);
  ~PlantNode();

  /// The start-up line: domain, transport, the PD loop's settings.
  std::string Banner() const;
  /// Runs the PD loop until a stop is requested or the configured duration has passed.
  void Run();
  /// One line with the totals of the run.
  std::string Summary() const;

  int64_t ticks() const { return ticks_.load(); }
  int64_t missed_deadlines() const { return missed_.load(); }
  uint64_t commands_received() const { return received_.load(); }
  uint64_t latency_records() const { return records_.load(); }
  /// Commands not applied: foreign + invalid + stale (PlantCounters).
  uint64_t commands_rejected() const { return rejected_.load(); }
  /// Commands from a writer other than the one followed.
  uint64_t commands_foreign() const { return foreign_.load(); }
  /// Commands with bad values (PlantCounters::invalid).
  uint64_t commands_invalid() const { return invalid_.load(); }
  /// The followed writer's duplicates and older numbers (PlantCounters::stale).
  uint64_t commands_stale() const { return stale_.load(); }
  /// Gaps in the followed writer's JointCommand.seq (PlantCounters::lost).
  uint64_t commands_lost() const { return lost_.load(); }
  /// JointCommand.seq of the newest command taken (0 before any).
  uint64_t last_command_seq() const { return last_seq_.load(); }
  const Reader<JointCommandTopic>& command_reader() const { return command_reader_; }
  const Writer<LatencyTopic>& latency_writer() const { return latency_writer_; }
  const Writer<PlantStateTopic>& state_writer() const { return state_writer_; }

 private:
  void RunTick(const Tick& tick);
  void Publish();

  PlantNodeConfig config_;
  MonotonicTickClock clock_;
  PlantNodeCore core_;
  TickScheduler scheduler_;
  // hand-over queues (before the DDS entities, which use them from their threads)
  HandoverQueue<PlantCommand, 128> incoming_;
  HandoverQueue<msg::LatencyRecord, 512> records_out_;
  HandoverQueue<msg::PlantState, 512> states_out_;
  HandoverQueue<msg::BodyPose, 256> poses_in_;  // the performer, for the status line's fidelity
  std::unique_ptr<FidelityFeed> fidelity_;      // over the status period (none without status lines)
  Participant participant_;
  ClockResponder clock_responder_;  // the dashboard's clock round trips (clock_responder.h)
  Reader<JointCommandTopic> command_reader_;
  std::unique_ptr<ObserverReader<BodyPoseTopic>> pose_reader_;  // with status lines only; either ownership
  Writer<PlantStateTopic> state_writer_;
  Writer<LatencyTopic> latency_writer_;
  // the PD loop's batch of arrived commands
  std::array<PlantCommand, 128> batch_{};
  // counters shared with the publishing thread
  std::atomic<int64_t> ticks_{0}, missed_{0};
  std::atomic<uint64_t> received_{0}, lost_{0}, clamped_{0}, rejected_{0}, records_{0};
  std::atomic<uint64_t> foreign_{0}, invalid_{0}, stale_{0}, writers_{0}, last_seq_{0};
  std::atomic<bool> publishing_{true};
  std::thread publisher_;
};

}  // namespace mimic::nodes
