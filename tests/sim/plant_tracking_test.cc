// The plant on smooth human motion, as the pipeline feeds it: poses at the capture rate through the
// limiter, commands arriving with transport jitter, played at 420 Hz. The integration test asserts a
// joint tracking error RMS under 2 deg after the first second; here, with no DDS in between, the
// plant must stay well inside that.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/limits/joint_limiter.h"
#include "sim/plant/plant_controller.h"

namespace mimic {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kRmsBound = 0.5 * kDeg;   // rad, 4x under the integration test's 2 deg
constexpr double kMaxBound = 2.0 * kDeg;   // rad, the worst joint at the worst tick

// A performer's smooth motion: per mocap joint, three sines of 0.15-1.15 Hz over up to 55 % of DB's
// range around the middle (peak speeds up to ~4 rad/s, so the limiter cuts some peaks). Wrists and
// eyes are left to the limiter's rule (held at 0).
class SmoothMotion {
 public:
  SmoothMotion(const KinematicModel& db, double speed, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (const Joint& j : db.joints()) {
      Terms t;
      const double range = j.upper - j.lower;
      t.mid = j.mocap ? j.lower + 0.5 * range : 0.0;
      for (int k = 0; k < 3; ++k) {
        t.amp[k] = j.mocap ? 0.15 / (k + 1) * range : 0.0;
        t.freq[k] = speed * (0.15 + u(rng));
        t.phase[k] = 2 * M_PI * u(rng);
      }
      terms_.push_back(t);
    }
  }
  void At(double t, std::vector<double>& q) const {
    for (size_t j = 0; j < terms_.size(); ++j) {
      const Terms& s = terms_[j];
      q[j] = s.mid;
      for (int k = 0; k < 3; ++k) q[j] += s.amp[k] * std::sin(2 * M_PI * s.freq[k] * t + s.phase[k]);
    }
  }

 private:
  struct Terms {
    double mid = 0, amp[3] = {}, freq[3] = {}, phase[3] = {};
  };
  std::vector<Terms> terms_;
};

struct Tracking {
  double rms = 0.0;        // rad, over every joint and tick after the first second
  double worst = 0.0;      // rad
  std::string worst_joint;
  uint64_t torque_saturations = 0;
  uint64_t limiter_saturations = 0;
  bool torques_inside = true;
  bool commands_inside = true;
};

// `seconds` of motion captured at `rate` Hz, each pose limited and arriving 0.3 ms + up to `jitter`
// s after its capture instant, the plant ticking at 420 Hz.
Tracking Track(double speed, double rate, double jitter, double seconds, unsigned seed) {
  const KinematicModel db = KinematicModel::Db();
  const int n = db.num_joints();
  SmoothMotion motion(db, speed, seed);
  JointLimiter limiter(db);
  PlantController plant(db);
  std::mt19937 rng(seed + 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> pose(n);
  const double tick = plant.tick_period(), period = 1.0 / rate;
  int frame = 0;
  double arrival = 0.0003;
  Tracking out;
  double sum = 0.0;
  long count = 0;
  for (int k = 0; k * tick < seconds; ++k) {
    const double now = k * tick;
    while (arrival <= now) {
      const double t = frame * period;
      motion.At(t, pose);
      const auto stamp = static_cast<int64_t>(t * 1e9);
      limiter.OnTarget(pose, stamp, stamp);
      for (int j = 0; j < n; ++j) {
        const double q = limiter.position()[j];
        out.commands_inside = out.commands_inside && q >= db.joint(j).lower && q <= db.joint(j).upper;
      }
      plant.AddTarget(limiter.position(), limiter.period());
      ++frame;
      arrival = frame * period + 0.0003 + jitter * u(rng);
    }
    plant.Tick();
    for (int j = 0; j < n; ++j) {
      out.torques_inside = out.torques_inside && std::abs(plant.torque()[j]) <= db.joint(j).effort;
    }
    if (now < 1.0) continue;
    for (int j = 0; j < n; ++j) {
      const double e = plant.tracking_error()[j];
      sum += e * e;
      ++count;
      if (std::abs(e) > out.worst) {
        out.worst = std::abs(e);
        out.worst_joint = db.joint(j).name;
      }
    }
  }
  out.rms = std::sqrt(sum / count);
  out.torque_saturations = plant.plant().total_torque_saturations();
  out.limiter_saturations = limiter.total_saturations();
  return out;
}

void Expect(const Tracking& t, const char* what) {
  EXPECT_LT(t.rms, kRmsBound) << what;
  EXPECT_LT(t.worst, kMaxBound) << what << " (" << t.worst_joint << ")";
  EXPECT_TRUE(t.torques_inside) << what;
  EXPECT_TRUE(t.commands_inside) << what;
  testing::Test::RecordProperty(std::string(what) + "_rms_deg", std::to_string(t.rms / kDeg));
  testing::Test::RecordProperty(std::string(what) + "_max_deg", std::to_string(t.worst / kDeg) + " " + t.worst_joint);
  testing::Test::RecordProperty(std::string(what) + "_torque_saturations", std::to_string(t.torque_saturations));
}

TEST(PlantTracking, SmoothHumanMotionAt120Hz) {
  const Tracking t = Track(1.0, 120.0, 0.0005, 20.0, 3);
  Expect(t, "120Hz");
  EXPECT_GT(t.limiter_saturations, 0u);  // the motion reaches DB's limits now and then
}

TEST(PlantTracking, SmoothHumanMotionAtAnOptotrakRateWithJitter) {
  // 32 markers on a Certus: 4600 / 34 = 135 Hz; arrivals up to 2 ms late
  Expect(Track(1.0, 4600.0 / 34.0, 0.002, 20.0, 5), "135Hz");
}

TEST(PlantTracking, FasterMotionAt500Hz) {
  Expect(Track(1.5, 500.0, 0.001, 15.0, 7), "500Hz");
}

}  // namespace
}  // namespace mimic
