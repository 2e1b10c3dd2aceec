#include "core/ik/body_axis_ik.h"

#include <array>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/kinematics/twist.h"

namespace mimic {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kExact = 1e-9;  // rad, round trip of an exact rotation

Eigen::Matrix3d R(int axis, double angle) { return AxisRotation(Eigen::Vector3d::Unit(axis), angle); }

Eigen::Matrix3d Product(const std::vector<BodyAxisJoint>& joints, const std::vector<double>& theta) {
  Eigen::Matrix3d out = Eigen::Matrix3d::Identity();
  for (size_t a = 0; a < joints.size(); ++a) out = out * R(joints[a].axis, joints[a].sign * theta[a]);
  return out;
}

// Every ordered choice of 1-3 distinct axes, with both signs on each.
std::vector<std::vector<BodyAxisJoint>> AllGroups(double lower, double upper) {
  std::vector<std::vector<BodyAxisJoint>> out;
  for (int n = 1; n <= 3; ++n) {
    std::array<int, 3> axes{0, 1, 2};
    do {
      for (int signs = 0; signs < (1 << n); ++signs) {
        std::vector<BodyAxisJoint> g;
        for (int a = 0; a < n; ++a) g.push_back({axes[a], (signs >> a) & 1 ? -1.0 : 1.0, lower, upper});
        out.push_back(g);
      }
    } while (std::next_permutation(axes.begin(), axes.end()));
  }
  return out;
}

TEST(BodyAxisIkTest, RecoversTheAnglesOfEveryAxisOrderAndSign) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> outer(-170 * kDeg, 170 * kDeg), middle(-85 * kDeg, 85 * kDeg);
  for (const auto& joints : AllGroups(-M_PI, M_PI)) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> truth(joints.size());
      for (size_t a = 0; a < joints.size(); ++a) truth[a] = (a == 1 ? middle(rng) : outer(rng));
      std::vector<double> theta(joints.size(), 0.0);
      ASSERT_TRUE(SolveBodyAxisJoints(joints, Product(joints, truth), theta));
      for (size_t a = 0; a < joints.size(); ++a) {
        EXPECT_NEAR(theta[a], truth[a], kExact) << "group of " << joints.size() << ", joint " << a;
      }
    }
  }
}

TEST(BodyAxisIkTest, TakesTheSecondSolutionWhenTheBoundsCallForIt) {
  // shoulder-like: flex (y), abduction (x) beyond 90 deg, rotation (z); the first Tait-Bryan
  // solution has |abd| <= 90 deg and lies outside these bounds
  const std::vector<BodyAxisJoint> joints = {
      {1, -1.0, -60 * kDeg, 180 * kDeg}, {0, 1.0, -30 * kDeg, 180 * kDeg}, {2, 1.0, -70 * kDeg, 90 * kDeg}};
  const std::vector<double> truth = {40 * kDeg, 120 * kDeg, 30 * kDeg};
  std::vector<double> theta(3, 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, Product(joints, truth), theta));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(theta[a], truth[a], kExact) << a;
}

TEST(BodyAxisIkTest, TwoAxesIgnoreTheRotationAboutTheThird) {
  // hip-like flex (y), abduction (x): a twist about z (which the joint cannot make) is dropped
  const std::vector<BodyAxisJoint> joints = {{1, -1.0, -M_PI, M_PI}, {0, 1.0, -M_PI, M_PI}};
  const std::vector<double> truth = {50 * kDeg, -20 * kDeg};
  const Eigen::Matrix3d twisted = Product(joints, truth) * R(2, 25 * kDeg);
  std::vector<double> theta(2, 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, twisted, theta));
  EXPECT_NEAR(theta[0], truth[0], kExact);
  EXPECT_NEAR(theta[1], truth[1], kExact);
}

TEST(BodyAxisIkTest, OneAxisFitsTheRotationAboutIt) {
  // knee-like (y): a small rotation about another axis leaves the angle about y
  const std::vector<BodyAxisJoint> joints = {{1, 1.0, 0.0, 120 * kDeg}};
  std::vector<double> theta(1, 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, R(1, 70 * kDeg), theta));
  EXPECT_NEAR(theta[0], 70 * kDeg, kExact);
  constexpr double kPerturbedTolerance = 0.5 * kDeg;
  ASSERT_TRUE(SolveBodyAxisJoints(joints, R(0, 2 * kDeg) * R(1, 70 * kDeg), theta));
  EXPECT_NEAR(theta[0], 70 * kDeg, kPerturbedTolerance);
}

TEST(BodyAxisIkTest, ClampsToTheBounds) {
  const std::vector<BodyAxisJoint> joints = {{1, 1.0, 0.0, 120 * kDeg}};
  std::vector<double> theta(1, 1.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, R(1, -10 * kDeg), theta));  // hyperextended knee
  EXPECT_EQ(theta[0], 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, R(1, 150 * kDeg), theta));
  EXPECT_EQ(theta[0], 120 * kDeg);
}

TEST(BodyAxisIkTest, AnglesNearPiAreShiftedIntoBoundsBeyondPi) {
  // a joint whose range passes 180 deg: 190 deg is the rotation by -170 deg, reported as 190
  const std::vector<BodyAxisJoint> joints = {{2, 1.0, 0.0, 200 * kDeg}};
  std::vector<double> theta(1, 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, R(2, 190 * kDeg), theta));
  EXPECT_NEAR(theta[0], 190 * kDeg, kExact);
}

TEST(BodyAxisIkTest, RejectsGroupsItCannotSolve) {
  std::vector<double> theta(4, 7.0);
  const std::vector<BodyAxisJoint> repeated = {{1, 1.0, -1.0, 1.0}, {1, 1.0, -1.0, 1.0}};
  EXPECT_FALSE(SolveBodyAxisJoints(repeated, Eigen::Matrix3d::Identity(), theta));
  const std::vector<BodyAxisJoint> four = {{0, 1.0, -1, 1}, {1, 1.0, -1, 1}, {2, 1.0, -1, 1}, {0, 1.0, -1, 1}};
  EXPECT_FALSE(SolveBodyAxisJoints(four, Eigen::Matrix3d::Identity(), theta));
  EXPECT_FALSE(SolveBodyAxisJoints({}, Eigen::Matrix3d::Identity(), theta));
  for (double t : theta) EXPECT_EQ(t, 7.0);  // untouched
}

}  // namespace
}  // namespace mimic
