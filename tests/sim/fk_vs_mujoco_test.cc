// Forward kinematics of the core (twists, Eq. 1-3) against MuJoCo's mj_kinematics on the same URDF.
#include <random>

#include <gtest/gtest.h>

#include "core/kinematics/forward_kinematics.h"
#include "sim/mujoco_model.h"

namespace mimic {
namespace {

constexpr double kPosTol = 1e-9;  // m
constexpr double kRotTol = 1e-9;  // rad

TEST(FkVsMujoco, EveryLinkFrameAtThousandRandomConfigurations) {
  const KinematicModel model = KinematicModel::Db();
  MjModelPtr m = LoadDbMujocoModel();
  MjDataPtr d(mj_makeData(m.get()));
  ASSERT_EQ(m->nq, model.num_joints());
  ASSERT_EQ(m->nbody, model.num_links() + 1);  // + MuJoCo's world body

  // qpos address of each model joint, and the MuJoCo body of each link, by name
  std::vector<int> qadr(model.num_joints());
  for (int j = 0; j < model.num_joints(); ++j) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, model.joint(j).name.c_str());
    ASSERT_GE(id, 0) << model.joint(j).name;
    qadr[j] = m->jnt_qposadr[id];
  }
  std::vector<int> body(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    body[l] = mj_name2id(m.get(), mjOBJ_BODY, model.link(l).name.c_str());
    ASSERT_GE(body[l], 0) << model.link(l).name;
  }

  KinematicsWorkspace ws(model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst_pos = 0.0, worst_rot = 0.0;
  for (int trial = 0; trial < 1000; ++trial) {
    Eigen::VectorXd theta(model.num_joints());
    for (int j = 0; j < model.num_joints(); ++j) {
      const Joint& jt = model.joint(j);
      theta[j] = jt.human_lower + u(rng) * (jt.human_upper - jt.human_lower);
      d->qpos[qadr[j]] = theta[j];
    }
    mj_kinematics(m.get(), d.get());
    UpdateKinematics(model, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), theta, ws);
    // MuJoCo's world frame is the URDF root (the pelvis): compare poses relative to it
    const Eigen::Isometry3d X_B_root = LinkPose(model, ws, model.root_link());
    for (int l = 0; l < model.num_links(); ++l) {
      const Eigen::Isometry3d X_root_link = X_B_root.inverse() * LinkPose(model, ws, l);
      const Eigen::Vector3d p_mj(d->xpos[3 * body[l]], d->xpos[3 * body[l] + 1], d->xpos[3 * body[l] + 2]);
      Eigen::Matrix3d R_mj;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R_mj(r, c) = d->xmat[9 * body[l] + 3 * r + c];
      const double pos_err = (X_root_link.translation() - p_mj).norm();
      const double rot_err = Eigen::AngleAxisd(X_root_link.linear().transpose() * R_mj).angle();
      worst_pos = std::max(worst_pos, pos_err);
      worst_rot = std::max(worst_rot, rot_err);
      ASSERT_LT(pos_err, kPosTol) << model.link(l).name << " trial " << trial;
      ASSERT_LT(rot_err, kRotTol) << model.link(l).name << " trial " << trial;
    }
  }
  RecordProperty("worst_position_error_m", std::to_string(worst_pos));
  RecordProperty("worst_rotation_error_rad", std::to_string(worst_rot));
}

TEST(DbInMujoco, MassLimitsAndNoContactAtZero) {
  MjModelPtr m = LoadDbMujocoModel();
  MjDataPtr d(mj_makeData(m.get()));
  const double mass = mj_getTotalmass(m.get());
  EXPECT_GE(mass, 75.0);
  EXPECT_LE(mass, 85.0);
  EXPECT_EQ(m->nq, 30);
  EXPECT_EQ(m->nv, 30);
  // the pelvis is fixed to the world (no free joint)
  for (int j = 0; j < m->njnt; ++j) EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE);
  // every joint is limited with the URDF's range
  const KinematicModel model = KinematicModel::Db();
  for (int j = 0; j < model.num_joints(); ++j) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, model.joint(j).name.c_str());
    EXPECT_TRUE(m->jnt_limited[id]) << model.joint(j).name;
    EXPECT_NEAR(m->jnt_range[2 * id], model.joint(j).lower, 1e-9);
    EXPECT_NEAR(m->jnt_range[2 * id + 1], model.joint(j).upper, 1e-9);
  }
  // standing at zero, no collision shape touches another
  mj_forward(m.get(), d.get());
  EXPECT_EQ(d->ncon, 0);
  EXPECT_GT(m->ngeom, 20);  // collision shapes on every body part
}

TEST(DbInMujoco, MissingFileNamesIt) {
  try {
    LoadMujocoModel("/nonexistent/robot.urdf");
    FAIL();
  } catch (const MujocoLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

}  // namespace
}  // namespace mimic
