#include "core/kinematics/forward_kinematics.h"

#include <algorithm>

namespace mimic {

KinematicsWorkspace::KinematicsWorkspace(const KinematicModel& model)
    : E(model.num_links(), Eigen::Isometry3d::Identity()),
      n(model.num_joints(), Eigen::Vector3d::Zero()),
      q(model.num_joints(), Eigen::Vector3d::Zero()),
      M(model.num_joints(), Eigen::Matrix3d::Zero()) {}

namespace {

// E of link i from its parent's, and the n, q, M of the joint leading to it.
inline void UpdateLink(const KinematicModel& model, const Eigen::Ref<const Eigen::VectorXd>& theta, int i,
                       KinematicsWorkspace& ws) {
  const Link& link = model.link(i);
  const Eigen::Isometry3d& E_parent = ws.E[link.parent];
  if (link.joint < 0) {
    ws.E[i] = E_parent;
    return;
  }
  const Joint& j = model.joint(link.joint);
  const double angle = link.joint_sign * theta[link.joint];
  const Eigen::Matrix3d R = AxisRotation(j.n_B, angle);
  const Eigen::Matrix3d I_minus_R = Eigen::Matrix3d::Identity() - R;
  // exp(angle xi) = [R, (I - R) q]; current axis and point, and the axis-location derivative
  ws.n[link.joint] = link.joint_sign * (E_parent.linear() * j.n_B);
  ws.q[link.joint] = E_parent * j.q_B;
  ws.M[link.joint] = E_parent.linear() * I_minus_R;
  ws.E[i].linear() = E_parent.linear() * R;
  ws.E[i].translation() = E_parent.linear() * (I_minus_R * j.q_B) + E_parent.translation();
}

// g(r, d) and the left Jacobian for d/dr
inline void UpdateRoot(const Eigen::Vector3d& r, const Eigen::Vector3d& d, KinematicsWorkspace& ws) {
  ws.X_world_B.linear() = RotationFromVector(r);
  ws.X_world_B.translation() = d;
  ws.J_l = LeftJacobianSO3(r);
}

}  // namespace

void UpdateKinematics(const KinematicModel& model, const Eigen::Vector3d& r, const Eigen::Vector3d& d,
                      const Eigen::Ref<const Eigen::VectorXd>& theta, KinematicsWorkspace& ws) {
  UpdateRoot(r, d, ws);
  // products of exponentials down the torso-rooted tree (links are in topological order)
  ws.E[0].setIdentity();
  const int num_links = model.num_links();
  for (int i = 1; i < num_links; ++i) UpdateLink(model, theta, i, ws);
}

void UpdateKinematicsOfLinks(const KinematicModel& model, const Eigen::Vector3d& r, const Eigen::Vector3d& d,
                             const Eigen::Ref<const Eigen::VectorXd>& theta, std::span<const int> links,
                             KinematicsWorkspace& ws) {
  UpdateRoot(r, d, ws);
  ws.E[0].setIdentity();
  for (int i : links) {
    if (i > 0) UpdateLink(model, theta, i, ws);
  }
}

Eigen::Isometry3d LinkPose(const KinematicModel& model, const KinematicsWorkspace& ws, int link) {
  return ws.X_world_B * ws.E[link] * model.link(link).X_B_link0;
}

void PointsAndJacobian(const KinematicModel& model, const KinematicsWorkspace& ws,
                       std::span<const BodyPoint> points, Eigen::Ref<Eigen::VectorXd> p_world,
                       Eigen::Ref<Eigen::MatrixXd> J, const JacobianLayout& layout) {
  const int nj = model.num_joints();
  const Eigen::Matrix3d& R_WB = ws.X_world_B.linear();
  for (size_t k = 0; k < points.size(); ++k) {
    const int row = 3 * static_cast<int>(k);
    const Eigen::Vector3d p_B = ws.E[points[k].link] * points[k].p0_B;
    const Eigen::Vector3d Rp = R_WB * p_B;
    p_world.segment<3>(row) = Rp + ws.X_world_B.translation();

    // root pose blocks
    if (layout.r >= 0) J.block<3, 3>(row, layout.r) = -Hat(Rp) * ws.J_l;
    if (layout.d >= 0) J.block<3, 3>(row, layout.d).setIdentity();
    if (layout.theta >= 0) J.block(row, layout.theta, 3, nj).setZero();
    if (layout.axis >= 0) J.block(row, layout.axis, 3, 2 * nj).setZero();

    // joints on the chain from the torso to the point's link
    for (const ChainStep& s : model.PathToLink(points[k].link)) {
      if (layout.theta >= 0) {
        J.block<3, 1>(row, layout.theta + s.joint) = R_WB * ws.n[s.joint].cross(p_B - ws.q[s.joint]);
      }
      if (layout.axis >= 0) {
        const std::array<int, 2> free = model.joint(s.joint).free_axes();
        const Eigen::Matrix3d RM = R_WB * ws.M[s.joint];
        J.block<3, 1>(row, layout.axis + 2 * s.joint) = RM.col(free[0]);
        J.block<3, 1>(row, layout.axis + 2 * s.joint + 1) = RM.col(free[1]);
      }
    }
  }
}

void PointsAndJointJacobian(const KinematicModel& model, const KinematicsWorkspace& ws,
                            std::span<const BodyPoint> points, std::span<const int> joints,
                            Eigen::Ref<Eigen::VectorXd> p_world, Eigen::Ref<Eigen::MatrixXd> J) {
  const int n = static_cast<int>(joints.size());
  const Eigen::Matrix3d& R_WB = ws.X_world_B.linear();
  for (size_t k = 0; k < points.size(); ++k) {
    const int row = 3 * static_cast<int>(k);
    const Eigen::Vector3d p_B = ws.E[points[k].link] * points[k].p0_B;
    p_world.segment<3>(row) = R_WB * p_B + ws.X_world_B.translation();
    J.block(row, 0, 3, 3 * n).setZero();
    for (const ChainStep& s : model.PathToLink(points[k].link)) {
      const auto it = std::find(joints.begin(), joints.end(), s.joint);
      if (it == joints.end()) continue;
      const int c = static_cast<int>(it - joints.begin());
      J.block<3, 1>(row, c) = R_WB * ws.n[s.joint].cross(p_B - ws.q[s.joint]);
      const std::array<int, 2> free = model.joint(s.joint).free_axes();
      const Eigen::Matrix3d RM = R_WB * ws.M[s.joint];
      J.block<3, 1>(row, n + 2 * c) = RM.col(free[0]);
      J.block<3, 1>(row, n + 2 * c + 1) = RM.col(free[1]);
    }
  }
}

}  // namespace mimic
