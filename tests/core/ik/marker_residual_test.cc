#include "core/ik/marker_residual.h"

#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "core/ik/ceres_frame_solver.h"
#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

using ik_test::kDeg;

constexpr double kStep = 1e-6;           // central-difference step
constexpr double kJacobianRelTol = 1e-6; // analytic vs numeric, relative to the column norm
constexpr double kExact = 1e-12;

class MarkerResidualTest : public ::testing::Test {
 protected:
  void SetUp() override {
    markers_ = ik_test::MakeMarkers(model_);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> w(0.5, 2.0);
    for (size_t i = 0; i < markers_.size(); ++i) weights_.push_back(w(rng));
  }

  // A random configuration within the human limits, as unknowns x.
  std::vector<double> RandomX(const MarkerResidual& res, std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(-1.0, 1.0), s(0.0, 1.0);
    std::vector<double> x(res.num_unknowns());
    for (int k = 0; k < 3; ++k) {
      x[k] = 1.2 * u(rng);
      x[3 + k] = u(rng);
    }
    for (int e = 0; e < res.num_estimated(); ++e) {
      x[6 + e] = res.lower()[6 + e] + s(rng) * (res.upper()[6 + e] - res.lower()[6 + e]);
    }
    return x;
  }

  const KinematicModel model_ = KinematicModel::Db();
  std::vector<BodyPoint> markers_;
  std::vector<double> weights_;
};

TEST_F(MarkerResidualTest, SizesFollowTheModelAndTheMarkerList) {
  const MarkerResidual res(model_, markers_, weights_, IkBounds::kHuman);
  EXPECT_EQ(res.num_markers(), 46);
  EXPECT_EQ(res.num_estimated(), 22);  // paper Table 1
  EXPECT_EQ(res.num_unknowns(), 28);
  EXPECT_EQ(res.num_residuals(), 3 * 46 + 22);
  for (int e = 0; e < res.num_estimated(); ++e) {
    const Joint& j = model_.joint(res.EstimatedJoint(e));
    EXPECT_TRUE(j.mocap);
    EXPECT_EQ(res.EstimatedIndex(res.EstimatedJoint(e)), e);
    EXPECT_EQ(res.lower()[6 + e], j.human_lower);
    EXPECT_EQ(res.upper()[6 + e], j.human_upper);
  }
  EXPECT_EQ(res.EstimatedIndex(model_.JointIndex("l_wrist_flex")), -1);
  const MarkerResidual db(model_, markers_, {}, IkBounds::kDb);
  const int e = db.EstimatedIndex(model_.JointIndex("l_elbow"));
  EXPECT_EQ(db.upper()[6 + e], model_.joint(model_.JointIndex("l_elbow")).upper);
}

TEST_F(MarkerResidualTest, JacobianMatchesCentralDifferences) {
  MarkerResidual res(model_, markers_, weights_, IkBounds::kHuman);
  std::mt19937 rng(9);
  const int R = res.num_residuals(), N = res.num_unknowns();
  for (int trial = 0; trial < 10; ++trial) {
    // some markers unused, measurements anywhere, priors on a few joints
    std::vector<int> used;
    for (int i = 0; i < res.num_markers(); ++i) {
      if ((i + trial) % 5 != 0) used.push_back(i);
    }
    const Eigen::Matrix3Xd y = Eigen::Matrix3Xd::Random(3, res.num_markers());
    res.SetMarkers(used, y);
    for (int e = trial % 3; e < res.num_estimated(); e += 3) res.SetPrior(e, 0.02, 0.1 * e);
    const std::vector<double> x = RandomX(res, rng);

    Eigen::VectorXd r(R);
    Eigen::MatrixXd J(R, N + 2);  // two extra columns: must come back zero
    res.Evaluate(x.data(), r.data(), J.data(), N + 2);
    EXPECT_TRUE(J.rightCols(2).isZero(0.0));
    for (int c = 0; c < N; ++c) {
      std::vector<double> xp = x, xm = x;
      xp[c] += kStep;
      xm[c] -= kStep;
      Eigen::VectorXd rp(R), rm(R);
      res.Evaluate(xp.data(), rp.data(), nullptr, N);
      res.Evaluate(xm.data(), rm.data(), nullptr, N);
      const Eigen::VectorXd numeric = (rp - rm) / (2 * kStep);
      EXPECT_LT((J.col(c) - numeric).norm(), kJacobianRelTol * std::max(1.0, numeric.norm()))
          << "unknown " << c << ", trial " << trial;
    }
  }
}

TEST_F(MarkerResidualTest, CeresGradientCheckerAcceptsTheCostFunction) {
#if defined(__SANITIZE_ADDRESS__)
  // ProbeResults holds Eigen matrices that libceres (built without the sanitizer) allocates with
  // malloc, and that this executable frees with Eigen's own aligned allocator: Eigen stops trusting
  // malloc's alignment under AddressSanitizer. The central-difference test above still runs.
  GTEST_SKIP() << "ceres::GradientChecker cannot be used across the AddressSanitizer boundary";
#endif
  MarkerResidual res(model_, markers_, weights_, IkBounds::kHuman);
  std::mt19937 rng(10);
  std::vector<int> used;
  for (int i = 0; i < res.num_markers(); i += 2) used.push_back(i);
  res.SetMarkers(used, Eigen::Matrix3Xd::Random(3, res.num_markers()));
  res.SetPrior(3, 0.01, 0.2);
  const MarkerCostFunction cost(res);
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  const ceres::GradientChecker checker(&cost, no_manifolds, ceres::NumericDiffOptions{});
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> x = RandomX(res, rng);
    const double* parameters[] = {x.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters, kJacobianRelTol, &results)) << results.error_log;
  }
}

TEST_F(MarkerResidualTest, ResidualRowsAreWeightedMarkerErrorsThenZerosThenPriors) {
  MarkerResidual res(model_, markers_, weights_, IkBounds::kHuman);
  std::mt19937 rng(11);
  const std::vector<double> x = RandomX(res, rng);
  const Eigen::Matrix3Xd y = Eigen::Matrix3Xd::Random(3, res.num_markers());
  const std::vector<int> used = {40, 3, 17};
  res.SetMarkers(used, y);
  res.SetPrior(5, 0.03, 0.25);

  Eigen::VectorXd r(res.num_residuals());
  res.Evaluate(x.data(), r.data(), nullptr, res.num_unknowns());
  Eigen::Matrix3Xd p(3, res.num_markers());
  res.AllMarkerPositions(x.data(), p);
  for (size_t k = 0; k < used.size(); ++k) {
    const int i = used[k];
    const Eigen::Vector3d expected = std::sqrt(weights_[i]) * (p.col(i) - y.col(i));
    EXPECT_LT((r.segment<3>(3 * k) - expected).norm(), kExact) << "marker " << i;
  }
  EXPECT_TRUE(r.segment(9, 3 * res.num_markers() - 9).isZero(0.0));
  for (int e = 0; e < res.num_estimated(); ++e) {
    const double expected = e == 5 ? 0.03 * (x[6 + e] - 0.25) : 0.0;
    EXPECT_NEAR(r[3 * res.num_markers() + e], expected, kExact) << e;
  }
  EXPECT_NEAR(res.Cost(x.data()), 0.5 * r.squaredNorm(), kExact);

  // unweighted distances per used marker
  std::vector<double> errors(used.size());
  res.MarkerErrors(x.data(), errors);
  for (size_t k = 0; k < used.size(); ++k) {
    EXPECT_NEAR(errors[k], (p.col(used[k]) - y.col(used[k])).norm(), kExact);
  }
}

TEST_F(MarkerResidualTest, ObservedJointsAreThoseSomeUsedMarkerMovesWith) {
  MarkerResidual res(model_, markers_, {}, IkBounds::kHuman);
  const int lower_arm = model_.PartLink(BodyPart::kLeftLowerArm);
  const int hand = model_.PartLink(BodyPart::kLeftHand);
  std::vector<int> used;
  for (int i = 0; i < res.num_markers(); ++i) {
    if (markers_[i].link != lower_arm && markers_[i].link != hand) used.push_back(i);
  }
  res.SetMarkers(used, Eigen::Matrix3Xd::Zero(3, res.num_markers()));
  for (int e = 0; e < res.num_estimated(); ++e) {
    const std::string& name = model_.joint(res.EstimatedJoint(e)).name;
    EXPECT_EQ(res.observed(e), name != "l_elbow") << name;
  }
}

TEST_F(MarkerResidualTest, HeldJointsStayZero) {
  MarkerResidual res(model_, markers_, {}, IkBounds::kHuman);
  std::vector<double> x(res.num_unknowns(), 0.3);
  IkJointVector theta;
  res.JointAngles(x.data(), theta);
  ASSERT_EQ(theta.size(), model_.num_joints());
  for (int j = 0; j < model_.num_joints(); ++j) EXPECT_EQ(theta[j], model_.joint(j).mocap ? 0.3 : 0.0) << j;
}

TEST_F(MarkerResidualTest, RejectsBadMarkerLists) {
  EXPECT_THROW(MarkerResidual(model_, {}, {}, IkBounds::kHuman), IkConfigError);
  std::vector<BodyPoint> bad = markers_;
  bad[2].link = model_.num_links();
  EXPECT_THROW(MarkerResidual(model_, bad, {}, IkBounds::kHuman), IkConfigError);
  const std::vector<double> short_weights(3, 1.0);
  EXPECT_THROW(MarkerResidual(model_, markers_, short_weights, IkBounds::kHuman), IkConfigError);
}

}  // namespace
}  // namespace mimic
