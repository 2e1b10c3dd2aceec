#include "nodes/fidelity_feed.h"

#include <stdexcept>
#include <string>

namespace mimic::nodes {
namespace msg = mimic_msgs::msg;

FidelityFeed::FidelityFeed(std::span<const int> joints, int num_joints, const LiveFidelityConfig& config,
                           int robot_every)
    : fidelity_(joints, num_joints, config),
      num_joints_(static_cast<uint32_t>(num_joints)),
      robot_every_(static_cast<uint64_t>(robot_every)) {
  if (robot_every < 1) {
    throw std::invalid_argument("FidelityFeed: robot_every must be >= 1, got " + std::to_string(robot_every));
  }
}

void FidelityFeed::AddPose(const msg::BodyPose& pose) {
  if (pose.status() == msg::POSE_FAILED || pose.num_joints() != num_joints_ || pose.stamps().capture_ns() == 0) return;
  fidelity_.AddPerformer(pose.stamps().capture_ns(), std::span<const double>(pose.joint_angles().data(), num_joints_));
}

void FidelityFeed::AddPlantState(const msg::PlantState& state) {
  // the robot's series from the first tick applying a tracking command
  if (!tracking_seen_) tracking_seen_ = state.stamps().capture_ns() != 0 && !state.transition();
  if (!tracking_seen_ || state.num_joints() != num_joints_) return;
  if (states_since_tracking_++ % robot_every_ != 0) return;
  fidelity_.AddRobot(state.tick_ns(), std::span<const double>(state.position().data(), num_joints_));
}

}  // namespace mimic::nodes
