// TransitionPlanner: collision-free paths (checked every 1 deg with MuJoCo's own pipeline), timing
// within DB's limits, clear failures.
#include "sim/planning/transition_planner.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/sim/planning/dense_check.h"

namespace mimic {
namespace {

using testing::DenseChecker;
using testing::Posture;

constexpr double kLimitTol = 1e-9;       // relative slack on velocity / acceleration limits
constexpr double kTick = 1.0 / 420.0;    // s: the plant's PD period
constexpr std::uint32_t kSeed = 42;

// Seeded, and budgets far above what the requests take (a few ms), so that the paths do not
// depend on the machine's load.
PlannerOptions Seeded() {
  PlannerOptions o;
  o.seed = kSeed;
  o.solve_time = 5.0;
  o.simplify_time = 5.0;
  return o;
}

// Right hand in front of the belly (forearm folded across it) and behind the back: the straight
// line swings the forearm through the torso.
Eigen::VectorXd HandBeforeBelly(const KinematicModel& db) {
  return Posture(db, {{"r_shoulder_flex", 20}, {"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 120}});
}
Eigen::VectorXd HandBehindBack(const KinematicModel& db) {
  return Posture(db, {{"r_shoulder_flex", -40}, {"r_shoulder_abd", -4}, {"r_shoulder_rot", -60}, {"r_elbow", 75}});
}
// Right forearm and hand inside the belly (arm turned in, elbow folded).
Eigen::VectorXd HandInTorso(const KinematicModel& db) {
  return Posture(db, {{"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 134}});
}

// Samples of the trajectory at 420 Hz and 10x finer: within the (scaled) limits, and positions
// consistent with velocities.
void ExpectTimingWithinLimits(const JointTrajectory& t, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
  const int n = t.num_joints();
  for (double dt : {kTick, kTick / 10}) {
    Eigen::VectorXd q(n), qd(n), qdd(n), q_prev = t.waypoints().front(), qd_prev = Eigen::VectorXd::Zero(n);
    for (double time = dt; time <= t.duration() + dt; time += dt) {
      t.Sample(time, q, qd, qdd);
      for (int j = 0; j < n; ++j) {
        ASSERT_LE(std::abs(qd[j]), v[j] * (1 + kLimitTol)) << "joint " << j << " t " << time;
        ASSERT_LE(std::abs(qdd[j]), a[j] * (1 + kLimitTol)) << "joint " << j << " t " << time;
        ASSERT_LE(std::abs(q[j] - q_prev[j]) / dt, v[j] * (1 + kLimitTol)) << "joint " << j << " t " << time;
        ASSERT_LE(std::abs(qd[j] - qd_prev[j]) / dt, a[j] * (1 + kLimitTol)) << "joint " << j << " t " << time;
      }
      q_prev = q;
      qd_prev = qd;
    }
    EXPECT_EQ(q, t.waypoints().back());
  }
}

TEST(TransitionPlanner, HandThroughTorsoStraightLineCollidesThePlanDoesNot) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  DenseChecker dense(db);
  const Eigen::VectorXd start = HandBeforeBelly(db), goal = HandBehindBack(db);

  // the straight line: MuJoCo finds the right forearm or hand in the torso on the way
  bool torso = false;
  for (const Eigen::VectorXd& q : DenseChecker::DenseSamples({start, goal}))
    for (const std::string& hit : dense.Collisions(q))
      if (hit == "torso-r_lower_arm" || hit == "torso-r_hand") torso = true;
  ASSERT_TRUE(torso);
  EXPECT_FALSE(planner.IsMotionValid(start, goal));

  const PlanResult r = planner.Plan(start, goal);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_FALSE(r.direct);
  EXPECT_EQ(r.margin, planner.options().margin);
  ASSERT_GE(r.path.size(), 3u);  // at least one corner around the torso
  EXPECT_EQ(r.path.front(), start);
  EXPECT_EQ(r.path.back(), goal);
  EXPECT_EQ(dense.CheckPath(r.path), "");
  // the trajectory follows that path: its samples are free too
  std::vector<Eigen::VectorXd> samples;
  for (double time = 0.0; time <= r.trajectory.duration() + kTick; time += kTick) samples.push_back(r.trajectory.Position(time));
  EXPECT_EQ(dense.CheckPath(samples), "");
  ExpectTimingWithinLimits(r.trajectory, planner.velocity_limit(), planner.acceleration_limit());
}

TEST(TransitionPlanner, RandomValidPairsGiveDenselyFreePathsWithinLimits) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  DenseChecker dense(db);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto random_valid = [&] {
    for (;;) {
      Eigen::VectorXd q(db.num_joints());
      for (int j = 0; j < db.num_joints(); ++j) q[j] = db.joint(j).lower + u(rng) * (db.joint(j).upper - db.joint(j).lower);
      if (planner.IsValid(q)) return q;
    }
  };
  // 30 pairs, the first 20 of them with a blocked straight line (the search runs)
  int searched = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::VectorXd start = random_valid(), goal = random_valid();
    while (trial < 20 && planner.IsMotionValid(start, goal)) goal = random_valid();
    const bool straight_free = planner.IsMotionValid(start, goal);
    const PlanResult r = planner.Plan(start, goal);
    ASSERT_TRUE(r.ok()) << "trial " << trial << ": " << r.message;
    EXPECT_EQ(r.direct, straight_free);
    searched += !r.direct;
    EXPECT_EQ(r.path.front(), start);
    EXPECT_EQ(r.path.back(), goal);
    EXPECT_EQ(dense.CheckPath(r.path), "") << "trial " << trial;
    ExpectTimingWithinLimits(r.trajectory, planner.velocity_limit(), planner.acceleration_limit());
  }
  EXPECT_GE(searched, 20);
}

TEST(TransitionPlanner, ScaledLimitsSlowTheTiming) {
  const KinematicModel db = KinematicModel::Db();
  PlannerOptions half = Seeded();
  half.velocity_scale = 0.5;
  half.acceleration_scale = 0.25;
  TransitionPlanner fast(db, Seeded()), slow(db, half);
  for (int j = 0; j < db.num_joints(); ++j) {
    EXPECT_DOUBLE_EQ(slow.velocity_limit()[j], 0.5 * db.joint(j).velocity);
    EXPECT_DOUBLE_EQ(slow.acceleration_limit()[j], 0.25 * db.joint(j).acceleration);
  }
  const PlanResult a = fast.Plan(HandBeforeBelly(db), HandBehindBack(db));
  const PlanResult b = slow.Plan(HandBeforeBelly(db), HandBehindBack(db));
  ASSERT_TRUE(a.ok() && b.ok());
  ExpectTimingWithinLimits(b.trajectory, slow.velocity_limit(), slow.acceleration_limit());
  // same seed, same path: half the speed and a quarter of the acceleration take exactly twice as long
  ASSERT_EQ(a.path, b.path);
  EXPECT_NEAR(b.trajectory.duration(), 2.0 * a.trajectory.duration(), 1e-9);
}

TEST(TransitionPlanner, GoalInCollisionIsRefusedNamingTheBodies) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  const PlanResult r = planner.Plan(Eigen::VectorXd::Zero(db.num_joints()), HandInTorso(db));
  EXPECT_EQ(r.status, PlanStatus::kGoalInvalid);
  EXPECT_NE(r.message.find("goal posture in collision"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("torso with r_lower_arm"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("mm deep"), std::string::npos) << r.message;
  ASSERT_FALSE(r.contacts.empty());
  EXPECT_LT(r.contacts.front().distance, 0.0);
  EXPECT_TRUE(r.path.empty());
  EXPECT_TRUE(r.trajectory.empty());
}

TEST(TransitionPlanner, StartInCollisionIsRefused) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  const PlanResult r = planner.Plan(HandInTorso(db), Eigen::VectorXd::Zero(db.num_joints()));
  EXPECT_EQ(r.status, PlanStatus::kStartInvalid);
  EXPECT_NE(r.message.find("start posture in collision"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
}

TEST(TransitionPlanner, GoalOutsideLimitsNamesTheJoint) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(db.num_joints());
  goal[db.JointIndex("l_elbow")] = 2.6;  // DB's elbow stops at 135 deg (2.356 rad)
  const PlanResult r = planner.Plan(Eigen::VectorXd::Zero(db.num_joints()), goal);
  EXPECT_EQ(r.status, PlanStatus::kGoalInvalid);
  EXPECT_NE(r.message.find("l_elbow = 2.6000 rad above its upper limit 2.3562 rad"), std::string::npos) << r.message;
}

TEST(TransitionPlanner, BadRequestsAreReportedNotThrown) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(db.num_joints());
  EXPECT_EQ(planner.Plan(Eigen::VectorXd::Zero(29), zero).status, PlanStatus::kBadRequest);
  Eigen::VectorXd nan = zero;
  nan[3] = std::nan("");
  const PlanResult r = planner.Plan(zero, nan);
  EXPECT_EQ(r.status, PlanStatus::kBadRequest);
  EXPECT_NE(r.message.find("goal"), std::string::npos);
}

TEST(TransitionPlanner, NoPathWithinTheBudgetIsAFailureNotAStraightLine) {
  const KinematicModel db = KinematicModel::Db();
  PlannerOptions o = Seeded();
  o.solve_time = 1e-6;  // over before the search's first iteration
  TransitionPlanner planner(db, o);
  const PlanResult r = planner.Plan(HandBeforeBelly(db), HandBehindBack(db));
  EXPECT_EQ(r.status, PlanStatus::kNoPathInTime);
  EXPECT_NE(r.message.find("no collision-free path found within 1e-06 s (RRTConnect"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
  EXPECT_TRUE(r.trajectory.empty());
  EXPECT_FALSE(r.ok());
  RecordProperty("message", r.message);
}

TEST(TransitionPlanner, SameSeedSamePath) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner a(db, Seeded()), b(db, Seeded());
  const PlanResult r1 = a.Plan(HandBeforeBelly(db), HandBehindBack(db));
  const PlanResult r2 = b.Plan(HandBeforeBelly(db), HandBehindBack(db));
  const PlanResult r3 = a.Plan(HandBeforeBelly(db), HandBehindBack(db));
  ASSERT_TRUE(r1.ok() && r2.ok() && r3.ok());
  EXPECT_EQ(r1.path, r2.path);
  EXPECT_EQ(r1.path, r3.path);
}

TEST(TransitionPlanner, EndCloserThanTheMarginPlansWithHalfItsClearance) {
  const KinematicModel db = KinematicModel::Db();
  TransitionPlanner planner(db, Seeded());
  DenseChecker dense(db);
  // zero posture: each forearm is 16 mm from the pelvis; ask for 30 mm
  PlannerOptions wide = Seeded();
  wide.margin = 0.03;
  TransitionPlanner cautious(db, wide);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(db.num_joints());
  EXPECT_FALSE(cautious.IsValid(zero));
  const std::string why = cautious.Explain(zero, 0.03);
  EXPECT_EQ(why.find("closer than the margin 30.0 mm: "), 0u) << why;
  EXPECT_NE(why.find("pelvis with l_lower_arm (16.0 mm apart)"), std::string::npos) << why;
  const PlanResult r = cautious.Plan(zero, HandBehindBack(db));
  ASSERT_TRUE(r.ok()) << r.message;
  const double clearance = planner.checker().Clearance(zero, 0.03);
  EXPECT_NEAR(r.margin, 0.5 * clearance, 1e-12);
  EXPECT_EQ(dense.CheckPath(r.path), "");
}

TEST(TransitionPlanner, StaticObstacleOfTheModelIsAvoided) {
  const KinematicModel db = KinematicModel::Db();
  // DB as MJCF (MuJoCo writes the URDF it loaded) plus a block in front of the right hip, where
  // the right hand passes when the arm swings forward
  const std::filesystem::path dir = std::filesystem::path(MIMIC_BINARY_DIR) / "test_tmp";
  std::filesystem::create_directories(dir);
  const std::string mjcf = (dir / "db_with_block.xml").string();
  {
    MjModelPtr m = LoadDbMujocoModel();
    char error[512] = "";
    ASSERT_TRUE(mj_saveLastXML(mjcf.c_str(), m.get(), error, sizeof(error))) << error;
    std::ifstream in(mjcf);
    std::stringstream text;
    text << in.rdbuf();
    std::string xml = text.str();
    const size_t at = xml.find("<worldbody>");
    ASSERT_NE(at, std::string::npos);
    xml.insert(at + 11, "\n    <geom name=\"block\" type=\"box\" pos=\"0.47 -0.195 0.07\" size=\"0.05 0.05 0.05\"/>");
    std::ofstream(mjcf) << xml;
  }
  PlannerOptions o = Seeded();
  o.model_path = mjcf;
  TransitionPlanner planner(db, o);
  EXPECT_EQ(planner.checker().obstacle_bodies(), std::vector<std::string>{"world"});

  // right arm hanging -> forward and horizontal: straight through the block
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(db.num_joints());
  const Eigen::VectorXd goal = Posture(db, {{"r_shoulder_flex", 90}});
  const Eigen::VectorXd through = Posture(db, {{"r_shoulder_flex", 45}});
  EXPECT_NE(planner.Explain(through, 0.0).find("in collision: world with r_hand"), std::string::npos) << planner.Explain(through, 0.0);
  TransitionPlanner free_space(db, Seeded());
  EXPECT_TRUE(free_space.IsMotionValid(start, goal));  // without the block the line is free
  EXPECT_FALSE(planner.IsMotionValid(start, goal));

  const PlanResult r = planner.Plan(start, goal);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_FALSE(r.direct);
  DenseChecker dense(db, mjcf);
  EXPECT_EQ(dense.CheckPath(r.path), "");
  std::filesystem::remove(mjcf);
}

TEST(TransitionPlanner, PlannersInTwoThreadsAreIndependent) {
  const KinematicModel db = KinematicModel::Db();
  std::vector<PlanResult> results(2);
  std::vector<std::thread> threads;
  for (int i = 0; i < 2; ++i)
    threads.emplace_back([&, i] {
      TransitionPlanner planner(db);  // unseeded: no shared lock
      results[i] = planner.Plan(HandBeforeBelly(db), HandBehindBack(db));
    });
  for (std::thread& t : threads) t.join();
  DenseChecker dense(db);
  for (const PlanResult& r : results) {
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(dense.CheckPath(r.path), "");
  }
}

TEST(TransitionPlanner, OptionsAreValidatedByName) {
  const KinematicModel db = KinematicModel::Db();
  auto message = [&](auto set) {
    PlannerOptions o;
    set(o);
    try {
      TransitionPlanner planner(db, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([](PlannerOptions& o) { o.margin = -0.01; }).find("PlannerOptions.margin"), std::string::npos);
  EXPECT_NE(message([](PlannerOptions& o) { o.resolution = 0; }).find("PlannerOptions.resolution"), std::string::npos);
  EXPECT_NE(message([](PlannerOptions& o) { o.solve_time = 0; }).find("PlannerOptions.solve_time"), std::string::npos);
  EXPECT_NE(message([](PlannerOptions& o) { o.velocity_scale = 1.5; }).find("PlannerOptions.velocity_scale"),
            std::string::npos);
  EXPECT_NE(message([](PlannerOptions& o) { o.acceleration_scale = 0; }).find("PlannerOptions.acceleration_scale"),
            std::string::npos);
  EXPECT_EQ(ParsePlannerAlgorithm("STRIDE"), PlannerAlgorithm::kSTRIDE);
  EXPECT_THROW(ParsePlannerAlgorithm("RRT*"), std::invalid_argument);
}

}  // namespace
}  // namespace mimic
