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

TEST(BodyAxisIkTest, AReferenceChoosesBetweenTheTwoSolutions) {
  // shoulder-like group, both solutions within the bounds: abduction 80 deg with flexion 20 deg, or
  // abduction 100 deg with the flexion and the rotation turned by 180 deg
  const std::vector<BodyAxisJoint> joints = {
      {1, -1.0, -M_PI, M_PI}, {0, 1.0, -30 * kDeg, 180 * kDeg}, {2, 1.0, -M_PI, M_PI}};
  const std::vector<double> first = {20 * kDeg, 80 * kDeg, 10 * kDeg};
  const Eigen::Matrix3d rotation = Product(joints, first);
  std::vector<double> theta(3, 0.0);
  ASSERT_TRUE(SolveBodyAxisJoints(joints, rotation, theta));  // no reference: the first solution
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(theta[a], first[a], kExact) << a;
  const std::vector<double> near_second = {-150 * kDeg, 95 * kDeg, -160 * kDeg};
  ASSERT_TRUE(SolveBodyAxisJoints(joints, rotation, theta, near_second));
  EXPECT_NEAR(theta[1], 100 * kDeg, kExact);
  EXPECT_TRUE(Product(joints, theta).isApprox(rotation, kExact));
  for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(theta[a] - near_second[a]), 0.5) << a;
}

TEST(BodyAxisIkTest, AtTheGimbalLockTheSplitIsNearestTheReference) {
  // abduction 90 deg: flexion (y) and rotation (z) turn about the same line; the rotation fixes
  // only a combination of the two, and every split of it is exact
  const std::vector<BodyAxisJoint> joints = {
      {1, -1.0, -60 * kDeg, 180 * kDeg}, {0, 1.0, -30 * kDeg, 180 * kDeg}, {2, 1.0, -70 * kDeg, 90 * kDeg}};
  const std::vector<double> truth = {50 * kDeg, 90 * kDeg, -20 * kDeg};
  const Eigen::Matrix3d rotation = Product(joints, truth);
  std::vector<double> theta(3, 0.0);
  for (const std::vector<double>& reference :
       {std::vector<double>{50 * kDeg, 90 * kDeg, -20 * kDeg}, std::vector<double>{0.0, 90 * kDeg, 0.0},
        std::vector<double>{80 * kDeg, 85 * kDeg, 10 * kDeg}}) {
    ASSERT_TRUE(SolveBodyAxisJoints(joints, rotation, theta, reference));
    EXPECT_TRUE(Product(joints, theta).isApprox(rotation, 1e-9));
    EXPECT_NEAR(theta[1], 90 * kDeg, 1e-6);
    // the split moves flexion and rotation alike from the reference: half the difference each
    const double d0 = theta[0] - reference[0], d2 = theta[2] - reference[2];
    EXPECT_NEAR(std::abs(d0), std::abs(d2), 1e-6) << reference[0] / kDeg;
  }
  // the reference that is itself a split of this rotation is returned as it is
  ASSERT_TRUE(SolveBodyAxisJoints(joints, rotation, theta, std::vector<double>{20 * kDeg, 90 * kDeg, 10 * kDeg}));
  EXPECT_NEAR(theta[0], 20 * kDeg, 1e-6);
  EXPECT_NEAR(theta[2], 10 * kDeg, 1e-6);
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
