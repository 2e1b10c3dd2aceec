#include "nodes/joint_playback.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "core/kinematics/twist.h"

namespace mimic::nodes {

void JointPlaybackConfig::Validate() const {
  if (joints.empty()) throw std::invalid_argument("--joints: a joint trajectory CSV is required");
  if (!(std::isfinite(speed) && speed > 0 && speed <= 100)) throw std::invalid_argument("--speed: must be in (0, 100]");
  if (!(std::isfinite(start) && start >= 0)) throw std::invalid_argument("--start: must be >= 0");
  if (!(std::isfinite(lead_in) && lead_in >= 0 && lead_in <= 600)) {
    throw std::invalid_argument("--lead-in: must be in [0, 600] s");
  }
}

JointPlaybackCore::JointPlaybackCore(const KinematicModel& db, const JointPlaybackConfig& config) : config_(config) {
  config_.Validate();
  if (db.num_joints() > static_cast<int>(mimic_msgs::msg::MAX_JOINTS)) {
    throw std::invalid_argument("joint playback: the model has more joints than BodyPose holds");
  }
  clip_ = ReadJointClipCsv(config_.joints, db);
  const double t0 = clip_.time.front();
  while (first_ < clip_.num_frames() && clip_.time[static_cast<size_t>(first_)] - t0 < config_.start - 1e-9) ++first_;
  if (first_ == clip_.num_frames()) {
    throw std::invalid_argument("--start: " + std::to_string(config_.start) + " s is past the end of " +
                                config_.joints + " (" + std::to_string(clip_.duration()) + " s)");
  }
  rate_hz_ = clip_.rate_hz();
  frame_period_ = rate_hz_ > 0 ? 1.0 / rate_hz_ : 1.0 / 120.0;  // one frame: 120 Hz
  pass_ = clip_.time.back() - clip_.time[static_cast<size_t>(first_)] + frame_period_;
  // lead-in poses at the clip's rate (in wall time)
  lead_frames_ = static_cast<int64_t>(std::llround(config_.lead_in * config_.speed / frame_period_));
}

int64_t JointPlaybackCore::ClipFrame(int64_t k) const {
  if (k < lead_frames_) return first_;
  return first_ + (k - lead_frames_) % frames_per_pass();
}

int64_t JointPlaybackCore::CaptureOffsetNs(int64_t k) const {
  if (k < lead_frames_) {
    return static_cast<int64_t>(std::llround(1e9 * static_cast<double>(k) * frame_period_ / config_.speed));
  }
  const int64_t c = k - lead_frames_;
  const int64_t pass = c / frames_per_pass();
  const size_t i = static_cast<size_t>(ClipFrame(k));
  const double t = static_cast<double>(lead_frames_) * frame_period_ + static_cast<double>(pass) * pass_ +
                   (clip_.time[i] - clip_.time[static_cast<size_t>(first_)]);
  return static_cast<int64_t>(std::llround(1e9 * t / config_.speed));
}

bool JointPlaybackCore::Fill(int64_t k, int64_t start_ns, mimic_msgs::msg::BodyPose& out) const {
  if (k < 0 || (!config_.loop && k >= lead_frames_ + frames_per_pass())) return false;
  const size_t i = static_cast<size_t>(ClipFrame(k));
  out.seq(static_cast<uint64_t>(k));
  out.source_seq(static_cast<uint64_t>(k));
  out.stamps(mimic_msgs::msg::StageStamps());
  out.stamps().capture_ns(start_ns + CaptureOffsetNs(k));
  const Eigen::Vector3d& r = clip_.r[i];
  const Eigen::Vector3d& d = clip_.d[i];
  const Eigen::Quaterniond q(RotationFromVector(r));
  for (int a = 0; a < 3; ++a) {
    out.r_world_body()[a] = r[a];
    out.p_world_body()[a] = d[a];
  }
  out.q_world_body()[0] = q.w();
  out.q_world_body()[1] = q.x();
  out.q_world_body()[2] = q.y();
  out.q_world_body()[3] = q.z();
  const Eigen::VectorXd& theta = clip_.theta[i];
  out.num_joints(static_cast<uint32_t>(theta.size()));
  for (Eigen::Index j = 0; j < theta.size(); ++j) out.joint_angles()[static_cast<size_t>(j)] = theta[j];
  for (size_t j = static_cast<size_t>(theta.size()); j < out.joint_angles().size(); ++j) out.joint_angles()[j] = 0.0;
  out.residual_median(0.0);
  out.residual_rms(0.0);
  out.residual_max(0.0);
  out.markers_used(0);
  out.iterations(0);
  out.solve_ns(0);
  out.status(mimic_msgs::msg::POSE_OK);
  out.frames_dropped(0);
  out.flipped(0);
  out.flips(0);
  return true;
}

}  // namespace mimic::nodes
