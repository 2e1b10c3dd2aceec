// CollisionChecker: the exclusion list, agreement with MuJoCo's own collision pipeline, margins.
#include "sim/planning/collision_checker.h"

#include <random>
#include <set>

#include <gtest/gtest.h>

#include "tests/sim/planning/dense_check.h"

namespace mimic {
namespace {

using testing::DbExcludedBodyPairs;
using testing::DenseChecker;
using testing::Posture;

// Clearance at the zero posture, worked out from db.urdf: the forearm cylinder (radius 34 mm, axis
// at y = 195 mm) passes the pelvis sphere (radius 95 mm, centre y = 50 mm, z = 70 mm) at
// 145 - 95 - 34 = 16 mm, the nearest pair of shapes there.
constexpr double kZeroClearance = 0.016;  // m
constexpr double kDistanceTol = 5e-4;     // m, MuJoCo's convex narrow phase

TEST(CollisionChecker, ExcludesExactlyTheAdjacentBodiesThroughMasslessLinks) {
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  std::set<std::pair<std::string, std::string>> got, want;
  for (const BodyPair& p : checker.excluded_body_pairs()) got.insert({p.body1, p.body2});
  for (const auto& [a, b] : DbExcludedBodyPairs()) want.insert({a, b});
  EXPECT_EQ(got, want);
  EXPECT_TRUE(checker.obstacle_bodies().empty());
  EXPECT_GT(checker.num_checked_pairs(), 400);
}

TEST(CollisionChecker, MujocoParentFilterIsPartOfTheExclusions) {
  // MuJoCo never collides a body with its parent: each such pair with shapes on both must be in
  // the list, so the list only adds pairs.
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  const mjModel& m = checker.model();
  std::set<std::pair<std::string, std::string>> excluded;
  for (const BodyPair& p : checker.excluded_body_pairs()) excluded.insert({p.body1, p.body2});
  for (int b = 1; b < m.nbody; ++b) {
    const int parent = m.body_parentid[b];
    if (parent <= 0 || m.body_geomnum[b] == 0 || m.body_geomnum[parent] == 0) continue;
    EXPECT_TRUE(excluded.count({mj_id2name(&m, mjOBJ_BODY, parent), mj_id2name(&m, mjOBJ_BODY, b)}))
        << mj_id2name(&m, mjOBJ_BODY, b);
  }
}

TEST(CollisionChecker, AgreesWithMujocoCollisionPipelineOnRandomPostures) {
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  DenseChecker reference(db);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int in_collision = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Eigen::VectorXd q(db.num_joints());
    for (int j = 0; j < db.num_joints(); ++j) q[j] = db.joint(j).lower + u(rng) * (db.joint(j).upper - db.joint(j).lower);
    std::set<std::string> ours;
    for (const ShapeContact& c : checker.Contacts(q, 0.0)) {
      EXPECT_LT(c.distance, 0.0);
      ours.insert(c.body1 + "-" + c.body2);
    }
    const std::set<std::string> mujoco = reference.Collisions(q);
    ASSERT_EQ(ours, mujoco) << "trial " << trial;
    EXPECT_EQ(checker.IsFree(q, 0.0), mujoco.empty());
    in_collision += !mujoco.empty();
  }
  // the sample exercises both outcomes
  EXPECT_GT(in_collision, 30);
  EXPECT_LT(in_collision, 2970);
}

TEST(CollisionChecker, MarginIsTheClearanceInMetres) {
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(db.num_joints());
  EXPECT_NEAR(checker.Clearance(zero, 0.05), kZeroClearance, kDistanceTol);
  EXPECT_TRUE(checker.IsFree(zero, 0.0));
  EXPECT_TRUE(checker.IsFree(zero, kZeroClearance - 2 * kDistanceTol));
  EXPECT_FALSE(checker.IsFree(zero, kZeroClearance + 2 * kDistanceTol));
  // the nearest pairs at zero: each forearm and the pelvis
  const std::vector<ShapeContact> near = checker.Contacts(zero, kZeroClearance + 2 * kDistanceTol);
  ASSERT_FALSE(near.empty());
  std::set<std::string> bodies;
  for (const ShapeContact& c : near) bodies.insert(c.body1 + "-" + c.body2);
  EXPECT_EQ(bodies, (std::set<std::string>{"pelvis-l_lower_arm", "pelvis-r_lower_arm"}));
  // the clearance cap when nothing is that close
  EXPECT_DOUBLE_EQ(checker.Clearance(zero, 0.005), 0.005);
}

TEST(CollisionChecker, NamesTheBodiesOfAHandInTheTorso) {
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  // right arm hanging, turned in, elbow folded: the forearm and hand cut into the belly
  const Eigen::VectorXd q = Posture(db, {{"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 134}});
  const std::vector<ShapeContact> contacts = checker.Contacts(q, 0.0);
  ASSERT_FALSE(contacts.empty());
  bool torso = false;
  for (const ShapeContact& c : contacts) {
    EXPECT_LT(c.distance, 0.0);
    if (c.body1 == "torso" && (c.body2 == "r_lower_arm" || c.body2 == "r_hand")) torso = true;
  }
  EXPECT_TRUE(torso) << contacts.front().body1 << "-" << contacts.front().body2;
  for (size_t i = 1; i < contacts.size(); ++i) EXPECT_LE(contacts[i - 1].distance, contacts[i].distance);
  EXPECT_FALSE(checker.IsFree(q, 0.0));
}

TEST(CollisionChecker, WrongSizeThrows) {
  const KinematicModel db = KinematicModel::Db();
  CollisionChecker checker(db);
  EXPECT_THROW(checker.IsFree(Eigen::VectorXd::Zero(29), 0.0), std::invalid_argument);
  EXPECT_THROW(checker.Contacts(Eigen::VectorXd::Zero(31), 0.0), std::invalid_argument);
}

TEST(CollisionChecker, MissingModelNamesTheFile) {
  const KinematicModel db = KinematicModel::Db();
  try {
    CollisionChecker checker(db, "/nonexistent/db.xml");
    FAIL();
  } catch (const MujocoLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/db.xml"), std::string::npos);
  }
}

}  // namespace
}  // namespace mimic
