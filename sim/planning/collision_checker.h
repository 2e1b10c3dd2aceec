#pragma once
/// Collision checks of a DB posture with MuJoCo 2.2: DB's collision shapes against each other
/// (self-collision) and against static obstacles of the model.
///
/// Frames and units: MuJoCo's world frame is DB's mount frame, the pelvis frame (the URDF root is
/// fixed at the world origin; see sim/mujoco_model.h). Distances and points in metres, joint angles
/// in radians, in the joint order of the KinematicModel given at construction (DB's order, the
/// order of the URDF).
///
/// Which shape pairs are checked. Two geoms are checked against each other unless
///  * they are on the same body, or on bodies welded together (no joint between them; this covers
///    two static bodies, e.g. the pelvis and an obstacle, which never move relative to each other);
///  * their contype/conaffinity bits exclude the pair (MuJoCo's rule), or the model excludes the
///    body pair (an MJCF `<exclude>`);
///  * their bodies are adjacent: one is the nearest collidable ancestor of the other. A multi-axis
///    joint of DB is a chain of revolute joints through small intermediate links without geometry,
///    so "adjacent" skips over bodies that have no collidable geom. For sim/db/db.urdf this
///    excludes exactly 14 body pairs (excluded_body_pairs() lists them; tests/sim/planning checks):
///      pelvis-torso (waist, through waist_link1/2), torso-head (neck, through neck_link1/2),
///      torso-l_upper_arm and torso-r_upper_arm (shoulders, through *_shoulder_link1/2),
///      pelvis-l_upper_leg and pelvis-r_upper_leg (hips, through *_hip_link),
///      l/r_upper_arm-l/r_lower_arm (elbows), l/r_lower_arm-l/r_hand (wrists, through *_wrist_link),
///      l/r_upper_leg-l/r_lower_leg (knees), l/r_lower_leg-l/r_foot (ankles).
///    The shapes of such a pair meet at the joint by construction (e.g. the thigh's top sphere and
///    the pelvis overlap at full hip flexion), so contact there is the joint, not a collision; DB's
///    joint limits keep those links apart. MuJoCo's own parent filter is a subset of this rule (it
///    excludes direct parent-child bodies only); the eyes carry no geometry.
/// Everything else is checked: e.g. hand or forearm against torso, pelvis, head, legs or the other
/// arm; thigh against thigh; foot against foot.
///
/// Static obstacles: geoms of bodies that are not links of the KinematicModel (e.g. geoms of the
/// world body in an MJCF that holds DB and a table). They are checked against every moving body.
///
/// A checker owns its mjModel and mjData: use one checker per thread.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "core/kinematics/kinematic_model.h"
#include "sim/mujoco_model.h"

namespace mimic {

/// Two collision shapes closer than the margin asked for.
struct ShapeContact {
  std::string body1;  ///< MuJoCo body (URDF link) of the first shape
  std::string body2;  ///< body of the second shape
  int geom1 = -1;     ///< MuJoCo geom id of the first shape
  int geom2 = -1;     ///< geom id of the second shape
  double distance = 0.0;  ///< signed distance (m): negative is penetration depth
  Eigen::Vector3d p_pelvis_contact = Eigen::Vector3d::Zero();  ///< contact point in the mount frame (m)
};

/// Two bodies by name.
struct BodyPair {
  std::string body1;
  std::string body2;
};

/// Self-collision and obstacle checks of DB postures (see the file comment for the rule).
class CollisionChecker {
 public:
  /// Loads `model_path` (URDF or MJCF; sim/mujoco_model.h) into this checker's own model and data.
  /// `kinematics` names the joints of a posture vector, in order; each must be a hinge joint of the
  /// model. Throws MujocoLoadError when MuJoCo cannot load the file, ModelError naming a joint that
  /// the model lacks or that is not a hinge.
  CollisionChecker(const KinematicModel& kinematics, const std::string& model_path);
  /// DB's model of this source tree (sim/db/db.urdf).
  explicit CollisionChecker(const KinematicModel& kinematics);

  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  /// The number of joints of a posture vector.
  int num_joints() const { return static_cast<int>(qpos_address_.size()); }

  /// True when no checked pair of shapes is closer than `margin` (m, >= 0) at the joint angles
  /// `q` (rad, num_joints() values, not checked). Stops at the first pair found. Allocates nothing;
  /// writes this checker's mjData.
  bool IsFree(const double* q, double margin);
  /// As IsFree; when a pair is found, writes the MuJoCo body ids of its two shapes to `body1` and
  /// `body2` (else -1). Allocates nothing.
  bool IsFree(const double* q, double margin, int* body1, int* body2);
  /// As IsFree; throws std::invalid_argument when q has not num_joints() entries.
  bool IsFree(const Eigen::Ref<const Eigen::VectorXd>& q, double margin);

  /// Every checked pair of shapes closer than `margin` (m) at `q`, the closest (deepest) first;
  /// one entry per pair of geoms, its deepest contact. Throws std::invalid_argument for a q of the
  /// wrong size.
  std::vector<ShapeContact> Contacts(const Eigen::Ref<const Eigen::VectorXd>& q, double margin);

  /// The smallest signed distance (m) between checked shapes at `q`, when it is below `cap`;
  /// otherwise `cap`. Negative: the deepest penetration.
  double Clearance(const Eigen::Ref<const Eigen::VectorXd>& q, double cap);

  /// The adjacent body pairs that are never checked against each other (file comment), in
  /// MuJoCo body order.
  const std::vector<BodyPair>& excluded_body_pairs() const { return excluded_body_pairs_; }
  /// The names of the obstacle bodies (bodies with geoms that are not links of the kinematic model).
  const std::vector<std::string>& obstacle_bodies() const { return obstacle_bodies_; }
  /// The number of geom pairs checked.
  int num_checked_pairs() const { return static_cast<int>(pairs_.size()); }

  /// This checker's MuJoCo model (read only).
  const mjModel& model() const { return *model_; }

 private:
  struct GeomPair {
    int g1 = -1;  // geom of the lower geom type (the order mjCOLLISIONFUNC wants)
    int g2 = -1;
    mjfCollision collide = nullptr;
  };

  // Sets the posture and computes geom poses (mj_kinematics).
  void SetPosture(const double* q);
  // Collides one pair within `margin`; returns the number of contacts written to contacts_.
  int Collide(const GeomPair& pair, double margin);

  MjModelPtr model_;
  MjDataPtr data_;
  std::vector<int> qpos_address_;   // (num_joints x 1) qpos index of each joint
  std::vector<GeomPair> pairs_;     // the checked geom pairs
  std::vector<BodyPair> excluded_body_pairs_;
  std::vector<std::string> obstacle_bodies_;
  std::vector<mjContact> contacts_;  // (mjMAXCONPAIR x 1) scratch for one pair
};

}  // namespace mimic
