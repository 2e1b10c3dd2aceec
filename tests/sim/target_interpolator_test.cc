// The playout of joint commands into 420 Hz references: exact timing, no ripple, a lag that stays
// put under arrival jitter, holding when commands stop, limits enforced.
#include "sim/plant/target_interpolator.h"

#include <cmath>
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

}  // namespace
}  // namespace mimic
