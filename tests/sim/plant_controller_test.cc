// The plant as the node drives it: holding before and after commands, missed ticks, targets outside
// DB's limits clamped and counted.
#include "sim/plant/plant_controller.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mimic {
namespace {

class PlantControllerTest : public testing::Test {
 protected:
  PlantControllerTest() : db_(KinematicModel::Db()), plant_(db_) {}
  const KinematicModel db_;
  PlantController plant_;
};

TEST_F(PlantControllerTest, HoldsUntilCommandedAndAgainAfterTheTimeout) {
  EXPECT_TRUE(plant_.holding());
  std::vector<double> q(db_.num_joints(), 0.0);
  const int elbow = db_.JointIndex("r_elbow");
  for (int k = 1; k <= 60; ++k) {
    q[elbow] = 0.005 * k;
    plant_.AddTarget(q, 1.0 / 120.0);
    EXPECT_FALSE(plant_.holding());
    for (int t = 0; t < 3; ++t) plant_.Tick();
  }
  // silence: after the 0.1 s timeout the plant says it holds, and it holds at rest near the last
  // target (the reference ran on for about a command period at the ramp's 0.6 rad/s, then braked)
  for (int t = 0; t < 30; ++t) plant_.Tick();  // 33 ticks = 79 ms since the last command
  EXPECT_FALSE(plant_.holding());
  for (int t = 0; t < 420; ++t) plant_.Tick();
  EXPECT_TRUE(plant_.holding());
  EXPECT_TRUE(plant_.interpolator().stalled());
  EXPECT_GE(plant_.reference()[elbow], 0.3);
  EXPECT_LT(plant_.reference()[elbow], 0.3 + 0.6 * 0.025);
  EXPECT_NEAR(plant_.position()[elbow], plant_.reference()[elbow], 1e-4);
  // held commands (the limiter holding at its last command) bring it back there, smoothly, and do
  // not end the holding
  for (int k = 0; k < 10; ++k) {
    plant_.AddTarget(q, 0.02, nullptr, /*fresh=*/false);
    for (int t = 0; t < 8; ++t) {
      const double before = plant_.reference()[elbow];
      plant_.Tick();
      EXPECT_LT(std::abs(plant_.reference()[elbow] - before), 0.6 * plant_.tick_period());
    }
  }
  EXPECT_TRUE(plant_.holding());
  EXPECT_NEAR(plant_.reference()[elbow], 0.3, 1e-9);
  EXPECT_NEAR(plant_.position()[elbow], 0.3, 1e-4);
  EXPECT_LT(plant_.tracking_error_rms(), 1e-4);
}

TEST_F(PlantControllerTest, MissedTicksAdvanceTimeAndTheReference) {
  std::vector<double> q(db_.num_joints(), 0.0);
  plant_.AddTarget(q, 0.01);
  plant_.Tick();
  const double t0 = plant_.plant().time();
  plant_.Tick(4);  // three ticks missed before this one
  EXPECT_EQ(plant_.tick_count(), 5);
  EXPECT_NEAR(plant_.plant().time() - t0, 4 * plant_.tick_period(), 1e-12);
}

TEST_F(PlantControllerTest, TargetsOutsideTheLimitsAreClampedAndCounted) {
  std::vector<double> q(db_.num_joints(), 0.0);
  const int knee = db_.JointIndex("l_knee"), yaw = db_.JointIndex("waist_yaw");
  q[knee] = -0.5;  // the knee does not bend backwards
  q[yaw] = 3.0;
  int clamped = 0;
  plant_.AddTarget(q, 0.01, &clamped);
  EXPECT_EQ(clamped, 2);
  for (int t = 0; t < 840; ++t) {
    plant_.Tick();
    for (int j = 0; j < db_.num_joints(); ++j) {
      ASSERT_GE(plant_.reference()[j], db_.joint(j).lower);
      ASSERT_LE(plant_.reference()[j], db_.joint(j).upper);
    }
  }
  EXPECT_NEAR(plant_.reference()[knee], db_.joint(knee).lower, 1e-12);
  EXPECT_NEAR(plant_.reference()[yaw], db_.joint(yaw).upper, 1e-12);
}

}  // namespace
}  // namespace mimic
