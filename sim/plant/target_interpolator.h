#pragma once
/// Targets for the 420 Hz PD loop from joint commands that arrive at the capture rate (about
/// 100-500 Hz, with transport jitter), with the least delay: each command is used from the first tick
/// after it arrives, and between commands the reference extrapolates the motion instead of waiting
/// for the next one.
///
/// Each command is a vertex: its target (clamped into DB's position limits, the plant's own guard)
/// placed its period (the motion time since the previous command) after the previous vertex on the
/// motion's timeline. A play-head moves along that timeline at real time (within 1 -+ 10 %, see
/// below), and the reference of a tick is the sum of two smooth parts:
///
/// * the prediction C(play-head): the quadratic through the newest three vertices of the run (their
///   positions only: velocity and acceleration at the newest vertex, for any spacing; the command's
///   velocity field is not needed), velocity clamped into DB's velocity limit and acceleration into
///   DB's acceleration limit. Before the newest vertex this is the motion just received, beyond it
///   the motion continued at its current acceleration. A stream of constant acceleration (a ramp, a
///   steady swing) is therefore reproduced exactly, at zero lag. Once the play-head has run for
///   `mean command period + margin` past the point where it stood when the newest vertex arrived
///   with no newer one, the prediction brakes (velocity to zero, C2, over one mean command period)
///   and then holds: the reference stops near the last target when commands stop;
/// * a correction blend B(t): when a command changes the prediction under the play-head (or the
///   play-head skips, or a guard below acts), the difference between the reference as it is
///   (position, velocity, acceleration) and the new prediction is taken away by a quintic over
///   `blend` s. B is C2 at both ends, so the reference keeps a continuous velocity and acceleration
///   at every command boundary (no 420 Hz ripple, no jerk impulse) and rejoins the prediction.
///
/// The reference is C2 in time except where a guard acts: every tick its velocity is clamped into
/// DB's velocity limit and, with DB's acceleration limit, to the speed from which it can still brake
/// before a position limit (so it does not run into a limit), its step follows that velocity, its
/// position stays inside the limits, and the blend restarts from the guarded state.
///
/// Timing: at the arrival of a command the play-head trails its vertex by `lag` (2.5 ms by default:
/// it then runs past the newest vertex and extrapolates until the next one arrives). It keeps that lag by playing
/// at the rate at which the commands bring motion time (measured within runs, over about 100
/// arrivals) corrected by the lag error (the lag at the arrival instants, smoothed over arrivals,
/// brought back over `adapt_time`), at 1 -+ `max_rate_change`; the rate glides to a new value over
/// `rate_time`, so that its changes keep the velocity continuous too. A play-head more than `resync` behind that lag (a burst
/// of commands, periods that bring motion time faster than real time), or one whose smoothed lag is
/// more than `resync_back` ahead of it (commands lost on the way, periods too short), skips to it;
/// the blend keeps the reference smooth. The newest vertex is applied from the first tick after it
/// arrives; older vertices that arrived with it in the same tick are passed over (superseded).
///
/// A run starts at the first command after Reset or after the reference has stopped for want of
/// commands: the prediction then has only the new vertex (held at rest) and the blend moves the
/// reference there from where it stands; the next commands bring velocity and acceleration back.
/// Time is counted in ticks; nothing allocates after construction.

#include <cstdint>
#include <span>
#include <vector>

namespace mimic {

struct TargetInterpolatorConfig {
  /// s of motion time the play-head trails a vertex at its arrival (>= 0). 0 is the least delay;
  /// 2.5 ms (about a quarter of a command period) halves the jerk that the noise of the commands
  /// brings, at 0.5 ms of effective lag (tests/bench/playout_benchmark, BM_PlayoutSettings)
  double lag = 2.5e-3;
  /// s over which a correction is blended in (> 0): longer is smoother and follows the noise of the
  /// commands less, shorter follows sudden changes sooner (the same benchmark)
  double blend = 40e-3;
  double margin = 1.5 / 420.0;    ///< s beyond one mean command period that the prediction keeps
                                  ///< full speed after an arrival before it brakes (>= 0)
  double acceleration_gain = 1.0; ///< weight of the acceleration estimate in the prediction, 0-1
                                  ///< (0: linear extrapolation)
  double adapt_time = 0.25;       ///< s over which the lag is brought back to its target
  double rate_time = 0.05;        ///< s over which the play rate glides to a new value (> 0)
  double max_rate_change = 0.1;   ///< the play-head runs at 1 -+ this at most
  double resync = 2.0 / 420.0;    ///< s behind `lag` at which the play-head skips ahead (> 0)
  double resync_back = 3.0 / 96.0;  ///< s ahead of `lag` (smoothed) at which it skips back (> 0)
};

class TargetInterpolator {
 public:
  /// Per-joint position limits (rad), velocity limits (rad/s, 0 = none) and acceleration limits
  /// (rad/s^2, 0 = none; they bound the acceleration estimate of the prediction), all the same size;
  /// `tick_period` in s (1/420). Throws std::invalid_argument for inconsistent arguments or config.
  TargetInterpolator(std::vector<double> lower, std::vector<double> upper, std::vector<double> velocity,
                     std::vector<double> acceleration, double tick_period,
                     const TargetInterpolatorConfig& config = {});

  int num_joints() const { return static_cast<int>(lower_.size()); }

  /// Holds `q` (clamped), at rest, with no vertex.
  void Reset(std::span<const double> q);
  /// A new target (num_joints() angles, rad) `period` s (> 0, at least a microsecond) after the
  /// previous one, which arrived `age` s (>= 0) before the next Advance (the arrival's place inside
  /// the tick: the play-head is timed on the arrivals, not on the tick grid). Returns the vertex id
  /// (1, 2, ...) and, in `clamped`, how many joints were outside the limits. A non-finite angle keeps
  /// the previous target of that joint (and counts as clamped).
  int64_t AddTarget(std::span<const double> target, double period, int* clamped = nullptr, double age = 0.0);
  /// Moves on by `ticks` ticks (>= 1); reference() is then the reference of the current tick. The
  /// commands added since the last call count as arrived at its first tick.
  void Advance(int64_t ticks = 1);

  /// The reference, rad (inside the position limits).
  std::span<const double> reference() const { return ref_; }
  /// Its velocity, rad/s (inside the velocity limits).
  std::span<const double> reference_velocity() const { return ref_vel_; }
  /// Its acceleration, rad/s^2.
  std::span<const double> reference_acceleration() const { return ref_acc_; }
  /// The newest vertex whose target the reference already depends on (0: none).
  int64_t applied_through() const { return applied_through_; }
  /// The vertex the prediction comes from (the newest one); vertices applied at the same tick with
  /// a smaller id were passed over.
  int64_t current_vertex() const { return current_vertex_; }
  /// Whether the reference has stopped for want of commands (or has had none since Reset).
  bool stalled() const { return stalled_; }
  /// Motion time from the play-head to the newest vertex, s (negative while extrapolating).
  double lag() const { return have_vertex_ ? tau_[0] - play_ : 0.0; }
  /// The lag the play-head keeps right after the arrivals of a tick, s.
  double target_lag() const { return config_.lag; }
  /// The mean motion time between commands, s.
  double mean_period() const { return mean_period_; }
  /// How often the play-head skipped (ahead or back) since construction.
  int64_t resyncs() const { return resyncs_; }
  /// Ticks at which a position or velocity guard changed the reference, since construction.
  int64_t guarded_ticks() const { return guarded_ticks_; }

 private:
  // the newest vertices of the run, newest first: motion time and targets
  static constexpr int kHistory = 3;
  double* Q(int i) { return &q_[static_cast<size_t>(i) * lower_.size()]; }
  const double* Q(int i) const { return &q_[static_cast<size_t>(i) * lower_.size()]; }
  void Predict();
  void Prediction(int j, double sigma, double* c, double* cd, double* cdd) const;
  void StartBlend(int j, double r, double rd, double rdd);
  void Step(double dt);

  std::vector<double> lower_, upper_, vmax_, amax_;
  double tick_period_;
  TargetInterpolatorConfig config_;
  // vertices
  std::vector<double> q_;       // (kHistory x n)
  double tau_[kHistory] = {};   // s of motion time
  int history_ = 0;             // vertices of the run kept (<= kHistory)
  bool have_vertex_ = false;
  int64_t next_id_ = 1;
  // the prediction from the newest vertex: c(s) = q + v s + a s^2 / 2 up to s = brake_at_, then a
  // braking quartic over brake_time_ to rest at hold_
  std::vector<double> pq_, pv_, pa_;  // (n) at the newest vertex
  std::vector<double> bq_, bv_, ba_;  // (n) where braking starts
  std::vector<double> hold_;          // (n) where it ends
  double brake_at_ = 0.0, brake_time_ = 0.0;
  // the correction blend per joint: a quintic in time since its start
  std::vector<double> b0_, b1_, b2_, b3_, b4_, b5_;  // (n) coefficients
  std::vector<double> blend_age_;                    // (n) s
  // timeline
  double play_ = 0.0;
  double mean_period_;
  double lag_estimate_ = 0.0;
  double rate_ = 1.0, rate_target_ = 1.0;
  double newest_age_ = 0.0;    // s since the newest vertex arrived, at the next Advance
  double previous_age_ = 0.0;  // the same for the newest vertex of the previous arrivals
  bool arrived_ = false, run_start_ = false;
  double arrived_motion_ = 0.0;
  int64_t ticks_since_arrival_ = 0;
  double motion_per_arrival_ = 0.0, time_per_arrival_ = 0.0;
  // the reference
  std::vector<double> ref_, ref_vel_, ref_acc_;
  int64_t applied_through_ = 0, current_vertex_ = 0;
  bool stalled_ = true;
  int64_t resyncs_ = 0, guarded_ticks_ = 0;
};

}  // namespace mimic
