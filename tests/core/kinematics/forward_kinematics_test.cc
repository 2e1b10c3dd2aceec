#include "core/kinematics/forward_kinematics.h"

#include <algorithm>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kStep = 1e-6;        // central-difference step
constexpr double kRelTol = 1e-6;      // relative agreement of analytic and numeric Jacobians

struct Config {
  Eigen::Vector3d r, d;
  Eigen::VectorXd theta;
};

Config RandomConfig(const KinematicModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Config c;
  c.r = 1.5 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  c.d = Eigen::Vector3d(u(rng), u(rng), 1.0 + u(rng));
  c.theta.resize(m.num_joints());
  for (int j = 0; j < m.num_joints(); ++j) {
    const Joint& jt = m.joint(j);
    c.theta[j] = jt.human_lower + (0.5 + 0.5 * u(rng)) * (jt.human_upper - jt.human_lower);
  }
  return c;
}

// Two to four points on every link, offset from the link frame.
std::vector<BodyPoint> PointsOnEveryLink(const KinematicModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<BodyPoint> pts;
  for (int l = 0; l < m.num_links(); ++l) {
    for (int k = 0; k < 2 + l % 3; ++k) {
      pts.push_back({l, m.link(l).X_B_link0 * Eigen::Vector3d(u(rng), u(rng), u(rng))});
    }
  }
  return pts;
}

Eigen::VectorXd Positions(const KinematicModel& m, const Config& c, std::span<const BodyPoint> pts) {
  KinematicsWorkspace ws(m);
  UpdateKinematics(m, c.r, c.d, c.theta, ws);
  Eigen::VectorXd p(3 * pts.size());
  for (size_t k = 0; k < pts.size(); ++k) p.segment<3>(3 * k) = PointInWorld(ws, pts[k]);
  return p;
}

// The relative error of a numeric against an analytic block.
double RelError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).norm() / std::max(1.0, analytic.norm());
}

class JacobianTest : public ::testing::Test {
 protected:
  const KinematicModel model_ = KinematicModel::Db();
};

TEST_F(JacobianTest, RootPoseAndJointBlocksMatchCentralDifferences) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Config c = RandomConfig(model_, rng);
    const std::vector<BodyPoint> pts = PointsOnEveryLink(model_, rng);
    const int nj = model_.num_joints();
    KinematicsWorkspace ws(model_);
    UpdateKinematics(model_, c.r, c.d, c.theta, ws);
    Eigen::VectorXd p(3 * pts.size());
    Eigen::MatrixXd J(3 * pts.size(), 6 + nj);
    PointsAndJacobian(model_, ws, pts, p, J, {.r = 0, .d = 3, .theta = 6});
    EXPECT_LT((p - Positions(model_, c, pts)).norm(), 1e-12);

    Eigen::MatrixXd N(3 * pts.size(), 6 + nj);
    for (int k = 0; k < 3; ++k) {
      Config a = c, b = c;
      a.r[k] += kStep;
      b.r[k] -= kStep;
      N.col(k) = (Positions(model_, a, pts) - Positions(model_, b, pts)) / (2 * kStep);
      a = c;
      b = c;
      a.d[k] += kStep;
      b.d[k] -= kStep;
      N.col(3 + k) = (Positions(model_, a, pts) - Positions(model_, b, pts)) / (2 * kStep);
    }
    for (int j = 0; j < nj; ++j) {
      Config a = c, b = c;
      a.theta[j] += kStep;
      b.theta[j] -= kStep;
      N.col(6 + j) = (Positions(model_, a, pts) - Positions(model_, b, pts)) / (2 * kStep);
    }
    EXPECT_LT(RelError(J.leftCols(3), N.leftCols(3)), kRelTol) << "r block, trial " << trial;
    EXPECT_LT(RelError(J.middleCols(3, 3), N.middleCols(3, 3)), kRelTol) << "d block";
    for (int j = 0; j < nj; ++j) {
      EXPECT_LT(RelError(J.col(6 + j), N.col(6 + j)), kRelTol) << model_.joint(j).name;
    }
  }
}

TEST_F(JacobianTest, AxisLocationBlockMatchesCentralDifferences) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const Config c = RandomConfig(model_, rng);
    const std::vector<BodyPoint> pts = PointsOnEveryLink(model_, rng);
    const int nj = model_.num_joints();
    KinematicsWorkspace ws(model_);
    UpdateKinematics(model_, c.r, c.d, c.theta, ws);
    Eigen::VectorXd p(3 * pts.size());
    Eigen::MatrixXd J(3 * pts.size(), 2 * nj);
    PointsAndJacobian(model_, ws, pts, p, J, {.axis = 0});
    for (int j = 0; j < nj; ++j) {
      for (int f = 0; f < 2; ++f) {
        const int axis = model_.joint(j).free_axes()[f];
        KinematicModel a = model_, b = model_;
        Eigen::Vector3d qa = model_.joint(j).q_B, qb = qa;
        qa[axis] += kStep;
        qb[axis] -= kStep;
        a.SetAxisPoint(j, qa);
        b.SetAxisPoint(j, qb);
        const Eigen::VectorXd numeric = (Positions(a, c, pts) - Positions(b, c, pts)) / (2 * kStep);
        EXPECT_LT(RelError(J.col(2 * j + f), numeric), kRelTol)
            << model_.joint(j).name << " coordinate " << axis << ", trial " << trial;
      }
    }
  }
}

// One limb's links and joints only (as the calibration's chain fits evaluate them): the same
// positions as the whole body's, and the joints' columns match central differences.
TEST_F(JacobianTest, OneLimbsLinksAndJointsMatchTheWholeBody) {
  std::mt19937 rng(9);
  for (const char* part : {"l_lower_arm", "r_foot"}) {
    const int tip = model_.LinkIndex(part);
    ASSERT_GE(tip, 0) << part;
    std::vector<int> links, joints;
    for (int l = tip; l >= 0; l = model_.link(l).parent) links.insert(links.begin(), l);
    for (const ChainStep& s : model_.PathToLink(tip)) joints.push_back(s.joint);
    std::reverse(joints.begin(), joints.end());  // any order: the columns follow `joints`
    for (int trial = 0; trial < 10; ++trial) {
      const Config c = RandomConfig(model_, rng);
      std::vector<BodyPoint> pts;
      std::uniform_real_distribution<double> u(-0.1, 0.1);
      for (int l : links) pts.push_back({l, model_.link(l).X_B_link0 * Eigen::Vector3d(u(rng), u(rng), u(rng))});
      KinematicsWorkspace ws(model_);
      UpdateKinematicsOfLinks(model_, c.r, c.d, c.theta, links, ws);
      const int n = static_cast<int>(joints.size());
      Eigen::VectorXd p(3 * pts.size());
      Eigen::MatrixXd J(3 * pts.size(), 3 * n);
      PointsAndJointJacobian(model_, ws, pts, joints, p, J);
      EXPECT_LT((p - Positions(model_, c, pts)).norm(), 1e-12) << part;
      for (int k = 0; k < n; ++k) {
        const int j = joints[k];
        Config a = c, b = c;
        a.theta[j] += kStep;
        b.theta[j] -= kStep;
        EXPECT_LT(RelError(J.col(k), (Positions(model_, a, pts) - Positions(model_, b, pts)) / (2 * kStep)), kRelTol)
            << model_.joint(j).name;
        for (int f = 0; f < 2; ++f) {
          const int axis = model_.joint(j).free_axes()[f];
          KinematicModel ma = model_, mb = model_;
          Eigen::Vector3d qa = model_.joint(j).q_B, qb = qa;
          qa[axis] += kStep;
          qb[axis] -= kStep;
          ma.SetAxisPoint(j, qa);
          mb.SetAxisPoint(j, qb);
          EXPECT_LT(RelError(J.col(n + 2 * k + f), (Positions(ma, c, pts) - Positions(mb, c, pts)) / (2 * kStep)), kRelTol)
              << model_.joint(j).name << " coordinate " << axis;
        }
      }
      // a joint off the points' chains has zero columns
      const int other = model_.JointIndex(std::string(part).rfind("l_", 0) == 0 ? "r_elbow" : "l_knee");
      std::vector<int> with_other = joints;
      with_other.push_back(other);
      Eigen::MatrixXd J2(3 * pts.size(), 3 * (n + 1));
      PointsAndJointJacobian(model_, ws, pts, with_other, p, J2);
      EXPECT_EQ(J2.col(n).norm(), 0.0);
      EXPECT_EQ(J2.middleCols(n + 1 + 2 * n, 2).norm(), 0.0);
    }
  }
}

TEST_F(JacobianTest, MovingAnAxisAlongItselfChangesNothing) {
  // Eq. 8: the coordinate along the axis drops out
  for (int j = 0; j < model_.num_joints(); ++j) {
    const Joint& jt = model_.joint(j);
    const Eigen::Isometry3d X = Exp(Twist::Revolute(jt.n_B, jt.q_B + 0.3 * jt.n_B), 0.4);
    const Eigen::Isometry3d Y = Exp(jt.twist(), 0.4);
    EXPECT_LT((X.matrix() - Y.matrix()).norm(), 1e-12) << jt.name;
  }
}

TEST_F(JacobianTest, ZeroConfigurationReproducesTheZeroFrames) {
  KinematicsWorkspace ws(model_);
  UpdateKinematics(model_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                   Eigen::VectorXd::Zero(model_.num_joints()), ws);
  for (int l = 0; l < model_.num_links(); ++l) {
    EXPECT_TRUE(LinkPose(model_, ws, l).isApprox(model_.link(l).X_B_link0, 1e-12)) << model_.link(l).name;
  }
}

TEST_F(JacobianTest, WaistAnglesMoveTheTorsoAsTheUrdfSays) {
  // pelvis fixed: pitching the waist forward tips the torso (and so the head) forward
  KinematicsWorkspace ws(model_);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(model_.num_joints());
  theta[model_.JointIndex("waist_pitch")] = 0.3;
  UpdateKinematics(model_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), theta, ws);
  const int pelvis = model_.PartLink(BodyPart::kPelvis);
  const int head = model_.PartLink(BodyPart::kHead);
  const Eigen::Isometry3d X_pelvis_head = LinkPose(model_, ws, pelvis).inverse() * LinkPose(model_, ws, head);
  const Eigen::Isometry3d X_pelvis_head0 = model_.link(pelvis).X_B_link0.inverse() * model_.link(head).X_B_link0;
  EXPECT_GT(X_pelvis_head.translation().x(), X_pelvis_head0.translation().x() + 0.1);
}

}  // namespace
}  // namespace mimic
