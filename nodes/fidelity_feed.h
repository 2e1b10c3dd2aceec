#pragma once
/// Fidelity of the robot against the performer from the pipeline's topics (DESIGN section 10, issue
/// 12), live: mimic/body_pose is the performer's series, mimic/plant_state the robot's, put through a
/// LiveFidelity (core/fidelity/live_fidelity.h) with the selection of mimic-fidelity
/// (tools/record_fidelity.h):
///   - performer: every pose that is not POSE_FAILED, has `num_joints` angles and a capture stamp
///     (its sample instant); LiveFidelity itself skips a non-finite or out-of-order one (counted);
///   - robot: the plant states (tick_ns, measured positions) from the first tick that applies a
///     tracking command on (the lead-in before it, a planned move to the first pose, is not the
///     performer's motion), one in `robot_every` (the cost: LiveFidelity, lags x joints per sample).
/// Used by mimic-dashboard and by mimic-plant's status line, so that the two show the same figure.
/// Nothing allocates after construction. Not thread-safe: one caller at a time.

#include <cstdint>
#include <span>
#include <vector>

#include "core/fidelity/live_fidelity.h"
#include "idl/body_pose.h"
#include "idl/plant_state.h"

namespace mimic::nodes {

class FidelityFeed {
 public:
  /// Plant states compared by default: one in this many (at 420 Hz, as often as the performer's
  /// frames come; tests/bench/fidelity_benchmark).
  static constexpr int kDefaultRobotEvery = 4;

  /// `joints`: model indices of the joints compared (DB's mocap joints); `num_joints`: angles per
  /// message (DB's 30). Throws FidelityError for a bad config or joint list, std::invalid_argument
  /// for `robot_every` < 1.
  FidelityFeed(std::span<const int> joints, int num_joints, const LiveFidelityConfig& config = {},
               int robot_every = kDefaultRobotEvery);

  /// A body pose (the performer).
  void AddPose(const mimic_msgs::msg::BodyPose& pose);
  /// A plant state (the robot).
  void AddPlantState(const mimic_msgs::msg::PlantState& state);
  /// The window's figures.
  LiveFidelityView View() const { return fidelity_.View(); }
  /// Whether a tick applying a tracking command has been seen (the robot's series has begun).
  bool tracking_seen() const { return tracking_seen_; }

 private:
  LiveFidelity fidelity_;
  uint32_t num_joints_;
  uint64_t robot_every_;
  bool tracking_seen_ = false;
  uint64_t states_since_tracking_ = 0;
};

}  // namespace mimic::nodes
