// Uses an installed mimic as another project would: DB's kinematic model and limits, a shipped
// marker set, DB in MuJoCo, and a message type of the IDL, all found through the installed tree.
// Prints one line of facts; exits 1 with the error when any resource cannot be found.
#include <cstdio>
#include <exception>

#include "core/kinematics/kinematic_model.h"
#include "core/markerset/marker_set.h"
#include "core/resources/resource_path.h"
#include "idl/body_pose.h"
#include "sim/mujoco_model.h"

int main() {
  try {
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    const mimic::MarkerSet cmu = mimic::LoadMarkerSet("cmu");
    const mimic::MjModelPtr mj = mimic::LoadDbMujocoModel();
    mimic_msgs::msg::BodyPose pose;
    pose.num_joints(static_cast<uint32_t>(db.num_joints()));
    std::printf("consumer: resources %s | DB %d joints, MuJoCo nq %d | marker set cmu %zu markers | BodyPose %u joints\n",
                mimic::ResourceRoot().c_str(), db.num_joints(), mj->nq, cmu.markers.size(), pose.num_joints());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
