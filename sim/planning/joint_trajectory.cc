#include "sim/planning/joint_trajectory.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mimic {
namespace {

// Segments shorter than this (rad, largest joint step) are dropped.
constexpr double kMinSegment = 1e-12;
// Two segments are collinear when their directions' cosine is within this of 1.
constexpr double kCollinearCos = 1e-12;

}  // namespace

JointTrajectory JointTrajectory::Timed(const std::vector<Eigen::VectorXd>& waypoints,
                                       const Eigen::VectorXd& velocity_limit,
                                       const Eigen::VectorXd& acceleration_limit) {
  // validate
  if (waypoints.empty()) throw std::invalid_argument("JointTrajectory: no waypoints");
  const Eigen::Index n = waypoints.front().size();
  if (n == 0) throw std::invalid_argument("JointTrajectory: waypoints have no joints");
  if (velocity_limit.size() != n || acceleration_limit.size() != n)
    throw std::invalid_argument("JointTrajectory: " + std::to_string(n) + " joints but " +
                                std::to_string(velocity_limit.size()) + " velocity and " +
                                std::to_string(acceleration_limit.size()) + " acceleration limits");
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(velocity_limit[j] > 0.0) || !std::isfinite(velocity_limit[j]))
      throw std::invalid_argument("JointTrajectory: velocity limit of joint " + std::to_string(j) + " is not positive");
    if (!(acceleration_limit[j] > 0.0) || !std::isfinite(acceleration_limit[j]))
      throw std::invalid_argument("JointTrajectory: acceleration limit of joint " + std::to_string(j) +
                                  " is not positive");
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (waypoints[i].size() != n)
      throw std::invalid_argument("JointTrajectory: waypoint " + std::to_string(i) + " has " +
                                  std::to_string(waypoints[i].size()) + " joints, expected " + std::to_string(n));
    if (!waypoints[i].allFinite())
      throw std::invalid_argument("JointTrajectory: waypoint " + std::to_string(i) + " is not finite");
  }

  // drop zero-length segments, then merge collinear neighbours
  std::vector<Eigen::VectorXd> kept{waypoints.front()};
  for (size_t i = 1; i < waypoints.size(); ++i)
    if ((waypoints[i] - kept.back()).cwiseAbs().maxCoeff() > kMinSegment) kept.push_back(waypoints[i]);
  if (kept.size() == 1 && waypoints.size() > 1) kept.push_back(waypoints.back());  // at rest: keep both ends
  JointTrajectory traj;
  traj.velocity_limit_ = velocity_limit;
  traj.acceleration_limit_ = acceleration_limit;
  traj.waypoints_.push_back(kept.front());
  for (size_t i = 1; i < kept.size(); ++i) {
    if (i + 1 < kept.size()) {
      const Eigen::VectorXd a = kept[i] - traj.waypoints_.back();
      const Eigen::VectorXd b = kept[i + 1] - kept[i];
      const double na = a.norm(), nb = b.norm();
      if (na > 0.0 && nb > 0.0 && a.dot(b) / (na * nb) > 1.0 - kCollinearCos) continue;  // no corner at kept[i]
    }
    traj.waypoints_.push_back(kept[i]);
  }

  // time each segment: trapezoid (or triangle) in s with the tightest joint's bounds
  traj.times_.push_back(0.0);
  for (size_t i = 0; i + 1 < traj.waypoints_.size(); ++i) {
    const Eigen::VectorXd dq = traj.waypoints_[i + 1] - traj.waypoints_[i];
    Segment seg;
    seg.t0 = traj.times_.back();
    double speed = std::numeric_limits<double>::infinity(), accel = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < n; ++j) {
      const double step = std::abs(dq[j]);
      if (step <= 0.0) continue;
      speed = std::min(speed, velocity_limit[j] / step);
      accel = std::min(accel, acceleration_limit[j] / step);
    }
    if (!std::isfinite(speed)) {  // a segment at rest (only when all waypoints coincide)
      traj.segments_.push_back(seg);
      traj.times_.push_back(seg.t0);
      continue;
    }
    seg.s_accel = accel;
    if (speed * speed / accel >= 1.0) {
      // triangle: the speed bound is not reached within s = 1/2
      seg.t_accel = std::sqrt(1.0 / accel);
      seg.s_speed = accel * seg.t_accel;
      seg.duration = 2.0 * seg.t_accel;
    } else {
      seg.t_accel = speed / accel;
      seg.s_speed = speed;
      seg.duration = 2.0 * seg.t_accel + (1.0 - speed * seg.t_accel) / speed;
    }
    traj.segments_.push_back(seg);
    traj.times_.push_back(seg.t0 + seg.duration);
  }
  return traj;
}

int JointTrajectory::SegmentAt(double t) const {
  // the last segment whose start time is <= t
  int lo = 0, hi = static_cast<int>(segments_.size()) - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (segments_[mid].t0 <= t)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

void JointTrajectory::Profile(const Segment& seg, double tau, double& s, double& sd, double& sdd) {
  if (seg.duration <= 0.0) {
    s = 1.0;
    sd = sdd = 0.0;
    return;
  }
  tau = std::clamp(tau, 0.0, seg.duration);
  const double brake_start = seg.duration - seg.t_accel;
  if (tau < seg.t_accel) {
    s = 0.5 * seg.s_accel * tau * tau;
    sd = seg.s_accel * tau;
    sdd = seg.s_accel;
  } else if (tau <= brake_start) {
    s = 0.5 * seg.s_accel * seg.t_accel * seg.t_accel + seg.s_speed * (tau - seg.t_accel);
    sd = seg.s_speed;
    sdd = 0.0;
  } else {
    const double left = seg.duration - tau;
    s = 1.0 - 0.5 * seg.s_accel * left * left;
    sd = seg.s_accel * left;
    sdd = -seg.s_accel;
  }
  s = std::clamp(s, 0.0, 1.0);
}

void JointTrajectory::Sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
                             Eigen::Ref<Eigen::VectorXd> qdd) const {
  assert(!empty());
  assert(q.size() == num_joints() && qd.size() == num_joints() && qdd.size() == num_joints());
  // outside the motion: at rest at an end
  if (segments_.empty() || !(t > 0.0)) {
    q = waypoints_.front();
    qd.setZero();
    qdd.setZero();
    return;
  }
  if (t >= duration()) {
    q = waypoints_.back();
    qd.setZero();
    qdd.setZero();
    return;
  }
  // on segment i: q = q_i + s dq
  const int i = SegmentAt(t);
  double s = 0.0, sd = 0.0, sdd = 0.0;
  Profile(segments_[i], t - segments_[i].t0, s, sd, sdd);
  const Eigen::VectorXd& a = waypoints_[i];
  const Eigen::VectorXd& b = waypoints_[i + 1];
  q = a + s * (b - a);
  qd = sd * (b - a);
  qdd = sdd * (b - a);
}

void JointTrajectory::Sample(double t, Eigen::Ref<Eigen::VectorXd> q) const {
  assert(!empty());
  assert(q.size() == num_joints());
  if (segments_.empty() || !(t > 0.0)) {
    q = waypoints_.front();
    return;
  }
  if (t >= duration()) {
    q = waypoints_.back();
    return;
  }
  const int i = SegmentAt(t);
  double s = 0.0, sd = 0.0, sdd = 0.0;
  Profile(segments_[i], t - segments_[i].t0, s, sd, sdd);
  q = waypoints_[i] + s * (waypoints_[i + 1] - waypoints_[i]);
}

Eigen::VectorXd JointTrajectory::Position(double t) const {
  Eigen::VectorXd q(num_joints());
  Sample(t, q);
  return q;
}

}  // namespace mimic
