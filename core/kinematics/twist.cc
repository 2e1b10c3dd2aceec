#include "core/kinematics/twist.h"

#include <cmath>

namespace mimic {

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Twist Twist::Revolute(const Eigen::Vector3d& n, const Eigen::Vector3d& q) {
  Twist xi;
  xi.v = -n.cross(q);
  xi.w = n;
  return xi;
}

Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& n, double theta) {
  const Eigen::Matrix3d K = Hat(n);
  return Eigen::Matrix3d::Identity() + std::sin(theta) * K + (1.0 - std::cos(theta)) * K * K;
}

Eigen::Isometry3d Exp(const Twist& xi, double theta) {
  // Murray, Li, Sastry (2.36): R = exp(theta w^), p = (I - R)(w x v) + w w^T v theta.
  // For a revolute twist w^T v = 0 and this is the paper's Eq. 2.
  const Eigen::Matrix3d R = AxisRotation(xi.w, theta);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = (Eigen::Matrix3d::Identity() - R) * xi.w.cross(xi.v) + xi.w * xi.w.dot(xi.v) * theta;
  return T;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& r) {
  const double a2 = r.squaredNorm();
  const Eigen::Matrix3d K = Hat(r);
  double s, c;  // sin(a)/a, (1 - cos(a))/a^2
  if (a2 < 1e-12) {
    s = 1.0 - a2 / 6.0;
    c = 0.5 - a2 / 24.0;
  } else {
    const double a = std::sqrt(a2);
    s = std::sin(a) / a;
    c = (1.0 - std::cos(a)) / a2;
  }
  return Eigen::Matrix3d::Identity() + s * K + c * K * K;
}

Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& r) {
  const double a2 = r.squaredNorm();
  const Eigen::Matrix3d K = Hat(r);
  double b, c;  // (1 - cos a)/a^2, (a - sin a)/a^3
  if (a2 < 1e-10) {
    b = 0.5 - a2 / 24.0;
    c = 1.0 / 6.0 - a2 / 120.0;
  } else {
    const double a = std::sqrt(a2);
    b = (1.0 - std::cos(a)) / a2;
    c = (a - std::sin(a)) / (a2 * a);
  }
  return Eigen::Matrix3d::Identity() + b * K + c * K * K;
}

Eigen::Isometry3d PoseFromVectors(const Eigen::Vector3d& r, const Eigen::Vector3d& d) {
  Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
  g.linear() = RotationFromVector(r);
  g.translation() = d;
  return g;
}

}  // namespace mimic
