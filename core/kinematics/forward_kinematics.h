#pragma once
/// Forward kinematics of points attached to body parts (paper Eq. 3) and their analytic Jacobians
/// with respect to the root pose (r, d), the joint angles and the axis locations (Eq. 8).
///
/// Model / workspace split (STYLE.md): the model is immutable; the workspace is sized once for a
/// model; Update() and the Jacobian functions allocate nothing.

#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// A point fixed to a body part: the paper's marker j, stored as its position in B at zero
/// configuration, p0_B = G_x * y_j (metres).
struct BodyPoint {
  int link = 0;                                  ///< link index (a body part's link, or any link)
  Eigen::Vector3d p0_B = Eigen::Vector3d::Zero();  ///< position in B at zero configuration (m)
};

/// Where the blocks of the Jacobian go: the first column of each block, or -1 to leave it out.
/// Block widths: r 3, d 3, theta num_joints (model order), axis 2 * num_joints (joint j's two free
/// location coordinates, in Joint::free_axes() order, at columns axis + 2j and axis + 2j + 1).
struct JacobianLayout {
  int r = -1;
  int d = -1;
  int theta = -1;
  int axis = -1;
};

/// Per-configuration state, sized for one model.
struct KinematicsWorkspace {
  explicit KinematicsWorkspace(const KinematicModel& model);

  Eigen::Isometry3d X_world_B = Eigen::Isometry3d::Identity();  ///< g(r, d)
  Eigen::Matrix3d J_l = Eigen::Matrix3d::Identity();            ///< left Jacobian of SO(3) at r
  std::vector<Eigen::Isometry3d> E;  ///< (num_links) product of exponentials from the torso, in B
  std::vector<Eigen::Vector3d> n;    ///< (num_joints) current axis direction in B, times crossing sign
  std::vector<Eigen::Vector3d> q;    ///< (num_joints) current point on the axis in B
  std::vector<Eigen::Matrix3d> M;    ///< (num_joints) d p_B / d q_j = R_prefix (I - R_j) for points beyond j
};

/// Evaluates all link transforms for root pose (r, d) and joint angles theta (num_joints).
void UpdateKinematics(const KinematicModel& model, const Eigen::Vector3d& r, const Eigen::Vector3d& d,
                      const Eigen::Ref<const Eigen::VectorXd>& theta, KinematicsWorkspace& ws);

/// UpdateKinematics for the links `links` only, each after its parent (ascending indices do it):
/// their E and the n, q, M of the joints that lead to them, and g(r, d) and J_l. The other links'
/// entries keep their values, so a link whose parent is not listed builds on the parent's last E
/// (the torso's, link 0, is always the identity). For evaluating one limb in many frames.
void UpdateKinematicsOfLinks(const KinematicModel& model, const Eigen::Vector3d& r, const Eigen::Vector3d& d,
                             const Eigen::Ref<const Eigen::VectorXd>& theta, std::span<const int> links,
                             KinematicsWorkspace& ws);

/// The pose of link `link` in the world after UpdateKinematics: g * E_link * X_B_link0.
Eigen::Isometry3d LinkPose(const KinematicModel& model, const KinematicsWorkspace& ws, int link);

/// The position of a body point in B after UpdateKinematics (Eq. 3 without g).
inline Eigen::Vector3d PointInBody(const KinematicsWorkspace& ws, const BodyPoint& p) {
  return ws.E[p.link] * p.p0_B;
}

/// The position of a body point in the world after UpdateKinematics (Eq. 3).
inline Eigen::Vector3d PointInWorld(const KinematicsWorkspace& ws, const BodyPoint& p) {
  return ws.X_world_B * (ws.E[p.link] * p.p0_B);
}

/// Positions (3K, point k at rows 3k..3k+2) of K body points in the world and their Jacobian
/// (3K x cols) in one pass over the chains. Only the blocks named in `layout` are written; the
/// columns of joints not on a point's chain are set to zero in those blocks. `J` must have at least
/// as many columns as the layout needs.
void PointsAndJacobian(const KinematicModel& model, const KinematicsWorkspace& ws,
                       std::span<const BodyPoint> points, Eigen::Ref<Eigen::VectorXd> p_world,
                       Eigen::Ref<Eigen::MatrixXd> J, const JacobianLayout& layout);

/// Positions of K body points in the world and their Jacobian (3K x 3n) with respect to the angles
/// and axis locations of the n joints `joints` only: joint joints[k]'s angle at column k, its two
/// free location coordinates (Joint::free_axes() order) at columns n + 2k and n + 2k + 1; the
/// columns of a joint not on a point's chain are zero. The same blocks as PointsAndJacobian's,
/// without the columns of the rest of the body.
void PointsAndJointJacobian(const KinematicModel& model, const KinematicsWorkspace& ws,
                            std::span<const BodyPoint> points, std::span<const int> joints,
                            Eigen::Ref<Eigen::VectorXd> p_world, Eigen::Ref<Eigen::MatrixXd> J);

}  // namespace mimic
