// JointTrajectory: rest-to-rest synchronised trapezoids along a piecewise-linear path.
#include "sim/planning/joint_trajectory.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kTimeTol = 1e-12;    // s
constexpr double kAngleTol = 1e-12;   // rad
constexpr double kLimitTol = 1e-9;    // relative slack on velocity / acceleration limits
constexpr double kDt = 1.0 / 4200.0;  // s: ten samples per 420 Hz tick

Eigen::VectorXd Vec(std::initializer_list<double> v) {
  Eigen::VectorXd x(v.size());
  int i = 0;
  for (double e : v) x[i++] = e;
  return x;
}

TEST(JointTrajectory, SingleJointTrapezoidHasTheClosedFormDuration) {
  // 2 rad at 1 rad/s, 2 rad/s^2: accelerate 0.5 s (0.25 rad), coast 1.5 s, brake 0.5 s
  const JointTrajectory t = JointTrajectory::Timed({Vec({0.0}), Vec({2.0})}, Vec({1.0}), Vec({2.0}));
  EXPECT_NEAR(t.duration(), 2.5, kTimeTol);
  EXPECT_NEAR(t.Position(0.5)[0], 0.25, kAngleTol);
  EXPECT_NEAR(t.Position(1.25)[0], 1.0, kAngleTol);
  EXPECT_NEAR(t.Position(2.0)[0], 1.75, kAngleTol);
}

TEST(JointTrajectory, ShortMoveIsATriangle) {
  // 0.25 rad at 2 rad/s^2 peaks at sqrt(2 * 0.25) = 0.707 rad/s, below the 1 rad/s limit:
  // 2 sqrt(0.25 / 2) s, half of it accelerating
  const JointTrajectory t = JointTrajectory::Timed({Vec({0.0}), Vec({-0.25})}, Vec({1.0}), Vec({2.0}));
  EXPECT_NEAR(t.duration(), 2.0 * std::sqrt(0.125), kTimeTol);
  Eigen::VectorXd q(1), qd(1), qdd(1);
  t.Sample(t.duration() / 2, q, qd, qdd);
  EXPECT_NEAR(q[0], -0.125, kAngleTol);
  EXPECT_NEAR(qd[0], -std::sqrt(0.5), 1e-9);
}

TEST(JointTrajectory, SlowestJointSetsThePaceAndAllArriveTogether) {
  // joint 0 moves 1 rad (limit 1 rad/s), joint 1 moves 1 rad (limit 0.5 rad/s): joint 1 paces
  const JointTrajectory t =
      JointTrajectory::Timed({Vec({0.0, 0.0}), Vec({1.0, 1.0})}, Vec({1.0, 0.5}), Vec({100.0, 100.0}));
  const JointTrajectory slow = JointTrajectory::Timed({Vec({0.0}), Vec({1.0})}, Vec({0.5}), Vec({100.0}));
  EXPECT_NEAR(t.duration(), slow.duration(), kTimeTol);
  for (double time = 0.0; time <= t.duration(); time += 0.01) {
    const Eigen::VectorXd q = t.Position(time);
    EXPECT_NEAR(q[0], q[1], kAngleTol);  // on the straight line
  }
}

TEST(JointTrajectory, RandomPathsRespectLimitsFollowThePathAndStopAtCorners) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 5.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 6;
    std::vector<Eigen::VectorXd> waypoints;
    for (int w = 0; w < 5; ++w) waypoints.push_back(Eigen::VectorXd::NullaryExpr(n, [&] { return 2.0 * u(rng); }));
    const Eigen::VectorXd v = Eigen::VectorXd::NullaryExpr(n, [&] { return pos(rng); });
    const Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(n, [&] { return 10.0 * pos(rng); });
    const JointTrajectory t = JointTrajectory::Timed(waypoints, v, a);
    ASSERT_EQ(t.waypoints().size(), waypoints.size());  // random corners: nothing merged

    // ends exact and at rest; at each waypoint time the waypoint, at rest
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (size_t w = 0; w < waypoints.size(); ++w) {
      t.Sample(t.waypoint_times()[w], q, qd, qdd);
      EXPECT_LT((q - waypoints[w]).cwiseAbs().maxCoeff(), 1e-9) << "waypoint " << w;
      EXPECT_LT(qd.cwiseAbs().maxCoeff(), 1e-9) << "waypoint " << w;
    }
    t.Sample(-1.0, q, qd, qdd);
    EXPECT_EQ(q, waypoints.front());
    t.Sample(t.duration() + 1.0, q, qd, qdd);
    EXPECT_EQ(q, waypoints.back());

    // sampled densely: within the limits, velocities the derivative of positions, on the segments
    Eigen::VectorXd q_prev = waypoints.front(), qd_prev = Eigen::VectorXd::Zero(n);
    size_t seg = 0;
    for (double time = kDt; time <= t.duration(); time += kDt) {
      t.Sample(time, q, qd, qdd);
      for (int j = 0; j < n; ++j) {
        ASSERT_LE(std::abs(qd[j]), v[j] * (1 + kLimitTol)) << "trial " << trial << " t " << time;
        ASSERT_LE(std::abs(qdd[j]), a[j] * (1 + kLimitTol)) << "trial " << trial << " t " << time;
        // finite differences: mean velocity and acceleration over one step are within the limits too
        ASSERT_LE(std::abs(q[j] - q_prev[j]) / kDt, v[j] * (1 + kLimitTol));
        ASSERT_LE(std::abs(qd[j] - qd_prev[j]) / kDt, a[j] * (1 + kLimitTol));
      }
      while (seg + 1 < t.waypoint_times().size() - 1 && time > t.waypoint_times()[seg + 1]) ++seg;
      const Eigen::VectorXd dir = waypoints[seg + 1] - waypoints[seg];
      const Eigen::VectorXd off = q - waypoints[seg];
      const double s = off.dot(dir) / dir.squaredNorm();
      EXPECT_LT((off - s * dir).norm(), 1e-9) << "off the segment at t " << time;
      EXPECT_GE(s, -1e-12);
      EXPECT_LE(s, 1 + 1e-12);
      q_prev = q;
      qd_prev = qd;
    }
  }
}

TEST(JointTrajectory, CollinearSegmentsMergeWithoutAStop) {
  const JointTrajectory merged =
      JointTrajectory::Timed({Vec({0.0, 0.0}), Vec({0.5, 1.0}), Vec({1.0, 2.0})}, Vec({1.0, 1.0}), Vec({1.0, 1.0}));
  const JointTrajectory single = JointTrajectory::Timed({Vec({0.0, 0.0}), Vec({1.0, 2.0})}, Vec({1.0, 1.0}), Vec({1.0, 1.0}));
  EXPECT_EQ(merged.waypoints().size(), 2u);
  EXPECT_NEAR(merged.duration(), single.duration(), kTimeTol);
  // a zero-length segment is dropped; a posture alone is a trajectory of duration 0
  const JointTrajectory repeated = JointTrajectory::Timed({Vec({0.0}), Vec({0.0}), Vec({1.0})}, Vec({1.0}), Vec({1.0}));
  EXPECT_EQ(repeated.waypoints().size(), 2u);
  const JointTrajectory still = JointTrajectory::Timed({Vec({0.3})}, Vec({1.0}), Vec({1.0}));
  EXPECT_EQ(still.duration(), 0.0);
  EXPECT_EQ(still.Position(1.0)[0], 0.3);
}

TEST(JointTrajectory, BadInputThrows) {
  EXPECT_THROW(JointTrajectory::Timed({}, Vec({1.0}), Vec({1.0})), std::invalid_argument);
  EXPECT_THROW(JointTrajectory::Timed({Vec({0.0}), Vec({1.0, 2.0})}, Vec({1.0}), Vec({1.0})), std::invalid_argument);
  EXPECT_THROW(JointTrajectory::Timed({Vec({0.0}), Vec({1.0})}, Vec({0.0}), Vec({1.0})), std::invalid_argument);
  EXPECT_THROW(JointTrajectory::Timed({Vec({0.0}), Vec({1.0})}, Vec({1.0}), Vec({-1.0})), std::invalid_argument);
  EXPECT_THROW(JointTrajectory::Timed({Vec({0.0}), Vec({NAN})}, Vec({1.0}), Vec({1.0})), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
