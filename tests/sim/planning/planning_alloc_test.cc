// The paths that run per tick or per checked state allocate nothing (STYLE habit 4): sampling a
// JointTrajectory (a 420 Hz loop following a transition) and CollisionChecker::IsFree (every state
// the planner checks). Counted at the malloc level (tests/allocation_counter.h): operator new and
// malloc (Eigen's, MuJoCo's) alike.

#include <cmath>

#include <gtest/gtest.h>

#include "sim/planning/transition_planner.h"
#include "tests/allocation_counter.h"
#include "tests/sim/planning/dense_check.h"

namespace mimic {
namespace {

constexpr double kTick = 1.0 / 420.0;  // s

TEST(PlanningAllocations, SamplingATrajectoryAtTheTickAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  PlannerOptions o;
  o.seed = 3;
  TransitionPlanner planner(db, o);
  // the right hand from in front of the belly to behind the back: a path with corners
  const Eigen::VectorXd start = testing::Posture(
      db, {{"r_shoulder_flex", 20}, {"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 120}});
  const Eigen::VectorXd goal = testing::Posture(
      db, {{"r_shoulder_flex", -40}, {"r_shoulder_abd", -4}, {"r_shoulder_rot", -60}, {"r_elbow", 75}});
  const PlanResult r = planner.Plan(start, goal);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_GE(r.trajectory.waypoints().size(), 3u);
  const JointTrajectory& t = r.trajectory;
  Eigen::VectorXd q(t.num_joints()), qd(t.num_joints()), qdd(t.num_joints());
  double sum = 0.0;

  alloc_counter::StartCounting();
  for (double time = -kTick; time <= t.duration() + 2 * kTick; time += kTick) {
    t.Sample(time, q, qd, qdd);
    t.Sample(time, q);
    sum += q.sum() + qd.sum() + qdd.sum();
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(PlanningAllocations, CollisionCheckAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(db.num_joints());
  int free = 0;

  alloc_counter::StartCounting();
  for (int k = 0; k < 200; ++k) {
    q[db.JointIndex("r_elbow")] = 0.01 * k;  // from free to the forearm in the belly and back
    q[db.JointIndex("r_shoulder_rot")] = -0.005 * k;
    free += checker.IsFree(q.data(), 0.01);
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(free, 0);
  EXPECT_LT(free, 200);
}

}  // namespace
}  // namespace mimic
