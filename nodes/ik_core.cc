#include "nodes/ik_core.h"

#include <cmath>

#include "core/capture/marker_trial.h"

namespace mimic::nodes {
namespace {

constexpr int kMaxMarkers = 128;        // MarkerFrame.markers capacity

uint8_t StatusCode(IkStatus s) {
  switch (s) {
    case IkStatus::kOk: return 0;             // POSE_OK
    case IkStatus::kReinitialised: return 1;  // POSE_REINITIALISED
    case IkStatus::kHeld: return 2;           // POSE_HELD
    case IkStatus::kFailed: return 3;         // POSE_FAILED
  }
  return 3;
}

}  // namespace

IkNodeCore::IkNodeCore(const PerformerModel& model, const IkOptions& options)
    : model_(model),
      estimator_(model_.kinematics, model_.BodyPoints(), options),
      stream_to_model_(kMaxMarkers, -1),
      y_(3, static_cast<int>(model_.markers.size())),
      offsets_(model_.markers.size(), 0.0) {
  for (int i = 0; i < kMaxMarkers && i < static_cast<int>(model_.markers.size()); ++i) stream_to_model_[i] = i;
}

int IkNodeCore::SetStreamOrder(const mimic_msgs::msg::PerformerModel& stream_model) {
  std::fill(stream_to_model_.begin(), stream_to_model_.end(), -1);
  int matched = 0;
  const int n = std::min<int>(stream_model.num_markers(), kMaxMarkers);
  for (int i = 0; i < n; ++i) {
    const int k = model_.MarkerIndex(stream_model.markers()[i].name().c_str());
    stream_to_model_[i] = k;
    matched += k >= 0;
  }
  return matched;
}

void IkNodeCore::Load(const mimic_msgs::msg::MarkerFrame& frame) {
  y_.setConstant(kMissing);
  std::fill(offsets_.begin(), offsets_.end(), 0.0);
  const int n = std::min<int>(frame.num_markers(), kMaxMarkers);
  for (int i = 0; i < n; ++i) {
    const int k = stream_to_model_[i];
    if (k < 0) continue;
    const auto& m = frame.markers()[i];
    const auto& p = m.p_world();
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    const bool bad = !finite || p[0] < mimic_msgs::msg::MISSING_BELOW || p[1] < mimic_msgs::msg::MISSING_BELOW ||
                      p[2] < mimic_msgs::msg::MISSING_BELOW;
    if (!m.visible()) continue;
    if (bad) {
      ++bad_coordinates_;  // said visible but NaN, infinite or NDI's missing value
      continue;
    }
    y_.col(k) = Eigen::Vector3d(p[0], p[1], p[2]);
    offsets_[k] = 1e-9 * static_cast<double>(m.strobe_offset_ns());
  }
}

IkFrameInfo IkNodeCore::Info(const mimic_msgs::msg::MarkerFrame& frame) const {
  IkFrameInfo info;
  info.frame = static_cast<int64_t>(frame.seq());
  info.time = 1e-9 * static_cast<double>(frame.stamps().capture_ns());
  info.capture_ns = frame.stamps().capture_ns();
  info.publish_ns = frame.stamps().publish_ns();
  return info;
}

void IkNodeCore::Fill(const mimic_msgs::msg::MarkerFrame& frame, const IkResult& r, int64_t ik_start_ns,
                      uint64_t pose_seq, uint64_t frames_dropped, mimic_msgs::msg::BodyPose& pose) {
  last_ = r;
  bad_coordinates_ += static_cast<uint64_t>(r.markers_absurd);
  pose.seq(pose_seq);
  pose.source_seq(frame.seq());
  pose.stamps() = frame.stamps();
  pose.stamps().ik_start_ns(ik_start_ns);
  for (int a = 0; a < 3; ++a) {
    pose.r_world_body()[a] = r.r_world_B[a];
    pose.p_world_body()[a] = r.p_world_B[a];
  }
  const Eigen::Quaterniond q(RotationFromVector(r.r_world_B));
  pose.q_world_body() = {q.w(), q.x(), q.y(), q.z()};
  const int nj = static_cast<int>(r.theta.size());
  pose.num_joints(static_cast<uint32_t>(nj));
  for (int j = 0; j < nj; ++j) pose.joint_angles()[j] = r.theta[j];
  pose.residual_median(r.median_residual);
  pose.residual_rms(r.rms_residual);
  pose.residual_max(r.max_residual);
  pose.markers_used(static_cast<uint32_t>(r.markers_used));
  pose.iterations(static_cast<uint32_t>(r.iterations));
  pose.solve_ns(static_cast<int64_t>(r.solve_time * 1e9));
  pose.status(StatusCode(r.status));
  pose.frames_dropped(frames_dropped);
  pose.flipped(r.flipped);
  pose.flips(static_cast<uint64_t>(estimator_.stats().flips));
}

}  // namespace mimic::nodes
