// The playout of joint commands into 420 Hz references: exact timing, no ripple, a lag that stays
// put under arrival jitter, late bursts, held streams and command periods that differ from the
// arrival rate, holding when commands stop, limits enforced.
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

TargetInterpolator MakeOneJoint(double vmax = 10.0, double limit = 100.0) {
  return TargetInterpolator({-limit}, {limit}, {vmax}, kTick);
}

// Commands of a ramp q = v t at `rate` Hz, arriving at tick boundaries with up to `jitter` s of
// extra delay; returns the references of every tick.
struct Playout {
  std::vector<double> ref, vel;
  std::vector<double> lag;
  int stalls = 0;
};
Playout PlayRamp(double v, double rate, double jitter, double seconds, unsigned seed = 1) {
  TargetInterpolator ip = MakeOneJoint();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto u = [&](std::mt19937& g) { return jitter * uniform(g); };
  Playout run;
  const double period = 1.0 / rate;
  int k = 1;
  double arrival = period + u(rng);  // command k is captured at k period and arrives later
  for (int n = 0; n * kTick < seconds; ++n) {
    const double now = n * kTick;
    while (arrival <= now) {
      ip.AddTarget(std::vector<double>{v * k * period}, period);
      ++k;
      arrival = k * period + u(rng);
    }
    ip.Advance();
    run.ref.push_back(ip.reference()[0]);
    run.vel.push_back(ip.reference_velocity()[0]);
    run.lag.push_back(ip.lag());
    if (n * kTick >= 1.0) run.stalls += ip.stalled();  // after the start-up
  }
  return run;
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
  // the first tick already moves towards it: applied at once
  EXPECT_EQ(ip.applied_through(), 1);
  EXPECT_GT(ip.reference()[0], 0.5);
  EXPECT_LT(ip.reference()[0], 0.6);
}

TEST(TargetInterpolator, ARampAt120HzBecomesASmoothRampAt420Hz) {
  const double v = 1.5;  // rad/s
  const Playout run = PlayRamp(v, 120.0, 0.0, 4.0);
  // after settling, every tick moves the same distance: the velocity has no ripple
  double worst = 0.0;
  for (size_t n = 420; n < run.ref.size(); ++n) {
    worst = std::max(worst, std::abs((run.ref[n] - run.ref[n - 1]) / kTick - v));
    EXPECT_NEAR(run.vel[n], v, 0.02 * v);
  }
  EXPECT_LT(worst, 0.01 * v);
  EXPECT_EQ(run.stalls, 0);
  RecordProperty("worst_velocity_ripple_rad_s", std::to_string(worst));
}

TEST(TargetInterpolator, KeepsItsLagUnderArrivalJitter) {
  const Playout run = PlayRamp(1.0, 135.0, 1.5e-3, 6.0);  // up to 1.5 ms late, random
  double min_lag = 1.0, max_lag = 0.0;
  for (size_t n = 420 * 2; n < run.lag.size(); ++n) {
    min_lag = std::min(min_lag, run.lag[n]);
    max_lag = std::max(max_lag, run.lag[n]);
  }
  EXPECT_GT(min_lag, 0.0);                // never ran dry
  EXPECT_LT(max_lag, 1.0 / 135.0 + 4 * kTick);  // and never fell behind
  EXPECT_EQ(run.stalls, 0);
  RecordProperty("lag_range_ms", std::to_string(min_lag * 1e3) + "-" + std::to_string(max_lag * 1e3));
}

TEST(TargetInterpolator, KeepsTheMotionsTiming) {
  // a ramp of commands at 250 Hz over 4 s of motion is played in 4 s (the lag is constant)
  const Playout run = PlayRamp(0.5, 250.0, 0.0, 8.0);
  const size_t n4 = static_cast<size_t>(4.0 / kTick), n6 = static_cast<size_t>(6.0 / kTick);
  EXPECT_NEAR((run.ref[n6] - run.ref[n4]) / ((n6 - n4) * kTick), 0.5, 1e-3);
}

TEST(TargetInterpolator, StopsAtTheLastTargetWhenCommandsStopAndGoesOnWhenTheyReturn) {
  TargetInterpolator ip = MakeOneJoint();
  for (int k = 1; k <= 10; ++k) {
    ip.AddTarget(std::vector<double>{0.01 * k}, 0.01);
    for (int t = 0; t < 4; ++t) ip.Advance();
  }
  for (int t = 0; t < 100; ++t) ip.Advance();  // silence
  EXPECT_TRUE(ip.stalled());
  EXPECT_NEAR(ip.reference()[0], 0.10, kTol);
  EXPECT_EQ(ip.reference_velocity()[0], 0.0);
  EXPECT_EQ(ip.applied_through(), 10);
  ip.AddTarget(std::vector<double>{0.11}, 0.01);
  ip.Advance();
  EXPECT_FALSE(ip.stalled());
  EXPECT_GT(ip.reference()[0], 0.10);  // continues from where it stopped, no jump
  EXPECT_LT(ip.reference()[0], 0.10 + 0.011);
  EXPECT_EQ(ip.applied_through(), 11);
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
    EXPECT_LE((r - prev) / kTick, 2.0 * (1 + 1e-9));  // the jump is played at DB's velocity limit
    prev = r;
  }
  EXPECT_NEAR(prev, 2.0, kTol);
  ip.AddTarget(std::vector<double>{NAN}, 0.01, &clamped);  // a non-finite target keeps the last one
  EXPECT_EQ(clamped, 1);
  for (int t = 0; t < 10; ++t) ip.Advance();
  EXPECT_NEAR(ip.reference()[0], 2.0, kTol);
}

TEST(TargetInterpolator, VerticesPassedWithinOneTickAreReported) {
  TargetInterpolator ip = MakeOneJoint();
  ip.AddTarget(std::vector<double>{0.1}, 0.01);
  ip.Advance();
  ip.Advance();
  // two commands 0.5 ms apart in motion time between two 10 ms ones: shorter than a tick
  ip.AddTarget(std::vector<double>{0.2}, 0.01);
  ip.AddTarget(std::vector<double>{0.201}, 0.0005);
  ip.AddTarget(std::vector<double>{0.202}, 0.0005);
  ip.AddTarget(std::vector<double>{0.3}, 0.01);
  int64_t applied = ip.applied_through();
  bool passed_over = false;
  for (int t = 0; t < 40 && applied < 5; ++t) {
    ip.Advance();
    ASSERT_GE(ip.applied_through(), applied);  // never goes back
    EXPECT_EQ(ip.current_vertex(), ip.applied_through());
    passed_over = passed_over || ip.applied_through() - applied >= 2;
    applied = ip.applied_through();
  }
  EXPECT_EQ(applied, 5);
  EXPECT_TRUE(passed_over);  // some tick applied two vertices at once: the older was never the target
}

// The capture rate of the bundled clip (46 markers on a Certus) and its frame period.
constexpr double kCaptureRate = 95.8;
constexpr double kFrame = 1.0 / kCaptureRate;

// A command as the plant sees it: when it arrives (s, seen at the next tick boundary), its period
// and its target.
struct Arrival {
  double time;
  double period;
  double q;
};

// The playout of a command stream, tick by tick, as the plant runs it: the commands that arrived
// since the last tick are added, then the tick advances. Statistics are taken after `settle` s.
struct Stream {
  int64_t ticks = 0;
  double max_lag = 0.0;        // s, after a tick's advance
  double max_excess = 0.0;     // of that lag over the newest period (or the target lag), s
  double lag_sum = 0.0;        // of the lag after the ticks with arrivals, s
  int64_t arrival_ticks = 0;   // ticks with arrivals
  int64_t max_apply_ticks = 0; // receive -> first tick that applied it, ticks (1: the next tick)
  double apply_ticks_sum = 0.0;
  int64_t applied = 0;
  double max_step = 0.0;       // largest reference change in one tick, rad
  int64_t resyncs = 0;
  double mean_lag() const { return arrival_ticks ? lag_sum / static_cast<double>(arrival_ticks) : 0.0; }
  double mean_apply_ticks() const { return applied ? apply_ticks_sum / static_cast<double>(applied) : 0.0; }
};
Stream Play(TargetInterpolator& ip, std::vector<Arrival> arrivals, double settle = 2.0) {
  std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.time < b.time; });
  Stream s;
  std::deque<std::pair<int64_t, int64_t>> pending;  // (vertex, tick it arrived at)
  size_t next = 0;
  double prev = ip.reference()[0], newest_period = 0.0;
  const int64_t end = static_cast<int64_t>(arrivals.back().time / kTick) + 1;
  for (int64_t n = 0; n <= end; ++n) {
    const bool counted = n * kTick >= settle;
    bool arrived = false;
    while (next < arrivals.size() && arrivals[next].time <= n * kTick) {
      pending.emplace_back(ip.AddTarget(std::vector<double>{arrivals[next].q}, arrivals[next].period), n);
      newest_period = arrivals[next].period;
      arrived = true;
      ++next;
    }
    ip.Advance();
    while (!pending.empty() && pending.front().first <= ip.applied_through()) {
      const int64_t wait = n - pending.front().second + 1;
      if (counted) {
        s.max_apply_ticks = std::max(s.max_apply_ticks, wait);
        s.apply_ticks_sum += static_cast<double>(wait);
        ++s.applied;
      }
      pending.pop_front();
    }
    if (counted) {
      ++s.ticks;
      s.max_lag = std::max(s.max_lag, ip.lag());
      s.max_excess = std::max(s.max_excess, ip.lag() - std::max(newest_period, ip.target_lag()));
      s.max_step = std::max(s.max_step, std::abs(ip.reference()[0] - prev));
      if (arrived) {
        s.lag_sum += ip.lag() + kTick;  // as right after the arrivals, before the tick played
        ++s.arrival_ticks;
      }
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

// How long a command may wait to be applied: the margin plus the resync threshold (1.5 + 2 ticks)
// at the slowest play rate (0.9), in whole ticks, counting the tick at which it is seen; and how
// far the lag may exceed the newest period (or the target lag): the margin plus the threshold.
constexpr int64_t kMaxApplyTicks = 4;
constexpr double kMaxExcess = (1.5 + 2.0) * kTick + 1e-9;

TEST(TargetInterpolator, LateBurstsDoNotPileUpTheLag) {
  // every second the transport holds the commands for 30 ms and then delivers them together, on top
  // of 0-1 ms of jitter: the play-head stops for want of commands, then the burst comes
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0.0, 1e-3);
  auto delay = [&](int k) {
    const double t = k * kFrame, into_second = std::fmod(t, 1.0);
    return 0.5e-3 + jitter(rng) + (into_second < 0.03 ? 0.03 - into_second : 0.0);
  };
  TargetInterpolator ip = MakeOneJoint();
  const Stream s = Play(ip, Ramp(1.0, 20.0, delay));
  EXPECT_LE(s.max_excess, kMaxExcess);
  EXPECT_LE(s.max_apply_ticks, kMaxApplyTicks);
  EXPECT_LT(s.mean_apply_ticks(), 2.5);  // about the margin, between the bursts
  EXPECT_GT(s.resyncs, 0);               // the bursts were caught up, not played out late
  EXPECT_LE(s.max_step, 10.0 * kTick * (1 + 1e-9));  // and no jump: within the velocity limit
  RecordProperty("max_apply_ticks", std::to_string(s.max_apply_ticks));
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
  EXPECT_LE(s.max_excess, kMaxExcess);
  EXPECT_LE(s.max_apply_ticks, kMaxApplyTicks);
  EXPECT_LT(s.mean_apply_ticks(), 2.5);
  RecordProperty("max_lag_ms", std::to_string(s.max_lag * 1e3));
  RecordProperty("max_apply_ticks", std::to_string(s.max_apply_ticks));
}

TEST(TargetInterpolator, CommandPeriodsLongerOrShorterThanTheArrivalSpacingKeepTheLagBounded) {
  // periods 20 % longer than the spacing of the arrivals (more motion time than real time comes),
  // 5 % longer (within the rate range: played faster, no resync needed), and 20 % shorter
  for (const double scale : {1.2, 1.05, 0.8}) {
    SCOPED_TRACE(scale);
    TargetInterpolator ip = MakeOneJoint();
    const Stream s = Play(ip, Ramp(1.0, 20.0, [](int) { return 0.5e-3; }, scale));
    EXPECT_LE(s.max_excess, kMaxExcess);
    EXPECT_LE(s.max_apply_ticks, kMaxApplyTicks);
    EXPECT_LT(s.mean_apply_ticks(), 2.5);
    if (scale == 1.05) {
      EXPECT_EQ(s.resyncs, 0);  // the play rate follows the stream's own rate
      EXPECT_NEAR(s.mean_lag(), ip.target_lag(), 0.5 * kTick);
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
  EXPECT_LE(s.max_excess, kMaxExcess);
  EXPECT_LE(s.max_apply_ticks, kMaxApplyTicks);
  EXPECT_LE(s.max_step, 10.0 * kTick * (1 + 1e-9));
}

TEST(TargetInterpolator, AtTheVelocityLimitTheLagStaysBoundedAndTheLimitHolds) {
  // a stream at DB's velocity limit with late bursts: the play-head cannot play faster to catch up,
  // so it skips ahead and the reference chases at the limit
  const double vmax = 1.0;
  auto delay = [](int k) {
    const double into_second = std::fmod(k * kFrame, 1.0);
    return 0.5e-3 + (into_second < 0.03 ? 0.03 - into_second : 0.0);
  };
  TargetInterpolator ip = MakeOneJoint(vmax);
  const Stream s = Play(ip, Ramp(vmax, 20.0, delay));
  EXPECT_LE(s.max_excess, kMaxExcess);
  EXPECT_LE(s.max_step, vmax * kTick * (1 + 1e-9));
}

TEST(TargetInterpolator, ResyncMustBePositive) {
  TargetInterpolatorConfig config;
  config.resync = 0.0;
  EXPECT_THROW(TargetInterpolator({-1.0}, {1.0}, {1.0}, kTick, config), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
