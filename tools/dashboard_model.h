#pragma once
/// The data behind mimic-dashboard, without DDS and without drawing: the samples of the mimic topics
/// go in (On*, with the CLOCK_MONOTONIC time they arrived), a DashboardView comes out (Snapshot) for
/// a renderer (dashboard_render.h) to draw. Thread-safe: the On* calls come from Fast DDS threads,
/// Snapshot from the drawing loop; one mutex, held briefly.
///
/// What it keeps, per topic: the arrival rate over the last kRateWindowNs, and a SeqTracker of the
/// sequence numbers (lost, out of order, restarts of the publisher). Per latency stage (stamps.idl):
/// the stage durations of the last `window_s` seconds (p50, p99, max) and a per-second history of the
/// p99. The stage durations come from mimic/latency (the whole chain, per applied command); while no
/// latency record arrives (no plant running) a stage is taken from the most downstream topic that
/// carries it (joint_command, body_pose, markers), and the view says which.
///
/// Fidelity (DESIGN section 10), when the model is given the joints to compare: body poses (capture
/// instant, angles) and plant states (tick, measured angles) go into a FidelityFeed
/// (nodes/fidelity_feed.h, as mimic-plant's status line has it) over the same window, from the first
/// tick that applies a tracking command (one plant state in kFidelityRobotEvery). And the body poses the limiter would reject, as seen on mimic/body_pose: a non-finite
/// angle, a capture stamp not after the previous pose's, a jump (a compared joint moving more than
/// kJumpTolerance from one pose to the next).
/// Clocks (nodes/clock_probe.h): the pongs of the dashboard's pings give each node's clock offset
/// from the dashboard's (the shortest of its recent round trips); a node whose offset exceeds
/// kClockOffsetThresholdNs is flagged, and so is every latency stage whose two stamps come from nodes
/// whose clocks differ by more than that (such a stage measures the clocks, not the pipeline).
/// Header-only (tools/*.cc are each an executable).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/fidelity/live_fidelity.h"
#include "core/timing/seq_tracker.h"
#include "idl/body_pose.h"
#include "idl/clock_probe.h"
#include "idl/joint_command.h"
#include "idl/latency_record.h"
#include "idl/marker_frame.h"
#include "idl/performer_model.h"
#include "idl/plant_state.h"
#include "nodes/clock_probe.h"
#include "nodes/fidelity_feed.h"

namespace mimic::tools {

namespace msg = mimic_msgs::msg;

/// The topics the dashboard subscribes to.
enum class Stream : int { kMarkers = 0, kBodyPose, kJointCommand, kPlantState, kLatency, kModel };
inline constexpr int kNumStreams = 6;
inline constexpr std::array<const char*, kNumStreams> kStreamTopics = {
    "mimic/markers", "mimic/body_pose", "mimic/joint_command", "mimic/plant_state", "mimic/latency", "mimic/model"};

/// The latency stages of DESIGN section 8, from consecutive stamps of StageStamps.
enum class Stage : int {
  kCapturePublish = 0,  ///< capture_ns -> publish_ns (replayer: collection latency, scheduling)
  kPublishIkStart,      ///< publish_ns -> ik_start_ns (transport, waiting in the ik's slot)
  kIkSolve,             ///< ik_start_ns -> ik_done_ns
  kIkToLimiter,         ///< ik_done_ns -> limiter_done_ns (transport, limiter)
  kLimiterToPlant,      ///< limiter_done_ns -> plant_receive_ns (transport)
  kReceiveToApply,      ///< plant_receive_ns -> plant_apply_ns (waiting for the 420 Hz tick)
  kEndToEnd,            ///< capture_ns -> plant_apply_ns
};
inline constexpr int kNumStages = 7;
inline constexpr std::array<const char*, kNumStages> kStageNames = {
    "capture->publish", "publish->ik start", "ik solve", "ik done->limiter done", "limiter->plant receive",
    "receive->PD apply", "end to end"};

/// Each stage's duration in ns, or nullopt when one of its two stamps is 0 (stage not reached).
inline std::array<std::optional<int64_t>, kNumStages> StageDurations(const msg::StageStamps& s) {
  const std::array<int64_t, 7> t = {s.capture_ns(),      s.publish_ns(),       s.ik_start_ns(),    s.ik_done_ns(),
                                    s.limiter_done_ns(), s.plant_receive_ns(), s.plant_apply_ns()};
  std::array<std::optional<int64_t>, kNumStages> d;
  for (int i = 0; i < 6; ++i) {
    if (t[i] != 0 && t[i + 1] != 0) d[i] = t[i + 1] - t[i];
  }
  if (t[0] != 0 && t[6] != 0) d[6] = t[6] - t[0];
  return d;
}

using mimic::SeqTracker;  // core/timing/seq_tracker.h

/// Values with their arrival times, the newest `capacity` kept (a ring preallocated once).
class TimedWindow {
 public:
  explicit TimedWindow(size_t capacity = 8192) : t_(capacity), v_(capacity) {}
  void Add(int64_t t_ns, double value) {
    t_[head_] = t_ns;
    v_[head_] = value;
    head_ = (head_ + 1) % t_.size();
    size_ = std::min(size_ + 1, t_.size());
  }
  /// The values that arrived after `since_ns`, oldest first.
  void ValuesSince(int64_t since_ns, std::vector<double>& out) const {
    out.clear();
    for (size_t i = 0; i < size_; ++i) {
      const size_t k = (head_ + t_.size() - size_ + i) % t_.size();
      if (t_[k] > since_ns) out.push_back(v_[k]);
    }
  }
  /// How many arrived after `since_ns`, and the first and last arrival times among them.
  size_t CountSince(int64_t since_ns, int64_t* first_ns, int64_t* last_ns) const {
    size_t n = 0;
    for (size_t i = 0; i < size_; ++i) {
      const size_t k = (head_ + t_.size() - size_ + i) % t_.size();
      if (t_[k] <= since_ns) continue;
      if (n == 0) *first_ns = t_[k];
      *last_ns = t_[k];
      ++n;
    }
    return n;
  }
  bool empty() const { return size_ == 0; }

 private:
  std::vector<int64_t> t_;
  std::vector<double> v_;
  size_t head_ = 0;
  size_t size_ = 0;
};

/// p50, p99, max and count of a set of values.
struct Summary {
  bool valid = false;  ///< false: no values
  double p50 = 0, p99 = 0, max = 0;
  size_t count = 0;
};

/// Nearest-rank percentiles of `values` (reordered).
inline Summary Summarise(std::vector<double>& values) {
  Summary s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  auto rank = [&](double p) {
    const auto k = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
    return values[std::clamp<size_t>(k, 1, values.size()) - 1];
  };
  s.valid = true;
  s.p50 = rank(50);
  s.p99 = rank(99);
  s.max = values.back();
  s.count = values.size();
  return s;
}

/// A per-second history of a value's p99: one entry per whole second, NaN for a second with none.
class SecondHistory {
 public:
  static constexpr size_t kLength = 240;
  void Add(int64_t t_ns, double value) {
    Advance(t_ns);
    current_.push_back(value);
  }
  /// Closes every second before the one `now_ns` is in.
  void Advance(int64_t now_ns) {
    const int64_t second = now_ns / 1'000'000'000;
    if (second_ < 0) second_ = second;
    while (second_ < second) {
      Push(current_.empty() ? std::nan("") : Summarise(current_).p99);
      current_.clear();
      // a long silence: the seconds between are empty
      if (second - second_ > static_cast<int64_t>(kLength)) second_ = second - static_cast<int64_t>(kLength);
      ++second_;
    }
  }
  /// Oldest first.
  const std::deque<double>& values() const { return history_; }

 private:
  void Push(double v) {
    history_.push_back(v);
    if (history_.size() > kLength) history_.pop_front();
  }
  int64_t second_ = -1;
  std::vector<double> current_;
  std::deque<double> history_;
};

/// A node of the pipeline as the dashboard sees it: through the DDS liveliness of its writers, and
/// their samples (DashboardModel::kNodeSampleAliveNs).
enum class NodeState { kNeverSeen, kAlive, kGone };

/// What the renderer draws. Latencies in ns, angles in rad, residuals in m.
struct DashboardView {
  int64_t now_ns = 0;
  double uptime_s = 0;  ///< since the dashboard started

  struct StreamView {
    const char* topic = "";
    uint64_t received = 0;
    double rate_hz = 0;
    double age_s = -1;  ///< since the newest sample; -1: none yet
    uint64_t dropped = 0, out_of_order = 0, duplicates = 0, restarts = 0;
    int alive_writers = 0, matched_writers = 0;
  };
  std::array<StreamView, kNumStreams> streams;

  struct StageView {
    Summary ns;                    ///< over the window
    const char* source = "";       ///< topic the values came from ("" when none)
    uint64_t negative = 0;         ///< negative durations seen from that source (clocks of different hosts)
    std::vector<double> history;   ///< per-second p99, ns, oldest first (NaN: none that second)
    /// the clocks of the stage's two nodes differ by more than kClockOffsetThresholdNs (by this much,
    /// ns, the later stamp's clock minus the earlier's); 0: not known to differ
    int64_t clock_skew_ns = 0;
  };
  std::array<StageView, kNumStages> stages;
  double window_s = 0;

  struct NodeView {
    const char* name = "";
    NodeState state = NodeState::kNeverSeen;
    uint64_t restarts = 0;  ///< times it came back after being gone
  };
  std::array<NodeView, 4> nodes;  ///< replayer, ik, limiter, plant

  /// A node's clock as the round trips show it, against the dashboard's.
  struct ClockView {
    std::string name;            ///< the responding participant's name (mimic-ik, ...)
    int64_t offset_ns = 0;       ///< its clock minus the dashboard's
    int64_t round_trip_ns = 0;   ///< of the round trip the offset comes from (uncertainty: half)
    bool flagged = false;        ///< |offset| > kClockOffsetThresholdNs: its stamps are not comparable
  };
  std::vector<ClockView> clocks;  ///< by name
  int64_t clock_threshold_ns = 0;

  struct IkView {
    bool valid = false;
    Summary iterations, residual_median_m, solve_ns;
    uint64_t reinitialisations = 0, held = 0, failed = 0;
    uint64_t frames_skipped = 0;  ///< BodyPose.frames_dropped of the newest pose
    uint64_t flips = 0;           ///< BodyPose.flips of the newest pose (the ik's, cumulative)
    uint32_t markers_used = 0;
  } ik;

  struct LimiterView {
    bool valid = false;
    uint8_t status = 0;           ///< JointCommand.status of the newest command (COMMAND_*)
    uint64_t saturations = 0;     ///< JointCommand.saturations of the newest command
    int saturated_now = 0;        ///< joints saturated in the newest command
    std::string saturated_names;  ///< their names, comma-separated
    uint64_t hold_commands = 0;        ///< COMMAND_HOLDING commands seen
    uint64_t transition_commands = 0;  ///< COMMAND_TRANSITION commands seen
  } limiter;

  struct PlantView {
    bool valid = false;
    bool holding = false;
    bool transition = false;     ///< PlantState.transition: a planned transition under way
    uint64_t transitions = 0;    ///< PlantState.transitions
    Summary tracking_error_rms;  ///< rad
    uint64_t missed_deadlines = 0, torque_saturations = 0, commands_clamped = 0;
    uint64_t commands_rejected = 0;  ///< PlantState.commands_rejected: foreign, invalid, stale
    double sim_time = 0;
  } plant;

  struct ModelView {
    bool valid = false;
    std::string name;
    uint32_t num_markers = 0;
    uint64_t seq = 0;
  } model;
  bool markers_valid = false;
  uint32_t markers_visible = 0, markers_total = 0;

  struct FidelityView {
    bool enabled = false;     ///< the model compares joints
    LiveFidelityView live;    ///< the window's figures (rad, s)
    std::string worst_name;   ///< name of live.worst_joint
  } fidelity;

  /// Body poses the limiter rejects or plans around, as seen on mimic/body_pose (since the start).
  struct BadPoseView {
    uint64_t non_finite = 0;    ///< a NaN or inf angle
    uint64_t out_of_order = 0;  ///< capture stamp not after the previous pose's
    uint64_t jumps = 0;         ///< a compared joint moved more than kJumpTolerance from the previous pose
  } bad_poses;
};

/// The limiter's state for people: tracking, HOLDING or TRANSITION (JointCommand.status).
inline const char* CommandStatusText(uint8_t status) {
  switch (status) {
    case msg::COMMAND_TRACKING: return "tracking";
    case msg::COMMAND_HOLDING: return "HOLDING";
    case msg::COMMAND_TRANSITION: return "TRANSITION";
    default: return "status?";
  }
}

inline const char* NodeStateText(NodeState s) {
  switch (s) {
    case NodeState::kAlive: return "alive";
    case NodeState::kGone: return "GONE";
    default: return "not seen";
  }
}

class DashboardModel {
 public:
  /// The window of the rates, ns.
  static constexpr int64_t kRateWindowNs = 2'000'000'000;
  /// rad from one body pose to the next: a jump (the limiter's default jump tolerance).
  static constexpr double kJumpTolerance = 0.25;
  /// Plant states compared for fidelity: one in this many.
  static constexpr uint64_t kFidelityRobotEvery = nodes::FidelityFeed::kDefaultRobotEvery;
  /// ns since a node's newest sample within which it counts alive whatever its writers' liveliness
  /// says (every node publishes at 50 Hz or more: its hold cadence, the frame rate, the PD rate).
  static constexpr int64_t kNodeSampleAliveNs = 1'000'000'000;
  /// ns of clock offset from which a node's stamps are flagged (chrony on a LAN keeps well under it).
  static constexpr int64_t kClockOffsetThresholdNs = 1'000'000;

  /// `window_s`: the sliding window of the latency, solver and fidelity statistics; `joint_names`:
  /// names of the joints in DB order (for saturated joints); `start_ns`: CLOCK_MONOTONIC at start;
  /// `fidelity_joints`: indices of the joints fidelity compares (DB's mocap joints), none: no fidelity.
  DashboardModel(double window_s, std::vector<std::string> joint_names, int64_t start_ns,
                 std::vector<int> fidelity_joints = {})
      : window_ns_(static_cast<int64_t>(window_s * 1e9)),
        joint_names_(std::move(joint_names)),
        start_ns_(start_ns),
        fidelity_joints_(std::move(fidelity_joints)),
        previous_pose_(joint_names_.size(), 0.0) {
    for (auto& row : stage_windows_) {
      for (auto& w : row) w = TimedWindow(4096);
    }
    if (!fidelity_joints_.empty()) {
      LiveFidelityConfig c;
      c.window = std::max(window_s, c.bucket);
      fidelity_ = std::make_unique<nodes::FidelityFeed>(fidelity_joints_, static_cast<int>(joint_names_.size()), c,
                                                        static_cast<int>(kFidelityRobotEvery));
    }
  }

  // Samples, with the time they arrived (CLOCK_MONOTONIC ns).
  void OnMarkers(const msg::MarkerFrame& m, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kMarkers, m.seq(), rx_ns);
    AddStages(Stream::kMarkers, m.stamps(), rx_ns);
    markers_valid_ = true;
    markers_total_ = m.num_markers();
    markers_visible_ = 0;
    for (uint32_t i = 0; i < std::min<uint32_t>(m.num_markers(), 128); ++i) markers_visible_ += m.markers()[i].visible();
  }
  void OnBodyPose(const msg::BodyPose& p, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kBodyPose, p.seq(), rx_ns);
    AddStages(Stream::kBodyPose, p.stamps(), rx_ns);
    ik_valid_ = true;
    if (p.status() == msg::POSE_REINITIALISED) ++reinitialisations_;
    if (p.status() == msg::POSE_HELD) ++held_;
    if (p.status() == msg::POSE_FAILED) ++failed_;
    iterations_.Add(rx_ns, p.iterations());
    if (p.status() != msg::POSE_FAILED) residual_.Add(rx_ns, p.residual_median());
    solve_.Add(rx_ns, static_cast<double>(p.solve_ns()));
    frames_skipped_ = p.frames_dropped();
    flips_ = p.flips();
    markers_used_ = p.markers_used();
    if (p.status() != msg::POSE_FAILED && p.num_joints() == joint_names_.size() && !joint_names_.empty()) {
      PoseForFidelity(p);
    }
  }
  void OnJointCommand(const msg::JointCommand& c, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kJointCommand, c.seq(), rx_ns);
    limiter_valid_ = true;
    limiter_status_ = c.status();
    if (c.status() == msg::COMMAND_HOLDING) ++hold_commands_;
    if (c.status() == msg::COMMAND_TRANSITION) ++transition_commands_;
    if (c.status() == msg::COMMAND_TRACKING) AddStages(Stream::kJointCommand, c.stamps(), rx_ns);
    saturations_ = c.saturations();
    saturated_mask_ = c.saturated();
  }
  void OnPlantState(const msg::PlantState& s, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kPlantState, s.seq(), rx_ns);
    plant_valid_ = true;
    plant_holding_ = s.holding();
    plant_transition_ = s.transition();
    plant_transitions_ = s.transitions();
    tracking_.Add(rx_ns, s.tracking_error_rms());
    missed_deadlines_ = s.missed_deadlines();
    torque_saturations_ = s.torque_saturations();
    commands_clamped_ = s.commands_clamped();
    commands_rejected_ = s.commands_rejected();
    sim_time_ = s.sim_time();
    // the robot's series from the first tick applying a tracking command, one plant state in
    // kFidelityRobotEvery (nodes/fidelity_feed.h)
    if (fidelity_) fidelity_->AddPlantState(s);
  }
  void OnLatency(const msg::LatencyRecord& r, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kLatency, r.seq(), rx_ns);
    AddStages(Stream::kLatency, r.stamps(), rx_ns);
  }
  void OnModel(const msg::PerformerModel& m, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    Arrived(Stream::kModel, m.seq(), rx_ns);
    model_valid_ = true;
    model_name_ = m.name().to_string();
    model_markers_ = m.num_markers();
    model_seq_ = m.seq();
  }

  /// A pong answering one of this dashboard's pings, arrived at `rx_ns` (nodes/clock_probe.h).
  void OnClockPong(const msg::ClockProbe& p, int64_t rx_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    clocks_[p.responder().to_string()].Add(nodes::ClockSampleOf(p, rx_ns));
  }

  /// The writers of `stream` now: matched, and alive by DDS liveliness (Reader::alive_writers).
  void SetWriters(Stream stream, int alive, int matched) {
    std::lock_guard<std::mutex> lock(mutex_);
    StreamState& s = streams_[static_cast<int>(stream)];
    if (s.alive > 0 && alive == 0) s.seq.WriterLost();
    s.alive = alive;
    s.matched = matched;
    if (alive > 0) s.ever_alive = true;
  }

  DashboardView Snapshot(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    DashboardView v;
    v.now_ns = now_ns;
    v.uptime_s = static_cast<double>(now_ns - start_ns_) * 1e-9;
    v.window_s = static_cast<double>(window_ns_) * 1e-9;
    const int64_t since = now_ns - window_ns_;

    for (int i = 0; i < kNumStreams; ++i) {
      const StreamState& s = streams_[i];
      auto& out = v.streams[i];
      out.topic = kStreamTopics[i];
      out.received = s.received;
      int64_t first = 0, last = 0;
      const size_t n = s.arrivals.CountSince(now_ns - kRateWindowNs, &first, &last);
      // over the window's arrivals, and 0 once the topic has been silent for 3 of its periods (>= 0.5 s)
      out.rate_hz = 0;
      if (n >= 2 && last > first) {
        const double period_ns = static_cast<double>(last - first) / static_cast<double>(n - 1);
        if (static_cast<double>(now_ns - last) <= std::max(5e8, 3 * period_ns)) out.rate_hz = 1e9 / period_ns;
      }
      // a sample may arrive (on a DDS thread) just after `now_ns` was taken
      out.age_s = s.received ? static_cast<double>(std::max<int64_t>(now_ns - s.last_rx_ns, 0)) * 1e-9 : -1;
      out.dropped = s.seq.dropped();
      out.out_of_order = s.seq.out_of_order();
      out.duplicates = s.seq.duplicates();
      out.restarts = s.seq.restarts();
      out.alive_writers = s.alive;
      out.matched_writers = s.matched;
    }

    // each stage from the most downstream topic that has it in the window
    static constexpr std::array<Stream, 4> kSources = {Stream::kLatency, Stream::kJointCommand, Stream::kBodyPose,
                                                       Stream::kMarkers};
    for (int st = 0; st < kNumStages; ++st) {
      auto& out = v.stages[st];
      for (size_t k = 0; k < kSources.size(); ++k) {
        stage_windows_[k][st].ValuesSince(since, scratch_);
        if (scratch_.empty()) continue;
        out.ns = Summarise(scratch_);
        out.source = kStreamTopics[static_cast<int>(kSources[k])];
        stage_history_[k][st].Advance(now_ns);
        out.history.assign(stage_history_[k][st].values().begin(), stage_history_[k][st].values().end());
        out.negative = negative_[k][st];
        break;
      }
    }

    // nodes by the liveliness of the writers they own
    const std::array<std::pair<const char*, std::array<Stream, 2>>, 4> owners = {{
        {"replayer", {Stream::kMarkers, Stream::kMarkers}},
        {"ik", {Stream::kBodyPose, Stream::kBodyPose}},
        {"limiter", {Stream::kJointCommand, Stream::kJointCommand}},
        {"plant", {Stream::kPlantState, Stream::kLatency}},
    }};
    for (size_t i = 0; i < owners.size(); ++i) {
      const StreamState& a = streams_[static_cast<int>(owners[i].second[0])];
      const StreamState& b = streams_[static_cast<int>(owners[i].second[1])];
      // a writer whose samples arrive is alive (each write asserts it), also before DDS has told
      // its liveliness: that callback can come seconds after the first samples on a loaded host
      const auto sending = [&](const StreamState& s) {
        return s.received > 0 && now_ns - s.last_rx_ns < kNodeSampleAliveNs;
      };
      NodeState state = NodeState::kNeverSeen;
      if (a.alive > 0 || b.alive > 0 || sending(a) || sending(b)) {
        state = NodeState::kAlive;
      } else if (a.ever_alive || b.ever_alive || a.received > 0 || b.received > 0) {
        state = NodeState::kGone;
      }
      if (node_state_[i] == NodeState::kGone && state == NodeState::kAlive) ++node_restarts_[i];
      node_state_[i] = state;
      v.nodes[i] = {owners[i].first, state, node_restarts_[i]};
    }

    // clocks: each node's offset; a stage between two nodes whose clocks differ is flagged
    v.clock_threshold_ns = kClockOffsetThresholdNs;
    std::array<std::optional<int64_t>, 4> node_offset;  // replayer, ik, limiter, plant
    for (const auto& [name, filter] : clocks_) {
      const auto e = filter.Estimate();
      if (!e) continue;
      v.clocks.push_back({name, e->offset_ns, e->round_trip_ns, std::abs(e->offset_ns) > kClockOffsetThresholdNs});
      const int node = NodeOfParticipant(name);
      if (node >= 0) node_offset[static_cast<size_t>(node)] = e->offset_ns;
    }
    // the nodes that stamp each stage's two ends (stamps.idl): replayer 0, ik 1, limiter 2, plant 3
    static constexpr std::array<std::pair<int, int>, kNumStages> kStageNodes = {
        {{0, 0}, {0, 1}, {1, 1}, {1, 2}, {2, 3}, {3, 3}, {0, 3}}};
    for (int st = 0; st < kNumStages; ++st) {
      const auto& from = node_offset[static_cast<size_t>(kStageNodes[st].first)];
      const auto& to = node_offset[static_cast<size_t>(kStageNodes[st].second)];
      if (from && to && std::abs(*to - *from) > kClockOffsetThresholdNs) v.stages[st].clock_skew_ns = *to - *from;
    }

    v.ik.valid = ik_valid_;
    iterations_.ValuesSince(since, scratch_);
    v.ik.iterations = Summarise(scratch_);
    residual_.ValuesSince(since, scratch_);
    v.ik.residual_median_m = Summarise(scratch_);
    solve_.ValuesSince(since, scratch_);
    v.ik.solve_ns = Summarise(scratch_);
    v.ik.reinitialisations = reinitialisations_;
    v.ik.held = held_;
    v.ik.failed = failed_;
    v.ik.frames_skipped = frames_skipped_;
    v.ik.flips = flips_;
    v.ik.markers_used = markers_used_;

    v.limiter.valid = limiter_valid_;
    v.limiter.status = limiter_status_;
    v.limiter.saturations = saturations_;
    v.limiter.saturated_now = std::popcount(saturated_mask_);
    for (size_t j = 0; j < 32; ++j) {
      if (!(saturated_mask_ & (1u << j))) continue;
      if (!v.limiter.saturated_names.empty()) v.limiter.saturated_names += ",";
      v.limiter.saturated_names += j < joint_names_.size() ? joint_names_[j] : "joint " + std::to_string(j);
    }
    v.limiter.hold_commands = hold_commands_;
    v.limiter.transition_commands = transition_commands_;

    v.plant.valid = plant_valid_;
    v.plant.holding = plant_holding_;
    v.plant.transition = plant_transition_;
    v.plant.transitions = plant_transitions_;
    tracking_.ValuesSince(since, scratch_);
    v.plant.tracking_error_rms = Summarise(scratch_);
    v.plant.missed_deadlines = missed_deadlines_;
    v.plant.torque_saturations = torque_saturations_;
    v.plant.commands_clamped = commands_clamped_;
    v.plant.commands_rejected = commands_rejected_;
    v.plant.sim_time = sim_time_;

    v.model = {model_valid_, model_name_, model_markers_, model_seq_};
    v.fidelity.enabled = fidelity_ != nullptr;
    if (fidelity_) {
      v.fidelity.live = fidelity_->View();
      const int w = v.fidelity.live.worst_joint;
      if (w >= 0 && w < static_cast<int>(joint_names_.size())) v.fidelity.worst_name = joint_names_[w];
    }
    v.bad_poses = bad_poses_;
    v.markers_valid = markers_valid_;
    v.markers_visible = markers_visible_;
    v.markers_total = markers_total_;
    return v;
  }

 private:
  struct StreamState {
    uint64_t received = 0;
    int64_t last_rx_ns = 0;
    SeqTracker seq;
    TimedWindow arrivals{8192};
    int alive = 0, matched = 0;
    bool ever_alive = false;
  };

  // the pose's counts of bad poses, and its angles into the fidelity window
  void PoseForFidelity(const msg::BodyPose& p) {
    const size_t n = joint_names_.size();
    const double* q = p.joint_angles().data();
    for (size_t j = 0; j < n; ++j) {
      if (!std::isfinite(q[j])) {
        ++bad_poses_.non_finite;
        return;
      }
    }
    const int64_t t = p.stamps().capture_ns();
    if (have_previous_pose_ && t <= previous_capture_ns_) {
      ++bad_poses_.out_of_order;
      return;
    }
    if (have_previous_pose_) {
      for (int j : fidelity_joints_) {
        if (std::abs(q[j] - previous_pose_[j]) > kJumpTolerance) {
          ++bad_poses_.jumps;
          break;
        }
      }
    }
    have_previous_pose_ = true;
    previous_capture_ns_ = t;
    std::copy_n(q, n, previous_pose_.begin());
    if (fidelity_) fidelity_->AddPose(p);
  }

  // the pipeline node a participant name belongs to (0 replayer, 1 ik, 2 limiter, 3 plant), -1 none
  static int NodeOfParticipant(const std::string& name) {
    static constexpr std::array<const char*, 4> kNames = {"mimic-replayer", "mimic-ik", "mimic-limiter", "mimic-plant"};
    for (size_t i = 0; i < kNames.size(); ++i) {
      if (name == kNames[i]) return static_cast<int>(i);
    }
    return -1;
  }

  void Arrived(Stream stream, uint64_t seq, int64_t rx_ns) {
    StreamState& s = streams_[static_cast<int>(stream)];
    ++s.received;
    s.last_rx_ns = rx_ns;
    s.seq.Observe(seq);
    s.arrivals.Add(rx_ns, 0);
  }
  // the stage durations of one message into the windows of its source topic
  void AddStages(Stream source, const msg::StageStamps& stamps, int64_t rx_ns) {
    int k = 0;
    switch (source) {
      case Stream::kLatency: k = 0; break;
      case Stream::kJointCommand: k = 1; break;
      case Stream::kBodyPose: k = 2; break;
      default: k = 3; break;
    }
    const auto d = StageDurations(stamps);
    for (int st = 0; st < kNumStages; ++st) {
      if (!d[st]) continue;
      stage_windows_[k][st].Add(rx_ns, static_cast<double>(*d[st]));
      stage_history_[k][st].Add(rx_ns, static_cast<double>(*d[st]));
      if (*d[st] < 0) ++negative_[k][st];
    }
  }

  std::mutex mutex_;
  int64_t window_ns_;
  std::vector<std::string> joint_names_;
  int64_t start_ns_;
  std::array<StreamState, kNumStreams> streams_;
  std::array<std::array<TimedWindow, kNumStages>, 4> stage_windows_;   // [source][stage]
  std::array<std::array<SecondHistory, kNumStages>, 4> stage_history_;
  std::array<std::array<uint64_t, kNumStages>, 4> negative_{};  // negative durations [source][stage]
  std::map<std::string, nodes::ClockOffsetFilter> clocks_;  // by responder name
  std::array<NodeState, 4> node_state_{};
  std::array<uint64_t, 4> node_restarts_{};
  std::vector<double> scratch_;

  bool ik_valid_ = false;
  TimedWindow iterations_, residual_, solve_;
  uint64_t reinitialisations_ = 0, held_ = 0, failed_ = 0, frames_skipped_ = 0, flips_ = 0;
  uint32_t markers_used_ = 0;

  bool limiter_valid_ = false;
  uint8_t limiter_status_ = 0;
  uint64_t saturations_ = 0, hold_commands_ = 0, transition_commands_ = 0;
  uint32_t saturated_mask_ = 0;

  bool plant_valid_ = false, plant_holding_ = false, plant_transition_ = false;
  uint64_t plant_transitions_ = 0;
  TimedWindow tracking_;
  uint64_t missed_deadlines_ = 0, torque_saturations_ = 0, commands_clamped_ = 0, commands_rejected_ = 0;
  double sim_time_ = 0;

  bool model_valid_ = false;
  std::string model_name_;
  uint32_t model_markers_ = 0;
  uint64_t model_seq_ = 0;

  bool markers_valid_ = false;
  uint32_t markers_visible_ = 0, markers_total_ = 0;

  std::vector<int> fidelity_joints_;
  std::unique_ptr<nodes::FidelityFeed> fidelity_;
  DashboardView::BadPoseView bad_poses_;
  std::vector<double> previous_pose_;  // (joints) the previous pose that was not bad
  int64_t previous_capture_ns_ = 0;
  bool have_previous_pose_ = false;
};

}  // namespace mimic::tools
