#pragma once
/// A timed joint-space path: straight segments between waypoints, each traversed from rest to rest
/// along the segment with a trapezoidal profile of the path parameter, synchronised over all joints.
///
/// On segment i, q(t) = q_i + s(t) (q_{i+1} - q_i) with s from 0 to 1. Joint j moves at
/// s' |dq_j| and accelerates at s'' |dq_j|, so the per-joint limits v_j, a_j bound s' by
/// min_j v_j / |dq_j| and |s''| by min_j a_j / |dq_j|; accelerating at the bound, coasting at the
/// speed bound (when reached) and braking at the bound is the fastest such motion. The path itself
/// is followed exactly (no corner is cut, so a collision-checked path stays checked), and since
/// joint acceleration is bounded, the motion must stop at every corner. Consecutive collinear
/// segments are merged first (no stop between them). Units: rad, s.
///
/// Sampling is allocation-free and const: one trajectory may be read by several threads, e.g. a
/// 420 Hz loop sampling a trajectory that a planning thread built.

#include <vector>

#include <Eigen/Core>

namespace mimic {

class JointTrajectory {
 public:
  /// An empty trajectory (no joints, duration 0).
  JointTrajectory() = default;

  /// Times the piecewise-linear path through `waypoints` (rad; at least one, all of the same size
  /// n) under per-joint limits `velocity_limit` (rad/s) and `acceleration_limit` (rad/s^2), both
  /// of size n and positive. Zero-length segments are dropped and collinear ones merged. Throws
  /// std::invalid_argument naming the waypoint or joint for empty input, mismatched sizes,
  /// non-finite values or non-positive limits.
  static JointTrajectory Timed(const std::vector<Eigen::VectorXd>& waypoints, const Eigen::VectorXd& velocity_limit,
                               const Eigen::VectorXd& acceleration_limit);

  bool empty() const { return waypoints_.empty(); }
  int num_joints() const { return waypoints_.empty() ? 0 : static_cast<int>(waypoints_.front().size()); }
  /// The time (s) from the first waypoint to the last.
  double duration() const { return times_.empty() ? 0.0 : times_.back(); }
  /// The waypoints after merging (rad), first and last as given.
  const std::vector<Eigen::VectorXd>& waypoints() const { return waypoints_; }
  /// The time (s) at each waypoint; the motion is at rest there.
  const std::vector<double>& waypoint_times() const { return times_; }
  /// The velocity and acceleration limits it was timed with (rad/s, rad/s^2).
  const Eigen::VectorXd& velocity_limit() const { return velocity_limit_; }
  const Eigen::VectorXd& acceleration_limit() const { return acceleration_limit_; }

  /// Position (rad), velocity (rad/s) and acceleration (rad/s^2) at time `t` (s), clamped to
  /// [0, duration()]: before the start the first waypoint, after the end the last, at rest.
  /// Preconditions (asserted in debug builds): !empty(), each output has num_joints() entries.
  /// Allocates nothing.
  void Sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
              Eigen::Ref<Eigen::VectorXd> qdd) const;
  /// Position only (rad), allocation-free.
  void Sample(double t, Eigen::Ref<Eigen::VectorXd> q) const;
  /// Position at `t` (allocates the result).
  Eigen::VectorXd Position(double t) const;

 private:
  // one straight segment, rest to rest
  struct Segment {
    double t0 = 0.0;        // start time (s)
    double duration = 0.0;  // s
    double s_accel = 0.0;   // |s''| (1/s^2)
    double t_accel = 0.0;   // time accelerating, = time braking (s)
    double s_speed = 0.0;   // peak s' (1/s)
  };
  // Segment index for time t (binary search over start times), t within [0, duration()].
  int SegmentAt(double t) const;
  // Path parameter s, s', s'' of segment `seg` at local time tau.
  static void Profile(const Segment& seg, double tau, double& s, double& sd, double& sdd);

  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<double> times_;
  std::vector<Segment> segments_;  // (waypoints - 1) segments
  Eigen::VectorXd velocity_limit_;
  Eigen::VectorXd acceleration_limit_;
};

}  // namespace mimic
