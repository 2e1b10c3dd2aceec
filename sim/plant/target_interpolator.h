#pragma once
/// Targets for the 420 Hz PD loop from joint commands that arrive at the capture rate (about
/// 100-500 Hz, with transport jitter): a small playout buffer on the motion's own timeline.
///
/// Each command is a vertex of a polyline: its target (clamped into DB's position limits, the
/// plant's own guard) placed its period (the motion time since the previous command) after the
/// previous vertex. The first command after Reset starts from the current reference; the first one
/// of a run (after Reset, or after the play-head stopped for want of commands) lasts at least the
/// target lag below, so that the play-head starts the run with that lag. A play-head
/// moves along the polyline at real time, one tick per tick, and the reference of a tick is the
/// polyline at the play-head: the motion keeps its timing exactly, its velocity changes only where
/// the limiter changed it, and the 120 Hz -> 420 Hz resampling adds no ripple.
///
/// Right after the arrivals of a tick the play-head trails the newest vertex by the mean command
/// period plus a margin (1.5 ticks by default), so that a command seen up to a tick late (arrivals are seen
/// at tick boundaries) is still in time, and a command is applied about that margin after it
/// arrives. It keeps that lag by playing at the rate at which the commands bring motion time
/// (measured within runs, over about 100 arrivals) corrected by the lag error (the lag smoothed over
/// arrivals, brought back over 0.25 s), at 1 -+ 10 % at most, and never faster than DB's velocity
/// limits allow on the current segment. A backlog that would apply the newest command more than
/// `resync` (2 ticks by default) after the margin (a late burst of commands, a run restarted on a
/// late command, commands that bring motion time faster than real time) is not played out late: at
/// that tick the play-head skips ahead to the margin before the vertex preceding the newest, the
/// vertices it passes over count as applied, and the reference heads from where it is in a straight
/// line for the vertex now ahead (within the velocity limits: no jump). So, unless the velocity
/// limits hold the play-head back, every command is applied within about margin + resync of its
/// arrival, however the arrivals bunch, and the lag stays under the newest command's period (at
/// the start of a run: the target lag) + margin + resync.
///
/// If no command comes, the play-head stops at the newest vertex: the reference holds the last
/// target (the plant holds its posture); the next command continues from there. Time is counted in
/// ticks; nothing allocates after construction.

#include <cstdint>
#include <span>
#include <vector>

namespace mimic {

struct TargetInterpolatorConfig {
  double margin = 1.5 / 420.0;  ///< s the play-head keeps behind the newest vertex beyond a period
  double adapt_time = 0.25;     ///< s over which the lag is brought back to its target
  double max_rate_change = 0.1; ///< the play-head runs at 1 -+ this at most
  double resync = 2.0 / 420.0;  ///< s a command may be applied later than the margin before the
                                ///< play-head skips ahead (> 0; arrivals bunch by about a tick anyway)
  int capacity = 32;            ///< vertices kept; older ones are passed over (play-head jumps)
};

class TargetInterpolator {
 public:
  /// Per-joint position limits (rad) and velocity limits (rad/s, 0 = none), all the same size;
  /// `tick_period` in s (1/420). Throws std::invalid_argument for inconsistent arguments.
  TargetInterpolator(std::vector<double> lower, std::vector<double> upper, std::vector<double> velocity,
                     double tick_period, const TargetInterpolatorConfig& config = {});

  int num_joints() const { return static_cast<int>(lower_.size()); }

  /// Holds `q` (clamped), at rest, with no vertex.
  void Reset(std::span<const double> q);
  /// A new target (num_joints() angles, rad) `period` s (> 0, at least a microsecond) after the
  /// previous one. Returns the vertex id (1, 2, ...) and, in `clamped`, how many joints were outside
  /// the limits. A non-finite angle keeps the previous target of that joint (and counts as clamped).
  int64_t AddTarget(std::span<const double> target, double period, int* clamped = nullptr);
  /// Moves on by `ticks` ticks (>= 1); reference() is then the reference of the current tick. The
  /// commands added since the last call count as arrived at its first tick.
  void Advance(int64_t ticks = 1);

  /// The reference, rad (inside the position limits).
  std::span<const double> reference() const { return ref_; }
  /// Its velocity, rad/s.
  std::span<const double> reference_velocity() const { return ref_vel_; }
  /// The newest vertex whose target the reference already depends on (0: none): vertex k is applied
  /// from the tick at which the play-head passes vertex k-1.
  int64_t applied_through() const { return applied_through_; }
  /// The vertex the play-head is moving towards (or has stopped at); vertices applied at the same
  /// tick with a smaller id were passed over within one tick.
  int64_t current_vertex() const { return current_vertex_; }
  /// Whether the play-head has stopped at the newest vertex (no newer command yet).
  bool stalled() const { return stalled_; }
  /// Motion time from the play-head to the newest vertex, s.
  double lag() const;
  /// The lag the play-head keeps right after the arrivals of a tick, s: the mean command period + the
  /// margin.
  double target_lag() const { return mean_period_ + config_.margin; }
  /// How often the play-head skipped ahead to the target lag since construction.
  int64_t resyncs() const { return resyncs_; }

 private:
  int Slot(int i) const { return (head_ + i) % config_.capacity; }  // i-th oldest vertex
  double* Q(int slot) { return &q_[static_cast<size_t>(slot) * lower_.size()]; }
  const double* Q(int slot) const { return &q_[static_cast<size_t>(slot) * lower_.size()]; }
  void Resynchronise();
  void Evaluate(double rate);

  std::vector<double> lower_, upper_, vmax_;
  double tick_period_;
  TargetInterpolatorConfig config_;
  // vertices: a ring of (time, target, id), oldest first; the play-head is in [tau(0), tau(count-1)]
  std::vector<double> tau_, q_;
  std::vector<int64_t> id_;
  int head_ = 0, count_ = 0;
  int64_t next_id_ = 1;
  double play_ = 0.0;  // play-head, s of motion time
  double mean_period_;
  double lag_estimate_ = 0.0;  // lag right after arrivals, smoothed
  double rate_ = 1.0;          // play rate until the next arrival
  std::vector<double> ref_, ref_vel_;
  int64_t applied_through_ = 0;
  int64_t current_vertex_ = 0;
  bool stalled_ = true;
  bool arrived_ = false;    // commands came since the last Advance
  bool run_start_ = false;  // and the first of them started a run
  int64_t resyncs_ = 0;
  double arrived_motion_ = 0.0;     // motion time the commands since the last Advance brought, s
  int64_t ticks_since_arrival_ = 0;
  double motion_per_arrival_ = 0.0, time_per_arrival_ = 0.0;  // smoothed over the arrivals of a run
};

}  // namespace mimic
