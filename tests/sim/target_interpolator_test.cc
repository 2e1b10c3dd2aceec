// The playout of joint commands into 420 Hz references: every command applied at the first tick
// after its arrival, the motion's timing kept, a reference whose velocity and acceleration stay
// continuous (no ripple, bounded jerk) under arrival jitter, late bursts, held streams and command
// periods that differ from the arrival rate, holding when commands stop, DB's limits enforced.
//
// What changed from the buffered playout (a polyline played a command period + 1.5 ticks behind the
// newest command): the reference no longer waits for the next command, so the tests no longer bound
// the lag by "newest period + margin + resync" but check that the lag stays near 0 and that every
// command is applied at the tick it is seen; a constant velocity or acceleration is reproduced
// exactly; the stop when commands end may pass the last target by what the motion carried.
#include "sim/plant/target_interpolator.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kTick = 1.0 / 420.0;
constexpr double kTol = 1e-12;

TargetInterpolator MakeOneJoint(double vmax = 10.0, double limit = 100.0, double amax = 0.0,
                                const TargetInterpolatorConfig& config = {}) {
  return TargetInterpolator({-limit}, {limit}, {vmax}, {amax}, kTick, config);
}

// Third and second differences of a reference sequence (rad/s^3, rad/s^2), from index `from`.
double MaxJerk(const std::vector<double>& r, size_t from) {
  double m = 0.0;
  for (size_t n = std::max<size_t>(from, 3); n < r.size(); ++n) {
    m = std::max(m, std::abs(r[n] - 3 * r[n - 1] + 3 * r[n - 2] - r[n - 3]) / (kTick * kTick * kTick));
  }
  return m;
}
double MaxAcceleration(const std::vector<double>& r, size_t from) {
  double m = 0.0;
  for (size_t n = std::max<size_t>(from, 2); n < r.size(); ++n) {
    m = std::max(m, std::abs(r[n] - 2 * r[n - 1] + r[n - 2]) / (kTick * kTick));
  }
  return m;
}

TEST(TargetInterpolator, HoldsUntilTheFirstCommandThenStartsFromTheCurrentReference) {
  TargetInterpolator ip = MakeOneJoint();
  ip.Reset(std::vector<double>{0.5});
  ip.Advance();
  EXPECT_EQ(ip.reference()[0], 0.5);
  EXPECT_TRUE(ip.stalled());
  EXPECT_EQ(ip.applied_through(), 0);
  const int64_t id = ip.AddTarget(std::vector<double>{0.6}, 0.01);
  EXPECT_EQ(id, 1);
  ip.Advance();
  // the first tick already moves towards it: applied at once, with no jump
  EXPECT_EQ(ip.applied_through(), 1);
  EXPECT_FALSE(ip.stalled());
  EXPECT_GT(ip.reference()[0], 0.5);
  EXPECT_LT(ip.reference()[0], 0.6);
  // and it gets there, at rest
  for (int t = 0; t < 100; ++t) ip.Advance();
  EXPECT_NEAR(ip.reference()[0], 0.6, 1e-9);
  EXPECT_NEAR(ip.reference_velocity()[0], 0.0, 1e-9);
  EXPECT_TRUE(ip.stalled());
}

// A stream of commands q(k period) at `rate` Hz, command k arriving `delay(k)` s after its capture
// instant k period and seen at the next tick; the reference of every tick.
struct Playout {
  std::vector<double> ref, vel, lag;
  std::vector<double> time;  // s, of each tick
  int64_t max_apply_ticks = 0;
};
template <typename Motion, typename Delay>
Playout PlayStream(TargetInterpolator& ip, Motion q, double rate, Delay delay, double seconds) {
  Playout run;
  const double period = 1.0 / rate;
  std::deque<std::pair<int64_t, int64_t>> pending;  // (vertex, tick it was seen at)
  int k = 1;
  double arrival = period + delay(1);
  for (int64_t n = 0; n * kTick < seconds; ++n) {
    const double now = n * kTick;
    while (arrival <= now) {
      pending.emplace_back(ip.AddTarget(std::vector<double>{q(k * period)}, period, nullptr, now - arrival), n);
      ++k;
      arrival = k * period + delay(k);
    }
    ip.Advance();
    while (!pending.empty() && pending.front().first <= ip.applied_through()) {
      run.max_apply_ticks = std::max(run.max_apply_ticks, n - pending.front().second + 1);
      pending.pop_front();
    }
    run.ref.push_back(ip.reference()[0]);
    run.vel.push_back(ip.reference_velocity()[0]);
    run.lag.push_back(ip.lag());
    run.time.push_back(now + kTick);  // the reference of a tick is for its end (PlantController)
  }
  return run;
}

TEST(TargetInterpolator, ARampAt120HzBecomesASmoothRampAt420HzWithoutLag) {
  const double v = 1.5;  // rad/s
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(0.0, 0.5e-3);
  TargetInterpolator ip = MakeOneJoint();
  const Playout run = PlayStream(ip, [&](double t) { return v * t; }, 120.0, [&](int) { return jitter(rng); }, 4.0);
  // after settling, every tick moves the same distance: the velocity has no ripple, whatever the
  // arrival jitter
  double worst = 0.0, worst_position = 0.0;
  for (size_t n = 420; n < run.ref.size(); ++n) {
    worst = std::max(worst, std::abs((run.ref[n] - run.ref[n - 1]) / kTick - v));
    EXPECT_NEAR(run.vel[n], v, 1e-3 * v);  // the play rate follows the jitter by < 0.1 %
    // and the reference is where the ramp was `lag` before, to within the jitter of the arrivals
    worst_position = std::max(worst_position, std::abs(run.ref[n] - v * (run.time[n] - ip.target_lag())));
  }
  EXPECT_LT(worst, 1e-3 * v);
  EXPECT_LT(worst_position, v * 0.5e-3);
  EXPECT_EQ(run.max_apply_ticks, 1);
  RecordProperty("worst_velocity_ripple_rad_s", std::to_string(worst));
  RecordProperty("worst_position_lag_ms", std::to_string(worst_position / v * 1e3));
}

TEST(TargetInterpolator, AConstantAccelerationIsReproducedWithoutJerk) {
  const double a = 2.0;  // rad/s^2
  TargetInterpolator ip = MakeOneJoint(/*vmax=*/100.0, /*limit=*/100.0);
  const Playout run = PlayStream(ip, [&](double t) { return 0.5 * a * t * t; }, 95.8, [](int) { return 0.4e-3; },
                                 3.0);
  // the quadratic through the newest three commands is the motion itself: nothing to correct
  const size_t from = 420;
  EXPECT_NEAR(MaxAcceleration(run.ref, from), a, 0.01 * a);
  EXPECT_LT(MaxJerk(run.ref, from), 10.0);  // a polyline through the same commands: a * period / tick^2
  for (size_t n = from; n < run.vel.size(); ++n) EXPECT_NEAR(run.vel[n] - run.vel[n - 1], a * kTick, 0.01 * a * kTick);
}

// A performer-like motion (three sines, up to ~3 rad/s and ~40 rad/s^2) captured at 95.8 Hz with
// 0.35-1.35 ms of transport delay and 0.5 mrad of measurement noise.
struct Swing {
  double operator()(double t) const {
    return 0.6 * std::sin(2 * M_PI * 0.7 * t) + 0.25 * std::sin(2 * M_PI * 1.9 * t + 1.0) +
           0.05 * std::sin(2 * M_PI * 4.1 * t + 2.0);
  }
};

TEST(TargetInterpolator, TheReferenceIsSmoothAtTheCommandBoundaries) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> delay(0.35e-3, 1.35e-3);
  const Swing swing;
  // the jerk the motion itself has (rad/s^3): 0.6 w1^3 + 0.25 w2^3 + 0.05 w3^3
  const double motion_jerk = 0.6 * std::pow(2 * M_PI * 0.7, 3) + 0.25 * std::pow(2 * M_PI * 1.9, 3) +
                             0.05 * std::pow(2 * M_PI * 4.1, 3);
  const double motion_acc = 0.6 * std::pow(2 * M_PI * 0.7, 2) + 0.25 * std::pow(2 * M_PI * 1.9, 2) +
                            0.05 * std::pow(2 * M_PI * 4.1, 2);
  TargetInterpolator ip = MakeOneJoint();
  const Playout run = PlayStream(ip, swing, 95.8, [&](int) { return delay(rng); }, 10.0);
  const size_t from = 420;
  // without noise, the reference's jerk stays within a few times the motion's own (the arrival
  // jitter moves the play-head by up to a tick against the commands: each such error is blended
  // out over `blend`), and its acceleration within the motion's
  const double jerk = MaxJerk(run.ref, from), acc = MaxAcceleration(run.ref, from);
  EXPECT_LT(jerk, 10.0 * motion_jerk);
  EXPECT_LT(acc, 1.5 * motion_acc);
  // and it follows the motion closely with about the target lag
  double best = INFINITY, best_lag = 0.0;
  for (double lag = 0.0; lag < 10e-3; lag += 0.1e-3) {
    double rms = 0.0;
    for (size_t n = from; n < run.ref.size(); ++n) rms += std::pow(run.ref[n] - swing(run.time[n] - lag), 2);
    rms = std::sqrt(rms / static_cast<double>(run.ref.size() - from));
    if (rms < best) {
      best = rms;
      best_lag = lag;
    }
  }
  // (the blend of the corrections over 40 ms costs some accuracy on a swing this fast: a few mrad)
  EXPECT_LT(best, 5e-3);
  EXPECT_LT(best_lag, ip.target_lag() + kTick);
  const double rms = best;
  EXPECT_EQ(run.max_apply_ticks, 1);
  RecordProperty("max_jerk_rad_s3", std::to_string(jerk));
  RecordProperty("motion_jerk_rad_s3", std::to_string(motion_jerk));
  RecordProperty("rms_vs_motion_mrad", std::to_string(rms * 1e3));
  RecordProperty("best_lag_ms", std::to_string(best_lag * 1e3));
}

TEST(TargetInterpolator, NoisyCommandsGiveAContinuousVelocity) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> delay(0.35e-3, 1.35e-3);
  std::normal_distribution<double> noise(0.0, 0.3e-3);
  const Swing swing;
  std::vector<double> commands;  // as sent, to compare with the polyline through them
  TargetInterpolator ip = MakeOneJoint();
  const Playout run = PlayStream(ip, [&](double t) { return commands.emplace_back(swing(t) + noise(rng)); }, 95.8,
                                 [&](int) { return delay(rng); }, 10.0);
  // a polyline through the same commands changes its velocity at once at every command, by the
  // change of the slope between consecutive commands: the playout's velocity changes less in a tick
  double max_dv = 0.0, polyline_dv = 0.0;
  for (size_t n = 421; n < run.vel.size(); ++n) max_dv = std::max(max_dv, std::abs(run.vel[n] - run.vel[n - 1]));
  for (size_t k = 100; k + 1 < commands.size(); ++k) {
    polyline_dv = std::max(polyline_dv, std::abs(commands[k + 1] - 2 * commands[k] + commands[k - 1]) * 95.8);
  }
  EXPECT_LT(max_dv, 0.5 * polyline_dv);
  // and its jerk stays well below the polyline's (a velocity step in one tick: dv / tick^2)
  EXPECT_LT(MaxJerk(run.ref, 420), 0.5 * polyline_dv / (kTick * kTick));
  RecordProperty("max_velocity_step_rad_s", std::to_string(max_dv));
  RecordProperty("polyline_velocity_step_rad_s", std::to_string(polyline_dv));
}

TEST(TargetInterpolator, KeepsTheMotionsTiming) {
  // a ramp of commands at 250 Hz over 4 s of motion is played in 4 s (the lag is constant)
  TargetInterpolator ip = MakeOneJoint();
  const Playout run = PlayStream(ip, [](double t) { return 0.5 * t; }, 250.0, [](int) { return 0.0; }, 8.0);
  const size_t n4 = static_cast<size_t>(4.0 / kTick), n6 = static_cast<size_t>(6.0 / kTick);
  EXPECT_NEAR((run.ref[n6] - run.ref[n4]) / ((n6 - n4) * kTick), 0.5, 1e-3);
}

TEST(TargetInterpolator, StopsWhenCommandsStopAndGoesOnWhenTheyReturn) {
  TargetInterpolator ip = MakeOneJoint();
  const double v = 1.0, period = 0.01;
  for (int k = 1; k <= 30; ++k) {
    ip.AddTarget(std::vector<double>{v * period * k}, period);
    for (int t = 0; t < 4; ++t) ip.Advance();
  }
  // silence: the reference carries on for a period and a margin, brakes over a period, then holds
  double prev = ip.reference()[0], prev_v = ip.reference_velocity()[0];
  double max_dv = 0.0;
  for (int t = 0; t < 100; ++t) {
    ip.Advance();
    max_dv = std::max(max_dv, std::abs(ip.reference_velocity()[0] - prev_v));
    EXPECT_GE(ip.reference()[0], prev - 1e-9);  // no turning back
    prev = ip.reference()[0];
    prev_v = ip.reference_velocity()[0];
  }
  EXPECT_TRUE(ip.stalled());
  EXPECT_EQ(ip.reference_velocity()[0], 0.0);
  const double last = v * period * 30;
  EXPECT_GE(ip.reference()[0], last);
  // at most what the motion carries over a period + margin, then half a period of braking, beyond
  // the point the play-head stood at when the last command came
  EXPECT_LE(ip.reference()[0], last + v * (2.5 * period + 1.5 * kTick + kTick));
  EXPECT_LT(max_dv, 2.0 * v / period * kTick);  // braking over about a period, not stopping dead
  EXPECT_EQ(ip.applied_through(), 30);
  // the next command: applied at once, continuing from where the reference stands, no jump
  const double stood = ip.reference()[0];
  ip.AddTarget(std::vector<double>{stood + 0.01}, period);
  ip.Advance();
  EXPECT_FALSE(ip.stalled());
  EXPECT_EQ(ip.applied_through(), 31);
  EXPECT_GT(ip.reference()[0], stood);
  EXPECT_LT(ip.reference()[0], stood + 0.01);
}

TEST(TargetInterpolator, ClampsTargetsAndNeverExceedsTheVelocityLimit) {
  TargetInterpolator ip = MakeOneJoint(/*vmax=*/2.0, /*limit=*/2.0);
  int clamped = 0;
  ip.AddTarget(std::vector<double>{5.0}, 0.01, &clamped);  // beyond the limit, and a jump
  EXPECT_EQ(clamped, 1);
  double prev = 0.0;
  for (int t = 0; t < 2000; ++t) {
    ip.Advance();
    const double r = ip.reference()[0];
    EXPECT_LE(r, 2.0);
    EXPECT_LE((r - prev) / kTick, 2.0 * (1 + 1e-9));  // the jump is played within DB's velocity limit
    EXPECT_LE(std::abs(ip.reference_velocity()[0]), 2.0);
    prev = r;
  }
  EXPECT_NEAR(prev, 2.0, kTol);
  EXPECT_GT(ip.guarded_ticks(), 0);
  ip.AddTarget(std::vector<double>{NAN}, 0.01, &clamped);  // a non-finite target keeps the last one
  EXPECT_EQ(clamped, 1);
  for (int t = 0; t < 10; ++t) ip.Advance();
  EXPECT_NEAR(ip.reference()[0], 2.0, kTol);
}

TEST(TargetInterpolator, ExtrapolationStaysInsideThePositionLimits) {
  // a ramp into the upper limit at 1 rad/s: the prediction runs past the last command, the
  // reference stops at the limit
  TargetInterpolator ip = MakeOneJoint(/*vmax=*/2.0, /*limit=*/0.3);
  for (int k = 1; k <= 40; ++k) {
    ip.AddTarget(std::vector<double>{std::min(0.3, 0.01 * k)}, 0.01);
    for (int t = 0; t < 4; ++t) {
      ip.Advance();
      ASSERT_LE(ip.reference()[0], 0.3);
      ASSERT_GE(ip.reference()[0], -0.3);
    }
  }
  for (int t = 0; t < 100; ++t) ip.Advance();
  EXPECT_NEAR(ip.reference()[0], 0.3, 1e-9);
}

TEST(TargetInterpolator, CommandsSeenInTheSameTickAreAppliedTogether) {
  TargetInterpolator ip = MakeOneJoint();
  ip.AddTarget(std::vector<double>{0.1}, 0.01);
  ip.Advance();
  ip.Advance();
  // three commands seen at one tick: the newest is the one followed, the others are passed over
  ip.AddTarget(std::vector<double>{0.2}, 0.01);
  ip.AddTarget(std::vector<double>{0.201}, 0.0005);
  const int64_t newest = ip.AddTarget(std::vector<double>{0.202}, 0.0005);
  ip.Advance();
  EXPECT_EQ(ip.applied_through(), newest);
  EXPECT_EQ(ip.current_vertex(), newest);
  ip.Advance();
  EXPECT_EQ(ip.applied_through(), newest);  // nothing new: unchanged
}

// A command as the plant sees it: when it arrives (s, seen at the next tick boundary), its period
// and its target.
struct Arrival {
  double time;
  double period;
  double q;
};

// The capture rate of the bundled clip (46 markers on a Certus) and its frame period.
constexpr double kCaptureRate = 95.8;
constexpr double kFrame = 1.0 / kCaptureRate;

// The playout of a command stream, tick by tick, as the plant runs it. Statistics after `settle` s.
struct Stream {
  double min_lag = 1.0, max_lag = -1.0;  // s, after a tick's advance
  int64_t max_apply_ticks = 0;           // seen -> first tick that applied it (1: that tick)
  double max_step = 0.0;                 // largest reference change in one tick, rad
  double max_velocity = 0.0;             // rad/s
  int64_t resyncs = 0;
};
Stream Play(TargetInterpolator& ip, std::vector<Arrival> arrivals, double settle = 2.0) {
  std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.time < b.time; });
  Stream s;
  std::deque<std::pair<int64_t, int64_t>> pending;  // (vertex, tick it arrived at)
  size_t next = 0;
  double prev = ip.reference()[0];
  const int64_t end = static_cast<int64_t>(arrivals.back().time / kTick) + 1;
  for (int64_t n = 0; n <= end; ++n) {
    const bool counted = n * kTick >= settle;
    while (next < arrivals.size() && arrivals[next].time <= n * kTick) {
      pending.emplace_back(ip.AddTarget(std::vector<double>{arrivals[next].q}, arrivals[next].period, nullptr,
                                        n * kTick - arrivals[next].time),
                           n);
      ++next;
    }
    ip.Advance();
    while (!pending.empty() && pending.front().first <= ip.applied_through()) {
      if (counted) s.max_apply_ticks = std::max(s.max_apply_ticks, n - pending.front().second + 1);
      pending.pop_front();
    }
    if (counted) {
      s.min_lag = std::min(s.min_lag, ip.lag());
      s.max_lag = std::max(s.max_lag, ip.lag());
      s.max_step = std::max(s.max_step, std::abs(ip.reference()[0] - prev));
      s.max_velocity = std::max(s.max_velocity, std::abs(ip.reference_velocity()[0]));
    }
    prev = ip.reference()[0];
  }
  s.resyncs = ip.resyncs();
  return s;
}

// A ramp at `v` rad/s captured at 95.8 Hz for `seconds`; `delay(k)` is how late command k arrives
// after its capture instant, `period_scale` scales the period it carries.
template <typename Delay>
std::vector<Arrival> Ramp(double v, double seconds, Delay delay, double period_scale = 1.0) {
  std::vector<Arrival> a;
  for (int k = 1; k * kFrame < seconds; ++k) a.push_back({k * kFrame + delay(k), kFrame * period_scale, v * k * kFrame});
  return a;
}

// How far the lag may stray from its target (0) right after a tick: a command is seen up to a tick
// late, the play-head may trail by the resync threshold before it skips ahead, and it runs on for up
// to a mean period and a margin, then brakes over a period, when commands stop coming.
constexpr double kMaxLagBehind = (1.0 + 2.0) * kTick + 1e-9;

TEST(TargetInterpolator, LateBurstsDoNotPileUpTheLag) {
  // every second the transport holds the commands for 30 ms and then delivers them together, on top
  // of 0-1 ms of jitter: the reference brakes and waits for want of commands, then the burst comes
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0.0, 1e-3);
  auto delay = [&](int k) {
    const double t = k * kFrame, into_second = std::fmod(t, 1.0);
    return 0.5e-3 + jitter(rng) + (into_second < 0.03 ? 0.03 - into_second : 0.0);
  };
  TargetInterpolator ip = MakeOneJoint();
  const Stream s = Play(ip, Ramp(1.0, 20.0, delay));
  EXPECT_EQ(s.max_apply_ticks, 1);  // every command applied at the tick it is seen
  EXPECT_LE(s.max_lag, kMaxLagBehind);
  EXPECT_LE(s.max_step, 10.0 * kTick * (1 + 1e-9));  // and no jump: within the velocity limit
  RecordProperty("lag_range_ms", std::to_string(s.min_lag * 1e3) + " .. " + std::to_string(s.max_lag * 1e3));
}

TEST(TargetInterpolator, ARunRestartedOnALateCommandDoesNotShiftTheTimeline) {
  // like an ik node that sometimes solves for long and skips the frames that came meanwhile: each
  // command carries the capture spacing of the frames solved, and arrives when its solve ended
  std::mt19937 rng(7);
  std::exponential_distribution<double> solve(1.0 / 2e-3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Arrival> a;
  double busy_until = 0.0, last_capture = 0.0;
  for (int k = 1; k * kFrame < 20.0; ++k) {
    const double capture = k * kFrame;
    if (capture < busy_until) continue;  // arrived during a solve: the newest frame wins
    const double took = 1e-3 + solve(rng) + (u(rng) < 0.02 ? 0.02 : 0.0);
    busy_until = capture + took;
    a.push_back({capture + took, last_capture > 0.0 ? capture - last_capture : kFrame, capture});
    last_capture = capture;
  }
  TargetInterpolator ip = MakeOneJoint();
  const Stream s = Play(ip, a);
  EXPECT_EQ(s.max_apply_ticks, 1);
  EXPECT_LE(s.max_lag, kMaxLagBehind);
  EXPECT_LE(s.max_step, 10.0 * kTick * (1 + 1e-9));
  RecordProperty("lag_range_ms", std::to_string(s.min_lag * 1e3) + " .. " + std::to_string(s.max_lag * 1e3));
}

TEST(TargetInterpolator, CommandPeriodsLongerOrShorterThanTheArrivalSpacingKeepTheLagBounded) {
  // periods 20 % longer than the spacing of the arrivals (more motion time than real time comes),
  // 5 % longer (within the rate range: played faster, no skip needed), and 20 % shorter
  for (const double scale : {1.2, 1.05, 0.8}) {
    SCOPED_TRACE(scale);
    TargetInterpolator ip = MakeOneJoint();
    const Stream s = Play(ip, Ramp(1.0, 20.0, [](int) { return 0.5e-3; }, scale));
    EXPECT_EQ(s.max_apply_ticks, 1);
    EXPECT_LE(s.max_lag, kMaxLagBehind);
    EXPECT_GE(s.min_lag, -(TargetInterpolatorConfig{}.resync_back + 2 * kFrame));
    EXPECT_LE(s.max_velocity, 10.0);
    if (scale == 1.05) {
      EXPECT_EQ(s.resyncs, 0);  // the play rate follows the stream's own rate
    } else {
      EXPECT_GT(s.resyncs, 0);
    }
  }
}

TEST(TargetInterpolator, AHeldStreamAndItsEndKeepTheLagBounded) {
  // tracking at 95.8 Hz, then 2 s of held commands (20 ms periods, sent every 20-30 ms by the
  // limiter's 10 ms loop), then tracking again with a burst of the first three commands
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> late_wakeup(0, 1);
  std::vector<Arrival> a = Ramp(1.0, 4.0, [](int) { return 0.5e-3; });
  double t = a.back().time, q = a.back().q;
  while (t < 6.0) {
    t += 0.02 + 0.01 * late_wakeup(rng);
    a.push_back({t, 0.02, q});
  }
  for (int k = 1; k * kFrame < 4.0; ++k) {
    const double capture = t + k * kFrame;
    a.push_back({k <= 3 ? t + 3 * kFrame + 0.5e-3 : capture + 0.5e-3, kFrame, q + (k * kFrame)});
  }
  TargetInterpolator ip = MakeOneJoint();
  const Stream s = Play(ip, a);
  EXPECT_EQ(s.max_apply_ticks, 1);
  EXPECT_LE(s.max_lag, kMaxLagBehind);
  EXPECT_LE(s.max_step, 10.0 * kTick * (1 + 1e-9));
}

TEST(TargetInterpolator, AtTheVelocityLimitTheLimitHolds) {
  // a stream at DB's velocity limit with late bursts: the reference chases at the limit
  const double vmax = 1.0;
  auto delay = [](int k) {
    const double into_second = std::fmod(k * kFrame, 1.0);
    return 0.5e-3 + (into_second < 0.03 ? 0.03 - into_second : 0.0);
  };
  TargetInterpolator ip = MakeOneJoint(vmax);
  const Stream s = Play(ip, Ramp(vmax, 20.0, delay));
  EXPECT_LE(s.max_step, vmax * kTick * (1 + 1e-9));
  EXPECT_LE(s.max_velocity, vmax);
  EXPECT_EQ(s.max_apply_ticks, 1);
}

TEST(TargetInterpolator, ABadConfigIsRefused) {
  TargetInterpolatorConfig config;
  config.resync = 0.0;
  EXPECT_THROW(TargetInterpolator({-1.0}, {1.0}, {1.0}, {0.0}, kTick, config), std::invalid_argument);
  config = {};
  config.blend = 0.0;
  EXPECT_THROW(TargetInterpolator({-1.0}, {1.0}, {1.0}, {0.0}, kTick, config), std::invalid_argument);
  config = {};
  config.acceleration_gain = 1.5;
  EXPECT_THROW(TargetInterpolator({-1.0}, {1.0}, {1.0}, {0.0}, kTick, config), std::invalid_argument);
  EXPECT_THROW(TargetInterpolator({-1.0}, {1.0}, {1.0}, {}, kTick), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
