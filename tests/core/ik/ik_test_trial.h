#pragma once
/// Synthetic marker trials for the IK tests and benchmark: DB's own model as the performer, 3
/// markers per body part (4 on the torso: 46) at 5-10 cm from the link origins, a smooth
/// sum-of-sines trajectory of the root and the mocap joints, markers by forward kinematics, Gaussian
/// noise and random occlusion. Header-only (tests are single-file executables).

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/kinematic_model.h"

namespace mimic::ik_test {

inline constexpr double kDeg = M_PI / 180.0;

/// Markers: 3 per body part, 4 on the torso, each 5-10 cm from its link's origin in a random
/// direction (never nearly collinear: the directions are re-drawn until they span a plane well).
inline std::vector<BodyPoint> MakeMarkers(const KinematicModel& model, std::uint32_t seed = 11) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> length(0.05, 0.10);
  std::vector<BodyPoint> markers;
  for (BodyPart part : AllBodyParts()) {
    const int link = model.PartLink(part);
    const int count = part == BodyPart::kTorso ? 4 : 3;
    std::vector<Eigen::Vector3d> offsets;
    for (;;) {
      offsets.clear();
      for (int k = 0; k < count; ++k) {
        const Eigen::Vector3d dir(gauss(rng), gauss(rng), gauss(rng));
        offsets.push_back(length(rng) * dir.normalized());
      }
      // the triangle of the first three must not be thin
      const double area = 0.5 * (offsets[1] - offsets[0]).cross(offsets[2] - offsets[0]).norm();
      if (area > 0.002) break;
    }
    for (const Eigen::Vector3d& o : offsets) markers.push_back({link, model.link(link).X_B_link0 * o});
  }
  return markers;
}

struct TrialOptions {
  int num_frames = 1200;
  double rate_hz = 120.0;
  double noise = 0.2e-3;         ///< standard deviation per coordinate (m)
  double occlusion = 0.05;       ///< probability that a marker is missing in a frame
  std::uint32_t seed = 1;
  /// Joint ranges: the human limits shrunk by this margin at each end (rad) ...
  double margin = 3.0 * kDeg;
  /// ... except shoulder abduction, kept at most this (rad): DB's shoulder (flex y, abd x, rot z)
  /// is in gimbal lock at abd = 90 deg, where flex and rot cannot be told apart from markers.
  double max_shoulder_abd = 70.0 * kDeg;
  /// When > 0, the joint ranges are DB's limits widened by this (rad) instead: a motion that
  /// exceeds DB's limits.
  double exceed_db_limits = 0.0;
  double yaw_rate = 0.0;         ///< additional steady turn of the root about z (rad/s)
  /// When > 0, marker i is sampled at t_k + i / strobe_rate_hz (OPTOTRAK strobing) and
  /// strobe_offsets holds those offsets.
  double strobe_rate_hz = 0.0;
  double speed = 1.0;            ///< scales every frequency of the trajectory
};

struct Trial {
  std::vector<BodyPoint> markers;
  double rate_hz = 0.0;
  std::vector<Eigen::Vector3d> r, d;        ///< true root pose per frame
  std::vector<Eigen::VectorXd> theta;       ///< true joint angles per frame (num_joints)
  std::vector<Eigen::Matrix3Xd> frames;     ///< measured markers (3 x num_markers), NaN if missing
  std::vector<double> strobe_offsets;       ///< (num_markers) seconds; empty without strobing
  int num_frames() const { return static_cast<int>(frames.size()); }
  double time(int k) const { return k / rate_hz; }
};

/// A smooth trajectory within the chosen ranges: every coordinate is centre + half-range *
/// (0.6 sin(2 pi f1 t + a) + 0.4 sin(2 pi f2 t + b)) with f1, f2 in [0.15, 0.6] Hz.
class Trajectory {
 public:
  Trajectory(const KinematicModel& model, const TrialOptions& o) : model_(model), options_(o) {
    std::mt19937 rng(o.seed * 7919u + 3u);
    std::uniform_real_distribution<double> freq(0.15, 0.6), phase(0.0, 2.0 * M_PI);
    for (int c = 0; c < 6 + model.num_joints(); ++c) {
      waves_.push_back({o.speed * freq(rng), o.speed * freq(rng), phase(rng), phase(rng)});
    }
    for (int j = 0; j < model.num_joints(); ++j) {
      const Joint& joint = model.joint(j);
      double lo = joint.human_lower + o.margin, hi = joint.human_upper - o.margin;
      if (o.exceed_db_limits > 0.0) {
        lo = std::max(joint.human_lower, joint.lower - o.exceed_db_limits);
        hi = std::min(joint.human_upper, joint.upper + o.exceed_db_limits);
      }
      if (joint.name.find("shoulder_abd") != std::string::npos) hi = std::min(hi, o.max_shoulder_abd);
      if (!joint.mocap) lo = hi = 0.0;
      lo_.push_back(lo);
      hi_.push_back(hi);
    }
  }

  void At(double t, Eigen::Vector3d* r, Eigen::Vector3d* d, Eigen::VectorXd* theta) const {
    // root: +-0.4 m horizontally, +-0.05 m vertically around 1.4 m; +-45 deg yaw, +-15 deg tilt
    const Eigen::Vector3d d_half(0.4, 0.4, 0.05), r_half(15 * kDeg, 15 * kDeg, 45 * kDeg);
    for (int k = 0; k < 3; ++k) {
      (*d)[k] = (k == 2 ? 1.4 : 0.0) + d_half[k] * Wave(k, t);
      (*r)[k] = r_half[k] * Wave(3 + k, t);
    }
    (*r)[2] += options_.yaw_rate * t;
    theta->resize(model_.num_joints());
    for (int j = 0; j < model_.num_joints(); ++j) {
      (*theta)[j] = 0.5 * (lo_[j] + hi_[j]) + 0.5 * (hi_[j] - lo_[j]) * Wave(6 + j, t);
    }
  }

 private:
  struct Waves {
    double f1, f2, a, b;
  };
  double Wave(int c, double t) const {
    const Waves& w = waves_[c];
    return 0.6 * std::sin(2 * M_PI * w.f1 * t + w.a) + 0.4 * std::sin(2 * M_PI * w.f2 * t + w.b);
  }
  const KinematicModel& model_;
  TrialOptions options_;
  std::vector<Waves> waves_;
  std::vector<double> lo_, hi_;
};

/// Markers of configuration (r, d, theta) by Eq. 3.
inline Eigen::Matrix3Xd MarkerPositions(const KinematicModel& model, const std::vector<BodyPoint>& markers,
                                        const Eigen::Vector3d& r, const Eigen::Vector3d& d,
                                        const Eigen::VectorXd& theta) {
  KinematicsWorkspace ws(model);
  UpdateKinematics(model, r, d, theta, ws);
  Eigen::Matrix3Xd p(3, markers.size());
  for (size_t i = 0; i < markers.size(); ++i) p.col(i) = PointInWorld(ws, markers[i]);
  return p;
}

inline Trial MakeTrial(const KinematicModel& model, const TrialOptions& o = {}) {
  Trial trial;
  trial.markers = MakeMarkers(model);
  trial.rate_hz = o.rate_hz;
  const int m = static_cast<int>(trial.markers.size());
  if (o.strobe_rate_hz > 0.0) {
    for (int i = 0; i < m; ++i) trial.strobe_offsets.push_back(i / o.strobe_rate_hz);
  }
  const Trajectory trajectory(model, o);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise);
  std::bernoulli_distribution hidden(o.occlusion);
  for (int k = 0; k < o.num_frames; ++k) {
    const double t = k / o.rate_hz;
    Eigen::Vector3d r, d;
    Eigen::VectorXd theta;
    trajectory.At(t, &r, &d, &theta);
    trial.r.push_back(r);
    trial.d.push_back(d);
    trial.theta.push_back(theta);
    Eigen::Matrix3Xd p = MarkerPositions(model, trial.markers, r, d, theta);
    if (!trial.strobe_offsets.empty()) {
      // each marker at its own sampling instant
      for (int i = 0; i < m; ++i) {
        Eigen::Vector3d ri, di;
        Eigen::VectorXd ti;
        trajectory.At(t + trial.strobe_offsets[i], &ri, &di, &ti);
        p.col(i) = MarkerPositions(model, trial.markers, ri, di, ti).col(i);
      }
    }
    for (int i = 0; i < m; ++i) {
      for (int c = 0; c < 3; ++c) p(c, i) += noise(rng);
      if (hidden(rng)) p.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    trial.frames.push_back(p);
  }
  return trial;
}

/// Root-mean-square over frames and mocap joints of the joint-angle error (rad).
template <typename Estimate>
double JointRmsError(const KinematicModel& model, const Eigen::VectorXd& truth, const Estimate& estimate) {
  double sum = 0.0;
  int n = 0;
  for (int j = 0; j < model.num_joints(); ++j) {
    if (!model.joint(j).mocap) continue;
    sum += (truth[j] - estimate[j]) * (truth[j] - estimate[j]);
    ++n;
  }
  return std::sqrt(sum / n);
}

}  // namespace mimic::ik_test
