#pragma once
/// Analytic inverse kinematics of the joint between two body parts whose poses are known (paper
/// Section 6, first frame). At zero configuration every axis of DB is parallel to a body axis
/// (x, y or z of B), so the relative rotation of the two parts is a product of 1, 2 or 3 rotations
/// about body axes in the model's order: an Euler-angle decomposition.

#include <span>

#include <Eigen/Core>

namespace mimic {

/// One joint of the group, as seen from the proximal part: rotating it by theta rotates the distal
/// part by R_axis(sign * theta) about body axis `axis` (0 x, 1 y, 2 z), where sign is the sign of
/// Joint::n_B along that axis times the chain's crossing sign.
struct BodyAxisJoint {
  int axis = 0;
  double sign = 1.0;
  double lower = 0.0;  ///< bounds the angle is clamped to (rad)
  double upper = 0.0;
};

/// Angles theta (one per joint, proximal first) such that
///   R_proximal_distal = R_a1(s1 theta1) * R_a2(s2 theta2) * R_a3(s3 theta3)   (n = 3, exact),
/// for n = 2 the product that maps the remaining body axis (the one not in the group) as
/// R_proximal_distal does (rotation about that axis is not reachable and is dropped), and for
/// n = 1 the angle that best fits the rotation about the single axis. Of the two solutions that
/// n = 2 and n = 3 have, the one nearer the bounds is taken (each angle shifted by 2 pi where that
/// brings it nearer); angles are then clamped to their bounds. With a `reference` (one angle per
/// joint, rad; empty for none), ties go to the solution nearest it: of the two solutions, when both
/// are as near the bounds, and of the 2 pi shifts; and for n = 3 near the gimbal lock (|cos| of
/// the middle angle below `lock_cosine`: the first and third axes (nearly) aligned, where only
/// their sum or difference is determined, exactly at the lock) the first and third angles are
/// split as near the reference as that sum allows; away from the exact lock the split is then an
/// approximation of R (within about |cos beta| times the shift), to be refined. Returns false,
/// leaving `theta` untouched, when n is not 1, 2 or 3 or two joints share an axis.
bool SolveBodyAxisJoints(std::span<const BodyAxisJoint> joints, const Eigen::Matrix3d& R_proximal_distal,
                         std::span<double> theta, std::span<const double> reference = {},
                         double lock_cosine = 0.05);

}  // namespace mimic
