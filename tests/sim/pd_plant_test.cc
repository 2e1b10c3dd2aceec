// The PD law and physics with real MuJoCo: postures held (the T-pose too), critically damped steps,
// sine tracking on every joint, torques always inside DB's effort limits.
#include "sim/plant/pd_plant.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kTicksPerSecond = 420;

class PdPlantTest : public testing::Test {
 protected:
  PdPlantTest() : db_(KinematicModel::Db()) {}

  std::vector<double> Pose(std::initializer_list<std::pair<const char*, double>> angles_deg) const {
    std::vector<double> q(db_.num_joints(), 0.0);
    for (const auto& [name, deg] : angles_deg) q[db_.JointIndex(name)] = deg * kDeg;
    return q;
  }
  ::testing::AssertionResult TorquesInside(const PdPlant& plant) const {
    for (int j = 0; j < db_.num_joints(); ++j) {
      if (!(std::abs(plant.torque()[j]) <= db_.joint(j).effort)) {
        return ::testing::AssertionFailure() << db_.joint(j).name << " torque " << plant.torque()[j];
      }
    }
    return ::testing::AssertionSuccess();
  }
  double MaxError(const PdPlant& plant, const std::vector<double>& ref) const {
    double e = 0.0;
    for (int j = 0; j < db_.num_joints(); ++j) e = std::max(e, std::abs(ref[j] - plant.PositionNow(j)));
    return e;
  }

  const KinematicModel db_;
};

TEST_F(PdPlantTest, HoldsPosturesAgainstGravityFromADisturbedStart) {
  const std::vector<std::vector<double>> postures = {
      Pose({}),
      // T-pose: both shoulders abducted 90 deg, where flexion and rotation axes line up
      Pose({{"l_shoulder_abd", 90}, {"r_shoulder_abd", 90}}),
      Pose({{"l_shoulder_abd", 45}, {"r_shoulder_abd", 45}, {"l_elbow", 30}, {"r_elbow", 30}}),
      Pose({{"waist_pitch", 30}, {"l_hip_flex", 60}, {"l_knee", 90}, {"r_hip_flex", 60}, {"r_knee", 90},
            {"l_shoulder_flex", 90}, {"r_shoulder_flex", 90}, {"neck_pitch", 20}}),
  };
  const std::vector<double> zero(db_.num_joints(), 0.0);
  PdPlant plant(db_);
  for (size_t p = 0; p < postures.size(); ++p) {
    const std::vector<double>& ref = postures[p];
    std::vector<double> start = ref;
    for (int j = 0; j < db_.num_joints(); ++j) start[j] += 0.02 * ((j % 3) - 1);  // +-1.1 deg off
    plant.Reset(start);
    for (int k = 0; k < kTicksPerSecond; ++k) {
      plant.Tick(ref, zero);
      ASSERT_TRUE(TorquesInside(plant)) << "posture " << p << " tick " << k;
      ASSERT_TRUE(std::isfinite(plant.PositionNow(0)));
    }
    EXPECT_LT(MaxError(plant, ref), 0.01 * kDeg) << "posture " << p;  // settled after 1 s
    // and it stays there
    for (int k = 0; k < kTicksPerSecond; ++k) plant.Tick(ref, zero);
    EXPECT_LT(MaxError(plant, ref), 0.01 * kDeg) << "posture " << p;
  }
}

TEST_F(PdPlantTest, SmallStepsAreCriticallyDamped) {
  const std::vector<double> zero(db_.num_joints(), 0.0);
  PdPlant plant(db_);
  for (const char* name : {"waist_pitch", "neck_yaw", "l_shoulder_flex", "l_elbow", "r_wrist_flex", "r_knee",
                           "l_ankle", "l_eye_pan"}) {
    const int j = db_.JointIndex(name);
    const double step = 0.02;  // rad: small enough to stay inside the effort limits
    plant.Reset(zero);
    std::vector<double> ref = zero;
    ref[j] = step;
    double peak = 0.0;
    int settled = -1;
    for (int k = 0; k < kTicksPerSecond; ++k) {
      plant.Tick(ref, zero);
      ASSERT_TRUE(TorquesInside(plant));
      const double q = plant.PositionNow(j);
      peak = std::max(peak, q);
      if (std::abs(q - step) > 0.02 * step) settled = -1;
      else if (settled < 0) settled = k;
    }
    EXPECT_LT(peak, step * 1.05) << name << ": overshoot";
    ASSERT_GE(settled, 0) << name;
    EXPECT_LT(settled / static_cast<double>(kTicksPerSecond), 0.25) << name << ": 2 % settling time";
    EXPECT_EQ(plant.saturated_mask(), 0u) << name;
  }
}

TEST_F(PdPlantTest, LargeStepSaturatesWithinEffortAndStillConverges) {
  const std::vector<double> zero(db_.num_joints(), 0.0);
  PdPlant plant(db_);
  plant.Reset(zero);
  std::vector<double> ref = Pose({{"waist_pitch", 30}, {"l_hip_flex", 60}, {"r_knee", 60}});
  for (int k = 0; k < 2 * kTicksPerSecond; ++k) {
    plant.Tick(ref, zero);
    ASSERT_TRUE(TorquesInside(plant)) << "tick " << k;
  }
  EXPECT_GT(plant.total_torque_saturations(), 0u);  // the step asked for more than DB has
  EXPECT_GT(plant.torque_saturations()[db_.JointIndex("waist_pitch")], 0u);
  EXPECT_LT(MaxError(plant, ref), 0.05 * kDeg);
}

TEST_F(PdPlantTest, TracksASineOnEveryJointAtOnce) {
  PdPlant plant(db_);
  const int n = db_.num_joints();
  std::vector<double> ref(n), vel(n), mid(n), amp(n);
  for (int j = 0; j < n; ++j) {
    const Joint& jt = db_.joint(j);
    mid[j] = 0.5 * (jt.lower + jt.upper);
    amp[j] = 0.25 * (jt.upper - jt.lower);
  }
  const double w = 2 * M_PI * 0.5;  // 0.5 Hz, every joint over half its range
  plant.Reset(mid);
  double sum = 0.0, worst = 0.0;
  long count = 0;
  for (int k = 0; k < 6 * kTicksPerSecond; ++k) {
    const double t = (k + 1) / static_cast<double>(kTicksPerSecond);  // the reference for the tick's end
    for (int j = 0; j < n; ++j) {
      ref[j] = mid[j] + amp[j] * std::sin(w * t);
      vel[j] = amp[j] * w * std::cos(w * t);
    }
    plant.Tick(ref, vel);
    ASSERT_TRUE(TorquesInside(plant)) << "tick " << k;
    if (k < kTicksPerSecond) continue;
    for (int j = 0; j < n; ++j) {
      const double e = ref[j] - plant.PositionNow(j);
      sum += e * e;
      worst = std::max(worst, std::abs(e));
      ++count;
    }
  }
  const double rms = std::sqrt(sum / count);
  EXPECT_LT(rms, 0.25 * kDeg);
  EXPECT_LT(worst, 1.0 * kDeg);
  RecordProperty("sine_rms_deg", std::to_string(rms / kDeg));
  RecordProperty("sine_max_deg", std::to_string(worst / kDeg));
}

TEST_F(PdPlantTest, CoastAdvancesTimeWithTheTorquesHeld) {
  PdPlant plant(db_);
  const std::vector<double> zero(db_.num_joints(), 0.0);
  plant.Reset(zero);
  plant.Tick(zero, zero);
  const std::vector<double> tau(plant.torque().begin(), plant.torque().end());
  const double t0 = plant.time();
  plant.Coast(3);
  EXPECT_NEAR(plant.time() - t0, 3 * plant.tick_period(), 1e-12);
  for (int j = 0; j < db_.num_joints(); ++j) EXPECT_EQ(plant.torque()[j], tau[j]);
  EXPECT_NEAR(plant.timestep(), plant.tick_period() / plant.config().substeps, 1e-15);
}

TEST_F(PdPlantTest, ConfigErrorsNameTheField) {
  PdPlantConfig config;
  config.substeps = 0;
  try {
    PdPlant plant(db_, config);
    FAIL() << "accepted 0 substeps";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("PdPlantConfig.substeps"), std::string::npos) << e.what();
  }
  config = {};
  config.gains = DefaultPdGains(db_);
  config.gains.kd[3] = -1.0;
  EXPECT_THROW(PdPlant(db_, config), std::invalid_argument);
  config.gains.kd.pop_back();
  EXPECT_THROW(PdPlant(db_, config), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
