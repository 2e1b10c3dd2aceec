#include "core/ik/flip_detector.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/ik/ik_options.h"

namespace mimic {

FlipDetector::FlipDetector(const KinematicModel& model, std::span<const BodyPoint> markers,
                           const FlipOptions& options)
    : options_(options), num_joints_(model.num_joints()) {
  if (!(std::isfinite(options.angle_jump) && options.angle_jump > 0.0)) {
    throw IkConfigError("FlipOptions.angle_jump: must be positive");
  }
  if (!(std::isfinite(options.marker_travel) && options.marker_travel > 0.0)) {
    throw IkConfigError("FlipOptions.marker_travel: must be positive");
  }
  if (num_joints_ > kIkMaxJoints) {
    throw IkConfigError("FlipDetector: the model has " + std::to_string(num_joints_) + " joints; at most " +
                        std::to_string(kIkMaxJoints) + " are supported");
  }
  const int m = static_cast<int>(markers.size());
  moved_markers_.assign(num_joints_, {});
  for (int i = 0; i < m; ++i) {
    if (markers[i].link < 0 || markers[i].link >= model.num_links()) {
      throw IkConfigError("FlipDetector: marker " + std::to_string(i) + " is on link " +
                          std::to_string(markers[i].link) + ", which the model does not have");
    }
    for (const ChainStep& s : model.PathToLink(markers[i].link)) moved_markers_[s.joint].push_back(i);
  }
  theta_previous_ = Eigen::VectorXd::Zero(num_joints_);
  y_previous_ = Eigen::Matrix3Xd::Zero(3, m);
  travel_.assign(m, 0.0);
}

FlipVerdict FlipDetector::Update(const Eigen::Ref<const Eigen::VectorXd>& theta,
                               const Eigen::Ref<const Eigen::Matrix3Xd>& y_world) {
  if (theta.size() != num_joints_ || y_world.cols() != y_previous_.cols()) {
    throw std::invalid_argument("FlipDetector::Update: " + std::to_string(theta.size()) + " angles and " +
                                std::to_string(y_world.cols()) + " markers for a model of " +
                                std::to_string(num_joints_) + " joints and " +
                                std::to_string(y_previous_.cols()) + " markers");
  }
  FlipVerdict verdict;
  if (has_previous_) {
    // how far each marker seen in both frames travelled
    for (int i = 0; i < static_cast<int>(travel_.size()); ++i) {
      const bool seen = y_world.col(i).allFinite() && y_previous_.col(i).allFinite();
      travel_[i] = seen ? (y_world.col(i) - y_previous_.col(i)).norm() : std::numeric_limits<double>::quiet_NaN();
    }
    for (int j = 0; j < num_joints_; ++j) {
      if (!(std::abs(theta[j] - theta_previous_[j]) > options_.angle_jump)) continue;
      verdict.jumped |= JointMask{1} << j;
      bool judged = false, moved = false;
      for (int i : moved_markers_[j]) {
        if (std::isnan(travel_[i])) continue;
        judged = true;
        moved |= travel_[i] > options_.marker_travel;
      }
      if (judged && !moved) verdict.flipped |= JointMask{1} << j;
    }
  }
  theta_previous_ = theta;
  y_previous_ = y_world;
  has_previous_ = true;
  return verdict;
}

std::string FlippedJointNames(const KinematicModel& model, JointMask mask) {
  std::string names;
  for (int j = 0; j < model.num_joints(); ++j) {
    if (!((mask >> j) & 1u)) continue;
    if (!names.empty()) names += ' ';
    names += model.joint(j).name;
  }
  return names;
}

}  // namespace mimic
