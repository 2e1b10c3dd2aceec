#include "core/kinematics/twist.h"

#include <random>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kTol = 1e-12;

TEST(Twist, AxisRotationMatchesEigenAngleAxis) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double theta = u(rng);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(theta, n).toRotationMatrix();
    EXPECT_LT((AxisRotation(n, theta) - expected).norm(), kTol);
  }
}

TEST(Twist, ExpRotatesAboutTheAxisThroughQ) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d q(u(rng), u(rng), u(rng));
    const double theta = u(rng);
    const Eigen::Isometry3d T = Exp(Twist::Revolute(n, q), theta);
    // exp(theta xi) = Translation(q) * AngleAxis(theta, n) * Translation(-q)
    const Eigen::Isometry3d expected =
        Eigen::Translation3d(q) * Eigen::AngleAxisd(theta, n) * Eigen::Translation3d(-q);
    EXPECT_LT((T.matrix() - expected.matrix()).norm(), 1e-12);
    // points on the axis do not move
    const Eigen::Vector3d on_axis = q + 0.7 * n;
    EXPECT_LT((T * on_axis - on_axis).norm(), 1e-12);
  }
}

TEST(Twist, ExpMatchesPaperEquation2Literally) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  const Eigen::Vector3d q(0.1, 0.2, -0.3);
  const double theta = 0.9;
  const Eigen::Matrix3d R = AxisRotation(n, theta);
  const Eigen::Vector3d t =
      (R - Eigen::Matrix3d::Identity()) * n.cross(n.cross(q)) - theta * n * n.transpose() * n.cross(q);
  const Eigen::Isometry3d T = Exp(Twist::Revolute(n, q), theta);
  EXPECT_LT((T.translation() - t).norm(), kTol);
  EXPECT_LT((T.linear() - R).norm(), kTol);
}

TEST(Twist, RotationVectorRoundTripAndSmallAngles) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Eigen::Vector3d r(u(rng), u(rng), u(rng));
    r *= (i % 10 == 0) ? 1e-9 : 2.5;  // include tiny rotations
    if (r.norm() >= M_PI) r *= 3.0 / r.norm();
    const Eigen::Matrix3d R = RotationFromVector(r);
    const Eigen::Matrix3d expected =
        r.norm() > 0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
    EXPECT_LT((R - expected).norm(), kTol);
    EXPECT_LT((VectorFromRotation(R) - r).norm(), 1e-9);
  }
}

TEST(Twist, LeftJacobianMatchesCentralDifferences) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d r = 2.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d analytic = -Hat(RotationFromVector(r) * p) * LeftJacobianSO3(r);
    Eigen::Matrix3d numeric;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dr = Eigen::Vector3d::Zero();
      dr[k] = h;
      numeric.col(k) = (RotationFromVector(r + dr) * p - RotationFromVector(r - dr) * p) / (2 * h);
    }
    EXPECT_LT((analytic - numeric).norm(), 1e-8 * (1.0 + analytic.norm()));
  }
}

}  // namespace
}  // namespace mimic
