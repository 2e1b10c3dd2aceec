#pragma once
/// The kinematic model of DB and of a performer scaled to DB's structure (paper Sections 2-3).
///
/// Notation (DESIGN section 3): B is the paper's global body frame, attached to the torso; at zero
/// configuration its axes are x forward, y left, z up. Every quantity stored here is expressed in B
/// at zero configuration (all joint angles 0). The kinematic tree is rooted at the torso: walking
/// from the torso to the pelvis crosses the waist joints against their URDF direction (the URDF is
/// rooted at the pelvis, the mount), which reverses their order and negates their angles; a link's
/// `joint_sign` says which way its joint is crossed. Joint angles are always DB's joint angles.

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/kinematics/body_part.h"
#include "core/kinematics/twist.h"

namespace mimic {

/// One revolute joint of the model.
struct Joint {
  std::string name;
  Eigen::Vector3d n_B = Eigen::Vector3d::UnitZ();  ///< unit axis direction in B at zero config
  Eigen::Vector3d q_B = Eigen::Vector3d::Zero();   ///< a point on the axis in B at zero config (m)
  int body_axis = 2;       ///< which axis of B the joint axis is parallel to (0 x, 1 y, 2 z)
  double lower = 0.0;      ///< DB's lower position limit (rad)
  double upper = 0.0;      ///< DB's upper position limit (rad)
  double velocity = 0.0;   ///< DB's velocity limit (rad/s)
  double effort = 0.0;     ///< DB's effort limit (N m)
  double acceleration = 0.0;  ///< DB's acceleration limit (rad/s^2); 0 where unknown
  double human_lower = 0.0;   ///< the performer's lower limit (rad), IK bound of Eq. 10
  double human_upper = 0.0;   ///< the performer's upper limit (rad)
  bool mocap = true;          ///< whether motion capture drives it (paper Table 1)

  /// The twist of Eq. 1.
  Twist twist() const { return Twist::Revolute(n_B, q_B); }
  /// The two axes of B perpendicular to the joint axis: the indices of the free location
  /// coordinates of q_B (Eq. 8), in increasing order (x axis: y, z; y axis: x, z; z axis: x, y).
  std::array<int, 2> free_axes() const;
};

/// One link (rigid body) of the torso-rooted tree.
struct Link {
  std::string name;
  int parent = -1;       ///< parent link in the torso-rooted tree; -1 for the torso
  int joint = -1;        ///< joint between parent and this link; -1 for the root or a fixed joint
  double joint_sign = 1.0;  ///< +1: the tree crosses `joint` from its URDF parent to child; -1: reversed
  Eigen::Isometry3d X_B_link0 = Eigen::Isometry3d::Identity();  ///< link frame in B at zero config
  std::optional<BodyPart> part;  ///< the body part this link is, if any
};

/// A step along the path from the torso to a link: joint index and crossing sign.
struct ChainStep {
  int joint = -1;
  double sign = 1.0;
};

/// Thrown for a model that cannot be read or is not of DB's structure. The message names the file,
/// the joint or link, and the problem.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The kinematic model: joints in a fixed order (the order the URDF lists its revolute joints),
/// links in topological order (every parent before its children, torso first), the 15 body parts
/// with their frames G_x at zero configuration (Eq. 3).
class KinematicModel {
 public:
  /// Reads a URDF with urdfdom and, when `limits_yaml` is not empty, the human limits, DB's
  /// acceleration limits and mocap flags beside it (sim/db/limits.yaml). Throws ModelError naming the
  /// file and the problem: unreadable file, a joint that is neither revolute nor fixed, an axis that
  /// is not parallel to a body axis at zero configuration, a missing body-part link, a joint missing
  /// from the limits file.
  static KinematicModel FromUrdfFile(const std::string& urdf_path, const std::string& limits_yaml = "");
  /// As FromUrdfFile, from the URDF's text; `source` names it in messages.
  static KinematicModel FromUrdfString(const std::string& urdf_xml, const std::string& source,
                                       const std::string& limits_yaml = "");
  /// The DB model shipped in sim/db/ (db.urdf and limits.yaml of this source tree).
  static KinematicModel Db();

  int num_joints() const { return static_cast<int>(joints_.size()); }
  int num_links() const { return static_cast<int>(links_.size()); }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Link>& links() const { return links_; }
  const Joint& joint(int i) const { return joints_[i]; }
  const Link& link(int i) const { return links_[i]; }

  /// Index of the joint named `name`, or -1.
  int JointIndex(const std::string& name) const;
  /// Index of the link named `name`, or -1.
  int LinkIndex(const std::string& name) const;
  /// Index of the link that is body part `part`.
  int PartLink(BodyPart part) const { return part_link_[static_cast<int>(part)]; }
  /// G_x: the frame of body part `part` in B at zero configuration (Eq. 3).
  const Eigen::Isometry3d& G(BodyPart part) const { return links_[PartLink(part)].X_B_link0; }
  /// The joints from the torso to link `link`, in order, with their crossing signs.
  const std::vector<ChainStep>& PathToLink(int link) const { return paths_[link]; }
  /// The joints from the torso to body part `part` (the twists of Eq. 3 for its markers).
  const std::vector<ChainStep>& PathToPart(BodyPart part) const { return paths_[PartLink(part)]; }
  /// The joints that chain `chain` adds beyond its parent part (calibration unknowns of Sec. 4).
  std::vector<int> ChainJoints(Chain chain) const;

  /// The pose of the URDF root link (the pelvis, DB's mount) in B at zero configuration.
  Eigen::Isometry3d X_B_root0() const { return links_[root_link_].X_B_link0; }
  /// Index of the URDF root link.
  int root_link() const { return root_link_; }

  // Calibration writes a performer's values into a copy of DB's model (Sections 3-5).
  /// Sets the point on joint `j`'s axis; the component along the axis is irrelevant and is kept 0.
  void SetAxisPoint(int j, const Eigen::Vector3d& q_B);
  /// Sets G_x for body part `part` (and so its link frame at zero configuration).
  void SetPartFrame(BodyPart part, const Eigen::Isometry3d& X_B_part);
  /// Sets the zero-configuration frame of any link.
  void SetLinkFrame(int link, const Eigen::Isometry3d& X_B_link0) { links_[link].X_B_link0 = X_B_link0; }
  /// Sets the IK bounds of joint `j` (rad).
  void SetHumanLimits(int j, double lower, double upper);

 private:
  std::vector<Joint> joints_;
  std::vector<Link> links_;
  std::vector<std::vector<ChainStep>> paths_;
  std::array<int, kNumBodyParts> part_link_{};
  int root_link_ = 0;
};

}  // namespace mimic
