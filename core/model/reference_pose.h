#pragma once
/// Reference poses: the joint angles theta_ref a zero-configuration trial is recorded in
/// (DESIGN section 5). DB's zero has the arms hanging down; sessions often start in a T-pose.

#include <string>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// "zero" (all 0), "tpose" (shoulders abducted 90 deg), "apose" (shoulders abducted 45 deg), or the
/// path of a YAML file `joints: {name: degrees, ...}` (joints not named are 0). Throws
/// std::invalid_argument naming the name or file and field for anything else: an unknown pose, an
/// unreadable file, an unknown joint, a non-finite angle, an angle outside the joint's human limits.
Eigen::VectorXd ReferencePose(const KinematicModel& model, const std::string& name_or_file);

}  // namespace mimic
