// The limiter against DB's limits: exact pass-through inside them, position/velocity/acceleration
// limits with saturations counted per joint, hold on silence, and a ramp without a jump on return.
#include "core/limits/joint_limiter.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kExact = 1e-12;       // rad: pass-through is exact up to rounding
constexpr double kLimitSlack = 1e-9;   // relative slack on velocity and acceleration checks
constexpr int64_t kPeriodNs = 8'333'333;  // 120 Hz capture
constexpr double kPeriod = kPeriodNs * 1e-9;

class JointLimiterTest : public testing::Test {
 protected:
  JointLimiterTest() : db_(KinematicModel::Db()) {}

  int Index(const char* name) const {
    const int j = db_.JointIndex(name);
    EXPECT_GE(j, 0) << name;
    return j;
  }
  std::vector<double> Zero() const { return std::vector<double>(db_.num_joints(), 0.0); }

  // Checks the last step against DB's limits given the previous command; returns false on a violation.
  ::testing::AssertionResult WithinLimits(const JointLimiter& lim, const std::vector<double>& prev_v) const {
    for (int j = 0; j < db_.num_joints(); ++j) {
      const Joint& jt = db_.joint(j);
      const double q = lim.position()[j], v = lim.velocity()[j], dt = lim.period();
      if (q < jt.lower || q > jt.upper) return ::testing::AssertionFailure() << jt.name << " position " << q;
      if (std::abs(v) > jt.velocity * (1 + kLimitSlack)) {
        return ::testing::AssertionFailure() << jt.name << " velocity " << v;
      }
      if (std::abs(v - prev_v[j]) > jt.acceleration * dt * (1 + kLimitSlack) + 1e-12) {
        return ::testing::AssertionFailure() << jt.name << " acceleration " << (v - prev_v[j]) / dt;
      }
    }
    return ::testing::AssertionSuccess();
  }

  const KinematicModel db_;
};

// A smooth motion inside every limit, starting at rest: x(t) = c + A (1 - cos(w t)) per mocap joint.
std::vector<double> SmoothPose(const KinematicModel& db, double t, double speed = 1.0) {
  std::vector<double> x(db.num_joints(), 0.0);
  for (int j = 0; j < db.num_joints(); ++j) {
    const Joint& jt = db.joint(j);
    if (!jt.mocap) continue;
    const double range = jt.upper - jt.lower;
    const double a = 0.2 * range;                       // stays inside [lower + 0.1 range, upper - 0.1 range]
    const double w = speed * (1.0 + 0.07 * j);          // rad/s, about 0.2 Hz
    const double c = jt.lower + 0.1 * range;
    x[j] = c + a * (1.0 - std::cos(w * t));
  }
  return x;
}

TEST_F(JointLimiterTest, PassesMotionInsideTheLimitsThroughExactly) {
  JointLimiter lim(db_);
  lim.Reset(SmoothPose(db_, 0.0));
  for (int k = 0; k < 2000; ++k) {
    const int64_t t = k * kPeriodNs;
    const std::vector<double> x = SmoothPose(db_, t * 1e-9);
    ASSERT_TRUE(lim.OnTarget(x, t, t));
    for (int j = 0; j < db_.num_joints(); ++j) ASSERT_NEAR(lim.position()[j], x[j], kExact) << db_.joint(j).name;
    if (k > 0) {
      EXPECT_NEAR(lim.period(), kPeriod, 1e-12);
    }
  }
  EXPECT_EQ(lim.total_saturations(), 0u);
  EXPECT_EQ(lim.saturated_mask(), 0u);
}

TEST_F(JointLimiterTest, NeverLeavesTheLimitsWhateverTheInput) {
  JointLimiter lim(db_);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-4.0, 4.0);
  std::uniform_int_distribution<int> spacing(2'000'000, 12'000'000);
  std::vector<double> prev_v = Zero();
  int64_t t = 0;
  for (int k = 0; k < 20000; ++k) {
    std::vector<double> x(db_.num_joints());
    for (double& xi : x) xi = angle(rng);
    if (k % 97 == 0) x[k % db_.num_joints()] = 1e6;  // absurd
    t += spacing(rng);
    ASSERT_TRUE(lim.OnTarget(x, t, t));
    ASSERT_TRUE(WithinLimits(lim, prev_v)) << "step " << k;
    prev_v.assign(lim.velocity().begin(), lim.velocity().end());
  }
  // every mocap joint was driven into its limits; wrists and eyes were held at 0 and never saturated
  for (int j = 0; j < db_.num_joints(); ++j) {
    if (db_.joint(j).mocap) {
      EXPECT_GT(lim.saturations()[j].position, 0u) << db_.joint(j).name;
      EXPECT_GT(lim.saturations()[j].acceleration, 0u) << db_.joint(j).name;
    } else {
      EXPECT_EQ(lim.saturations()[j].total(), 0u) << db_.joint(j).name;
      EXPECT_EQ(lim.position()[j], 0.0);
    }
  }
}

TEST_F(JointLimiterTest, PositionLimitCountedOnTheJointThatHitIt) {
  JointLimiter lim(db_);
  const int elbow = Index("l_elbow");
  std::vector<double> x = Zero();
  x[elbow] = db_.joint(elbow).upper + 0.5;  // beyond the upper limit
  for (int k = 0; k < 240; ++k) lim.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
  EXPECT_NEAR(lim.position()[elbow], db_.joint(elbow).upper, 1e-9);  // arrives at the limit, not past it
  EXPECT_LE(lim.position()[elbow], db_.joint(elbow).upper);
  EXPECT_GE(lim.saturations()[elbow].position, 240u);
  for (int j = 0; j < db_.num_joints(); ++j) {
    if (j != elbow) {
      EXPECT_EQ(lim.saturations()[j].total(), 0u) << db_.joint(j).name;
    }
  }
  EXPECT_EQ(lim.saturated_mask(), 1u << elbow);
}

TEST_F(JointLimiterTest, VelocityLimitCutsAFastMotion) {
  JointLimiter lim(db_);
  const int yaw = Index("neck_yaw");  // +-60 deg, 4 rad/s, 40 rad/s^2
  const double vmax = db_.joint(yaw).velocity;
  std::vector<double> prev_v = Zero();
  double peak = 0.0;
  for (int k = 0; k < 1200; ++k) {
    std::vector<double> x = Zero();
    const double t = k * kPeriod;
    x[yaw] = 0.9 * std::sin(6.0 * t) * std::min(1.0, t);  // asks for up to 5.4 rad/s > 4
    lim.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
    ASSERT_TRUE(WithinLimits(lim, prev_v)) << "step " << k;
    prev_v.assign(lim.velocity().begin(), lim.velocity().end());
    peak = std::max(peak, std::abs(lim.velocity()[yaw]));
  }
  EXPECT_NEAR(peak, vmax, 1e-9);
  EXPECT_GT(lim.saturations()[yaw].velocity, 0u);
  EXPECT_EQ(lim.total_saturations(), lim.saturations()[yaw].total());
}

TEST_F(JointLimiterTest, AStepBecomesAnAccelerationLimitedRampWithoutOvershoot) {
  const int elbow = Index("l_elbow");  // 0..135 deg, 6 rad/s, 60 rad/s^2
  const double a = db_.joint(elbow).acceleration, vmax = db_.joint(elbow).velocity;
  const double goal = 1.0;
  // the time-optimal trapezoid: accelerate to vmax, cruise, brake
  const double optimal = vmax / a + goal / vmax;
  // within a few periods of it: the live budget's plan (fewer Newton steps) settles its braking a
  // period later than the preview budget's
  for (const auto& [budget, slack] : {std::pair{JointLimiter::kLiveIterations, 3}, std::pair{JointLimiter::kPreviewIterations, 2}}) {
    JointLimiterConfig config;
    config.plan_iterations = budget;
    JointLimiter lim(db_, config);
    std::vector<double> x = Zero(), prev_v = Zero();
    x[elbow] = goal;
    double arrived = -1.0;
    for (int k = 0; k < 120; ++k) {
      lim.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
      ASSERT_TRUE(WithinLimits(lim, prev_v)) << "step " << k;
      prev_v.assign(lim.velocity().begin(), lim.velocity().end());
      ASSERT_LE(lim.position()[elbow], goal + 1e-12) << "overshoot at step " << k;
      if (arrived < 0 && std::abs(lim.position()[elbow] - goal) < 1e-9) arrived = (k + 1) * kPeriod;
    }
    ASSERT_GT(arrived, 0.0) << "budget " << budget;
    EXPECT_GE(arrived, optimal - kPeriod) << "budget " << budget;
    EXPECT_LE(arrived, optimal + slack * kPeriod) << "budget " << budget;
    EXPECT_EQ(lim.velocity()[elbow], 0.0) << "budget " << budget;
    RecordProperty("step_arrival_s_budget_" + std::to_string(budget), std::to_string(arrived));
  }
}

TEST_F(JointLimiterTest, HoldsTheLastCommandWhenTheUpstreamGoesSilent) {
  JointLimiterConfig config;
  config.timeout = 0.1;
  config.hold_period = 0.02;
  JointLimiter lim(db_, config);
  EXPECT_FALSE(lim.OnIdle(0));  // nothing to hold before the first target
  int64_t t = 0;
  lim.Reset(SmoothPose(db_, 0.0));
  for (int k = 0; k < 120; ++k) {
    t = k * kPeriodNs;
    lim.OnTarget(SmoothPose(db_, t * 1e-9), t, t);
  }
  const std::vector<double> last(lim.position().begin(), lim.position().end());
  EXPECT_FALSE(lim.holding());
  EXPECT_FALSE(lim.OnIdle(t + 50'000'000));  // 50 ms of silence: still waiting
  EXPECT_FALSE(lim.holding());
  ASSERT_TRUE(lim.OnIdle(t + 100'000'001));  // past the timeout: hold
  EXPECT_TRUE(lim.holding());
  for (int j = 0; j < db_.num_joints(); ++j) {
    EXPECT_EQ(lim.position()[j], last[j]);
    EXPECT_EQ(lim.velocity()[j], 0.0);
  }
  EXPECT_FALSE(lim.OnIdle(t + 110'000'000));  // the next held command is due a hold period later
  ASSERT_TRUE(lim.OnIdle(t + 120'000'001));
  EXPECT_NEAR(lim.period(), 0.02, 1e-12);
  for (int j = 0; j < db_.num_joints(); ++j) EXPECT_EQ(lim.position()[j], last[j]);
}

TEST_F(JointLimiterTest, RampsBackWithoutAJumpWhenTheUpstreamReturns) {
  JointLimiter lim(db_);
  int64_t t = 0;
  lim.Reset(SmoothPose(db_, 0.0));
  for (int k = 0; k < 60; ++k) {
    t = k * kPeriodNs;
    lim.OnTarget(SmoothPose(db_, t * 1e-9), t, t);
  }
  t += 500'000'000;  // half a second of silence
  ASSERT_TRUE(lim.OnIdle(t));
  ASSERT_TRUE(lim.holding());
  const std::vector<double> held(lim.position().begin(), lim.position().end());

  // the performer moved meanwhile: the stream returns 10 s further into the motion
  std::vector<double> prev_v = Zero();
  double first_jump = 0.0, gap = 0.0;
  int caught_up = -1;
  for (int k = 0; k < 600; ++k) {
    t += kPeriodNs;
    const double motion_t = 10.0 + k * kPeriod;
    const std::vector<double> x = SmoothPose(db_, motion_t);
    if (k == 0) {
      for (int j = 0; j < db_.num_joints(); ++j) gap = std::max(gap, std::abs(x[j] - held[j]));
    }
    lim.OnTarget(x, static_cast<int64_t>(motion_t * 1e9), t);
    ASSERT_TRUE(WithinLimits(lim, prev_v)) << "step " << k;  // no jump: velocity and acceleration bounded
    if (k == 0) {
      for (int j = 0; j < db_.num_joints(); ++j) first_jump = std::max(first_jump, std::abs(lim.position()[j] - held[j]));
    }
    prev_v.assign(lim.velocity().begin(), lim.velocity().end());
    double err = 0.0;
    for (int j = 0; j < db_.num_joints(); ++j) err = std::max(err, std::abs(lim.position()[j] - x[j]));
    if (caught_up < 0 && err < 1e-9) caught_up = k;
  }
  EXPECT_FALSE(lim.holding());
  EXPECT_GT(gap, 0.3);                // rad: a real jump was asked for
  EXPECT_LT(first_jump, 0.01);        // rad: the first command moved a tiny step from rest (a dt^2 scale)
  ASSERT_GE(caught_up, 0);            // and then the motion is tracked exactly again
  EXPECT_LT(caught_up, 300);
  RecordProperty("catch_up_steps", std::to_string(caught_up));
}

TEST_F(JointLimiterTest, WristsAndEyesFollowTheirRule) {
  std::vector<double> x = Zero();
  for (int j = 0; j < db_.num_joints(); ++j) {
    if (!db_.joint(j).mocap) x[j] = 0.2;
  }
  JointLimiter held(db_);  // default: held at 0
  JointLimiterConfig follow_config;
  follow_config.wrists = NonMocapRule::kFromPose;
  follow_config.eyes = NonMocapRule::kFromPose;
  JointLimiter follows(db_, follow_config);
  for (int k = 0; k < 240; ++k) {
    held.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
    follows.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
  }
  for (int j = 0; j < db_.num_joints(); ++j) {
    if (db_.joint(j).mocap) continue;
    EXPECT_EQ(held.position()[j], 0.0) << db_.joint(j).name;
    EXPECT_NEAR(follows.position()[j], 0.2, 1e-9) << db_.joint(j).name;
  }
  // a NaN on a held joint does not matter; on a followed one it rejects the pose
  x[Index("l_eye_pan")] = NAN;
  EXPECT_TRUE(held.OnTarget(x, 240 * kPeriodNs, 240 * kPeriodNs));
  EXPECT_FALSE(follows.OnTarget(x, 240 * kPeriodNs, 240 * kPeriodNs));
}

TEST_F(JointLimiterTest, RejectsNonFiniteTargetsAndKeepsItsState) {
  JointLimiter lim(db_);
  std::vector<double> x = SmoothPose(db_, 1.0);
  lim.Reset(x);
  ASSERT_TRUE(lim.OnTarget(x, 0, 0));
  const std::vector<double> before(lim.position().begin(), lim.position().end());
  x[Index("r_knee")] = INFINITY;
  EXPECT_FALSE(lim.OnTarget(x, kPeriodNs, kPeriodNs));
  x[Index("r_knee")] = NAN;
  EXPECT_FALSE(lim.OnTarget(x, 2 * kPeriodNs, 2 * kPeriodNs));
  EXPECT_EQ(lim.rejected(), 2u);
  for (int j = 0; j < db_.num_joints(); ++j) EXPECT_EQ(lim.position()[j], before[j]);
}

TEST_F(JointLimiterTest, RejectsOutOfOrderSamplesAndCountsThem) {
  JointLimiter lim(db_);
  std::vector<double> x = SmoothPose(db_, 0.0);
  lim.Reset(x);
  ASSERT_TRUE(lim.OnTarget(x, 10 * kPeriodNs, 10 * kPeriodNs));
  const std::vector<double> before(lim.position().begin(), lim.position().end());
  x[Index("l_elbow")] += 0.1;
  EXPECT_FALSE(lim.OnTarget(x, 9 * kPeriodNs, 11 * kPeriodNs));   // older than the last
  EXPECT_FALSE(lim.OnTarget(x, 10 * kPeriodNs, 11 * kPeriodNs));  // the same instant again
  EXPECT_EQ(lim.out_of_order(), 2u);
  EXPECT_EQ(lim.rejected(), 0u);
  for (int j = 0; j < db_.num_joints(); ++j) EXPECT_EQ(lim.position()[j], before[j]);
  EXPECT_TRUE(lim.OnTarget(x, 11 * kPeriodNs, 11 * kPeriodNs));
}

// With preview S the command is the one for the target S before the newest, made with the targets
// after it known; a motion inside the limits is then passed through exactly, S late.
TEST_F(JointLimiterTest, PreviewCommandsTheTargetThePreviewBeforeTheNewest) {
  JointLimiterConfig config;
  config.preview = 0.05;  // 6 periods at 120 Hz
  JointLimiter lim(db_, config);
  lim.Reset(SmoothPose(db_, 0.0));
  int made = 0;
  for (int k = 0; k < 600; ++k) {
    const int64_t t = k * kPeriodNs;
    ASSERT_TRUE(lim.OnTarget(SmoothPose(db_, t * 1e-9), t, t));
    if (!lim.command_ready()) {
      EXPECT_LT(k, 6);
      continue;
    }
    ++made;
    ASSERT_EQ(lim.command_lag_targets(), 6);
    const std::vector<double> x = SmoothPose(db_, (k - 6) * kPeriod);
    for (int j = 0; j < db_.num_joints(); ++j) ASSERT_NEAR(lim.position()[j], x[j], kExact) << db_.joint(j).name;
  }
  EXPECT_EQ(made, 594);
  EXPECT_EQ(lim.total_saturations(), 0u);
}

// A motion beyond DB's limits (a fast swing of every mocap joint): the planned tracker keeps nearer
// the performer than the plain braking tracker (horizon 0), and preview nearer still; the limits hold
// for all three.
TEST_F(JointLimiterTest, PlanningAndPreviewKeepNearerThePerformerThanThePlainTracker) {
  auto rms = [&](double horizon, double preview) {
    JointLimiterConfig config;
    config.horizon = horizon;
    config.preview = preview;
    JointLimiter lim(db_, config);
    std::vector<double> prev_v = Zero();
    double sum = 0.0;
    long count = 0;
    const int lag = static_cast<int>(std::lround(preview / kPeriod));
    for (int k = 0; k < 1200; ++k) {
      const int64_t t = k * kPeriodNs;
      lim.OnTarget(SmoothPose(db_, t * 1e-9, 6.0), t, t);  // 6x: beyond the velocity and acceleration limits
      if (!lim.command_ready()) continue;
      EXPECT_TRUE(WithinLimits(lim, prev_v)) << "step " << k;
      prev_v.assign(lim.velocity().begin(), lim.velocity().end());
      if (k < 240) continue;  // after the start
      const std::vector<double> x = SmoothPose(db_, (k - lag) * kPeriod, 6.0);
      for (int j = 0; j < db_.num_joints(); ++j) {
        if (!db_.joint(j).mocap) continue;
        sum += (lim.position()[j] - x[j]) * (lim.position()[j] - x[j]);
        ++count;
      }
    }
    return std::sqrt(sum / count);
  };
  const double plain = rms(0.0, 0.0), planned = rms(0.25, 0.0), preview = rms(0.25, 0.1);
  RecordProperty("plain_rms_deg", std::to_string(plain * 180 / M_PI));
  RecordProperty("planned_rms_deg", std::to_string(planned * 180 / M_PI));
  RecordProperty("preview_rms_deg", std::to_string(preview * 180 / M_PI));
  EXPECT_GT(plain, 0.05);  // rad: the motion is really beyond DB
  EXPECT_LT(planned, 0.8 * plain);
  EXPECT_LT(preview, 0.6 * plain);
}

TEST_F(JointLimiterTest, ThePlanBudgetFollowsTheModeUnlessSet) {
  // the budget resolved: by the mode when 0, else as set
  JointLimiterConfig config;
  EXPECT_EQ(JointLimiter(db_, config).newton_iterations(), JointLimiter::kLiveIterations);
  config.preview = 0.1;
  EXPECT_EQ(JointLimiter(db_, config).newton_iterations(), JointLimiter::kPreviewIterations);
  config.plan_iterations = 3;
  EXPECT_EQ(JointLimiter(db_, config).newton_iterations(), 3);
  // on a stream beyond DB's limits: the solver's steps follow the budget, the commands stay inside
  // the limits whatever it is, and the default live run is the run with the live budget set
  struct Run {
    uint64_t iterations = 0, planned = 0;
    std::vector<double> last;
  };
  auto run = [&](int budget) {
    JointLimiterConfig c;
    c.plan_iterations = budget;
    JointLimiter lim(db_, c);
    std::vector<double> prev_v = Zero();
    for (int k = 0; k < 600; ++k) {
      const int64_t t = k * kPeriodNs;
      lim.OnTarget(SmoothPose(db_, t * 1e-9, 6.0), t, t);
      EXPECT_TRUE(WithinLimits(lim, prev_v)) << "budget " << budget << ", step " << k;
      prev_v.assign(lim.velocity().begin(), lim.velocity().end());
    }
    return Run{lim.plan_iterations(), lim.planned_steps(), std::vector<double>(lim.position().begin(), lim.position().end())};
  };
  const Run one = run(1), by_mode = run(0), live = run(JointLimiter::kLiveIterations), eight = run(8);
  ASSERT_GT(one.planned, 100u);  // the planned tracker really ran
  EXPECT_LE(one.iterations, one.planned * static_cast<uint64_t>(db_.num_joints()));
  EXPECT_LT(one.iterations, live.iterations);
  EXPECT_LT(live.iterations, eight.iterations);
  EXPECT_EQ(by_mode.iterations, live.iterations);
  EXPECT_EQ(by_mode.last, live.last);
}

TEST_F(JointLimiterTest, BrakingAndTheStopPostureStayWithinTheLimits) {
  JointLimiter lim(db_);
  const int yaw = Index("neck_yaw");
  std::vector<double> x = Zero(), prev_v = Zero();
  for (int k = 0; k < 30; ++k) {  // the neck turning fast
    x[yaw] = 0.04 * k;
    lim.OnTarget(x, k * kPeriodNs, k * kPeriodNs);
    prev_v.assign(lim.velocity().begin(), lim.velocity().end());
  }
  const double v = lim.velocity()[yaw];
  ASSERT_GT(v, 1.0);
  std::vector<double> stop(db_.num_joints());
  lim.StopPosture(stop);
  const double a = db_.joint(yaw).acceleration;
  EXPECT_NEAR(stop[yaw], lim.position()[yaw] + v * v / (2 * a), 1e-12);
  // redo the step braking
  x[yaw] = 0.04 * 30;
  lim.OnTarget(x, 30 * kPeriodNs, 30 * kPeriodNs);
  lim.BrakeJoints(1u << yaw);
  EXPECT_NEAR(lim.velocity()[yaw], v - a * kPeriod, 1e-9);
  EXPECT_TRUE(WithinLimits(lim, prev_v));
}

TEST_F(JointLimiterTest, ConfigErrorsNameTheField) {
  JointLimiterConfig config;
  config.timeout = 0.0;
  try {
    JointLimiter lim(db_, config);
    FAIL() << "accepted timeout 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("JointLimiterConfig.timeout"), std::string::npos) << e.what();
  }
  config = {};
  config.nominal_period = 1.0;  // longer than the timeout
  EXPECT_THROW(JointLimiter(db_, config), std::invalid_argument);
  EXPECT_THROW(JointLimiter(db_).Reset(std::vector<double>(3, 0.0)), std::invalid_argument);
  config = {};
  config.preview = 2.0;
  try {
    JointLimiter lim(db_, config);
    FAIL() << "accepted preview 2 s";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("JointLimiterConfig.preview"), std::string::npos) << e.what();
  }
  config = {};
  config.plan_iterations = 17;
  try {
    JointLimiter lim(db_, config);
    FAIL() << "accepted plan_iterations 17";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("JointLimiterConfig.plan_iterations"), std::string::npos) << e.what();
  }
  config.plan_iterations = -1;
  EXPECT_THROW(JointLimiter(db_, config), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
