#include "core/fidelity/marker_error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/fidelity/joint_series.h"

namespace mimic {

PostureMarkerError::PostureMarkerError(const PerformerModel& model)
    : model_(model.kinematics), points_(model.BodyPoints()), ws_(model_), errors_(points_.size()) {}

double PostureMarkerError::Median(const Eigen::Vector3d& r_world_B, const Eigen::Vector3d& p_world_B,
                                  const Eigen::Ref<const Eigen::VectorXd>& theta,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& y_world) {
  if (theta.size() != model_.num_joints() || y_world.cols() != num_markers()) {
    throw FidelityError("marker error: " + std::to_string(theta.size()) + " angles and " +
                        std::to_string(y_world.cols()) + " markers, the model has " +
                        std::to_string(model_.num_joints()) + " joints and " + std::to_string(num_markers()) +
                        " markers");
  }
  UpdateKinematics(model_, r_world_B, p_world_B, theta, ws_);
  size_t n = 0;
  for (int i = 0; i < num_markers(); ++i) {
    if (!y_world.col(i).allFinite()) continue;
    errors_[n++] = (PointInWorld(ws_, points_[i]) - y_world.col(i)).norm();
  }
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  // median by selection
  const auto mid = errors_.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(errors_.begin(), mid, errors_.begin() + static_cast<std::ptrdiff_t>(n));
  return n % 2 == 1 ? *mid : 0.5 * (*mid + *std::max_element(errors_.begin(), mid));
}

MarkerErrorFigures PostureMarkerErrors(const PerformerModel& model, std::vector<PoseFrame> frames,
                                       const JointSeries& robot, double lag) {
  PostureMarkerError error(model);
  if (robot.num_joints() != error.num_joints()) {
    throw FidelityError("marker error: the robot series has " + std::to_string(robot.num_joints()) +
                        " joints, the model " + std::to_string(error.num_joints()));
  }
  std::sort(frames.begin(), frames.end(), [](const PoseFrame& a, const PoseFrame& b) { return a.capture_ns < b.capture_ns; });
  MarkerErrorFigures f;
  std::vector<double> ik;
  SeriesCursor cursor(robot);
  Eigen::VectorXd theta(robot.num_joints());
  const int64_t lag_ns = static_cast<int64_t>(std::llround(lag * 1e9));
  for (const PoseFrame& frame : frames) {
    if (!cursor.At(frame.capture_ns + lag_ns, theta)) continue;
    const double m = error.Median(frame.r_world_B, frame.p_world_B, theta, frame.y_world);
    if (!std::isfinite(m)) continue;
    f.t_ns.push_back(frame.capture_ns);
    f.per_frame.push_back(m);
    ik.push_back(frame.ik_residual_median);
  }
  f.frames = static_cast<int>(f.per_frame.size());
  if (f.frames == 0) return f;
  std::vector<double> sorted = f.per_frame;
  std::sort(sorted.begin(), sorted.end());
  std::sort(ik.begin(), ik.end());
  auto median = [](const std::vector<double>& v) {
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  f.median = median(sorted);
  f.p95 = sorted[std::min(sorted.size() - 1, static_cast<size_t>(std::ceil(0.95 * sorted.size())) - 1)];
  f.max = sorted.back();
  f.ik_median = median(ik);
  return f;
}

}  // namespace mimic
