#pragma once
/// Twists of revolute axes and their exponential map (paper Eq. 1-2), and the rotation-vector
/// parametrisation of orientation (the paper's footnote 1). Units: metres, radians.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mimic {

/// The skew-symmetric matrix [v]x, so that Hat(v) * u == v.cross(u).
Eigen::Matrix3d Hat(const Eigen::Vector3d& v);

/// The twist xi = (v, w) of a revolute joint with unit axis n through point q (Eq. 1):
/// v = -n x q, w = n. n and q are given in one frame (mimic: the body frame B at zero configuration).
struct Twist {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< linear part, -n x q (m)
  Eigen::Vector3d w = Eigen::Vector3d::UnitZ(); ///< angular part, the unit axis n

  /// The twist of a revolute joint; `n` must be a unit vector.
  static Twist Revolute(const Eigen::Vector3d& n, const Eigen::Vector3d& q);
};

/// The exponential exp(theta xi) of a revolute twist (Eq. 2), as a rigid transform in the frame the
/// twist is expressed in. Requires |xi.w| == 1.
Eigen::Isometry3d Exp(const Twist& xi, double theta);

/// The rotation R(theta n) about unit axis n (Rodrigues).
Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& n, double theta);

/// The rotation matrix of rotation vector r (angle |r| about r/|r|); exact and smooth near 0.
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& r);

/// The rotation vector of rotation matrix R (angle in [0, pi]).
Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& R);

/// The left Jacobian J_l(r) of SO(3): d/dr (R(r) p) = -[R(r) p]x J_l(r).
Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& r);

/// The rigid transform g(r, d): rotation vector r, translation d (paper Eq. 3).
Eigen::Isometry3d PoseFromVectors(const Eigen::Vector3d& r, const Eigen::Vector3d& d);

}  // namespace mimic
