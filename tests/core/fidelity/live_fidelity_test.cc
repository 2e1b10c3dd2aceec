// LiveFidelity, fed samples in the order they would arrive (the performer's a few ms after its
// capture, the robot's at its tick): it agrees with CompareJointSeries over the same samples, follows
// a change of the delay within its window, drops what the performer never reaches, and allocates
// nothing once built.

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/fidelity/fidelity.h"
#include "core/fidelity/live_fidelity.h"
#include "tests/allocation_counter.h"
#include "tests/core/fidelity/fidelity_test_series.h"

namespace mimic {
namespace {

using fidelity_test::Motion;
using fidelity_test::Sample;
using fidelity_test::Times;

constexpr int64_t kPerformerLatency = 3'000'000;  // ns from capture to arrival
constexpr double kInterpolation = 1e-3;            // rad (fidelity_test.cc)

/// Feeds both series to `live` in arrival order: a performer sample at t + latency, a robot one at t.
void Feed(LiveFidelity& live, const JointSeries& performer, const JointSeries& robot, int64_t until_ns = INT64_MAX) {
  int p = 0, r = 0;
  std::vector<double> q(performer.num_joints());
  while (p < performer.size() || r < robot.size()) {
    const int64_t tp = p < performer.size() ? performer.t_ns[p] + kPerformerLatency : INT64_MAX;
    const int64_t tr = r < robot.size() ? robot.t_ns[r] : INT64_MAX;
    if (std::min(tp, tr) > until_ns) return;
    if (tp <= tr) {
      Eigen::VectorXd::Map(q.data(), q.size()) = performer.q.col(p);
      live.AddPerformer(performer.t_ns[p++], q);
    } else {
      Eigen::VectorXd::Map(q.data(), q.size()) = robot.q.col(r);
      live.AddRobot(robot.t_ns[r++], q);
    }
  }
}

class LiveFidelityTest : public ::testing::Test {
 protected:
  const KinematicModel db_ = KinematicModel::Db();
  const std::vector<int> mocap_ = MocapJoints(db_);
  const Motion motion_;
  const JointSeries performer_ = Sample(Times(0.0, 20.0, 100.0, 0.3), [&](double t) { return motion_.At(t); });
  JointSeries Robot(const std::function<double(double)>& delay, double t1 = 20.0) const {
    return Sample(Times(0.0, t1, 420.0), [&](double t) { return motion_.At(t - delay(t)); });
  }
};

TEST_F(LiveFidelityTest, AgreesWithTheOfflineFiguresOverAWindowHoldingEverything) {
  LiveFidelityConfig c;
  c.window = 30;
  const double d = 0.0374;
  const JointSeries robot = Robot([&](double) { return d; });
  LiveFidelity live(mocap_, fidelity_test::kJoints, c);
  Feed(live, performer_, robot);
  const LiveFidelityView v = live.View();
  const FidelityReport r = CompareJointSeries(db_, performer_, robot, mocap_);

  ASSERT_TRUE(v.valid);
  EXPECT_EQ(v.compared, r.compared);
  EXPECT_EQ(v.total_compared, r.compared);
  EXPECT_NEAR(v.rms_zero, r.at_zero.overall.rms, 1e-12);
  EXPECT_NEAR(v.max_zero, r.at_zero.overall.max, 1e-12);
  EXPECT_GT(v.rms_zero, 0.05);
  EXPECT_NEAR(v.lag, d, 2e-4);  // the parabola between grid points
  EXPECT_LT(v.rms_best, kInterpolation);
  EXPECT_LT(v.max_best, 0.01);  // at the grid lag nearest: within 0.4 ms of the delay
  EXPECT_FALSE(v.best_at_limit);
  EXPECT_EQ(v.num_joints, 22);
  EXPECT_EQ(v.performer_rejected, 0);
  EXPECT_EQ(v.robot_rejected, 0);
}

TEST_F(LiveFidelityTest, TheWorstJointIsTheOneWithAnOffset) {
  const int knee = db_.JointIndex("l_knee");
  const JointSeries robot = Sample(Times(0.0, 20.0, 420.0), [&](double t) {
    Eigen::VectorXd q = motion_.At(t - 0.02);
    q[knee] += 0.2;
    return q;
  });
  LiveFidelity live(mocap_, fidelity_test::kJoints);
  Feed(live, performer_, robot);
  const LiveFidelityView v = live.View();
  ASSERT_TRUE(v.valid);
  EXPECT_EQ(v.worst_joint, knee);
  EXPECT_NEAR(v.worst_rms, 0.2, kInterpolation);
  EXPECT_NEAR(v.lag, 0.02, 5e-4);
}

TEST_F(LiveFidelityTest, FollowsAChangeOfTheDelayWithinItsWindow) {
  // 40 ms for the first 10 s, then 120 ms; window 5 s
  const JointSeries robot = Robot([](double t) { return t < 10.0 ? 0.04 : 0.12; });
  LiveFidelityConfig c;
  c.window = 5;
  LiveFidelity live(mocap_, fidelity_test::kJoints, c);
  Feed(live, performer_, robot, 9'000'000'000);
  LiveFidelityView v = live.View();
  ASSERT_TRUE(v.valid);
  EXPECT_NEAR(v.lag, 0.04, 5e-4);
  EXPECT_NEAR(v.window, 6.0, 1e-9);  // 5 whole buckets and the current one
  EXPECT_NEAR(static_cast<double>(v.compared), 6.0 * 420, 10);
  Feed(live, performer_, robot);  // the rest (the samples fed already are older: rejected)
  v = live.View();
  EXPECT_NEAR(v.lag, 0.12, 5e-4);
  EXPECT_LT(v.rms_best, kInterpolation);
}

TEST_F(LiveFidelityTest, RobotSamplesThePerformerNeverReachesAreDropped) {
  LiveFidelityConfig c;
  c.robot_wait = 0.5;
  LiveFidelity live(mocap_, fidelity_test::kJoints, c);
  const JointSeries robot = Robot([](double) { return 0.0; }, 2.0);
  std::vector<double> q(fidelity_test::kJoints, 0.0);
  for (int k = 0; k < robot.size(); ++k) live.AddRobot(robot.t_ns[k], q);
  const LiveFidelityView v = live.View();
  EXPECT_FALSE(v.valid);
  EXPECT_EQ(v.total_compared, 0);
  // all but those of the last 0.5 s, which may still be reached
  EXPECT_NEAR(static_cast<double>(v.dropped_unreached), 1.5 * 420, 2);
  live.AddRobot(robot.t_ns.back(), q);  // not after the newest: rejected
  EXPECT_EQ(live.View().robot_rejected, 1);
}

TEST_F(LiveFidelityTest, APerformerGapLeavesTheRobotSamplesOverItOut) {
  // the performer silent from 8 s to 9 s; the robot far off meanwhile
  JointSeriesBuilder b(fidelity_test::kJoints);
  std::vector<double> q(fidelity_test::kJoints);
  for (int k = 0; k < performer_.size(); ++k) {
    const double s = performer_.t_ns[k] * 1e-9;
    if (s > 8.0 && s < 9.0) continue;
    Eigen::VectorXd::Map(q.data(), q.size()) = performer_.q.col(k);
    b.Add(performer_.t_ns[k], q);
  }
  const JointSeries cut = b.Build();
  const JointSeries robot = Sample(Times(0.0, 20.0, 420.0), [&](double s) {
    Eigen::VectorXd v = motion_.At(s - 0.03);
    if (s > 8.0 && s < 9.3) v.array() += 3.0;
    return v;
  });
  LiveFidelityConfig c;
  c.window = 30;
  LiveFidelity live(mocap_, fidelity_test::kJoints, c);
  Feed(live, cut, robot);
  const LiveFidelityView v = live.View();
  const FidelityReport r = CompareJointSeries(db_, cut, robot, mocap_);
  EXPECT_EQ(v.compared, r.compared);
  EXPECT_GT(v.dropped_uncovered, 400);
  EXPECT_LT(v.max_best, 0.01);
  EXPECT_NEAR(v.lag, 0.03, 5e-4);
}

TEST_F(LiveFidelityTest, BadConfigurationsAreErrorsNamingTheField) {
  LiveFidelityConfig c;
  c.window = 0.5;
  try {
    LiveFidelity live(mocap_, fidelity_test::kJoints, c);
    FAIL() << "no error";
  } catch (const FidelityError& e) {
    EXPECT_NE(std::string(e.what()).find("window"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LiveFidelity({std::vector<int>{31}}, fidelity_test::kJoints), FidelityError);
}

TEST_F(LiveFidelityTest, AddingSamplesAndViewingAllocateNothing) {
  if (!MIMIC_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  {  // the counter does count
    alloc_counter::StartCounting();
    std::vector<double> v(1000);
    EXPECT_GE(alloc_counter::StopCounting().total(), 1);
  }
  const JointSeries robot = Robot([](double) { return 0.05; });
  LiveFidelityConfig c;
  c.window = 5;
  c.performer_capacity = 256;  // the ring wraps
  LiveFidelity live(mocap_, fidelity_test::kJoints, c);
  std::vector<double> q(fidelity_test::kJoints);  // before counting
  LiveFidelityView v;
  alloc_counter::StartCounting();
  int p = 0, r = 0;
  while (p < performer_.size() || r < robot.size()) {
    const int64_t tp = p < performer_.size() ? performer_.t_ns[p] + kPerformerLatency : INT64_MAX;
    const int64_t tr = r < robot.size() ? robot.t_ns[r] : INT64_MAX;
    if (tp <= tr) {
      for (int j = 0; j < fidelity_test::kJoints; ++j) q[j] = performer_.q(j, p);
      live.AddPerformer(performer_.t_ns[p++], q);
    } else {
      for (int j = 0; j < fidelity_test::kJoints; ++j) q[j] = robot.q(j, r);
      live.AddRobot(robot.t_ns[r++], q);
    }
    if ((p + r) % 500 == 0) v = live.View();
  }
  v = live.View();
  EXPECT_EQ(alloc_counter::StopCounting().total(), 0);
  EXPECT_TRUE(v.valid);
  EXPECT_NEAR(v.lag, 0.05, 5e-4);
}

}  // namespace
}  // namespace mimic
