#pragma once
/// Collision-free transitions of DB in joint space (issue 8): from one posture to another along a
/// path that stays within DB's position limits and free of self-collision (and of the model's static
/// obstacles), timed so that DB's velocity and acceleration limits hold.
///
/// How a plan is made:
///  1. Both ends are checked: finite, of DB's 30 joints, within DB's position limits (1e-9 rad of
///     slack, clamped), and clear of collision (CollisionChecker). A failure names the joint and
///     the limit, or the colliding bodies and their penetration.
///  2. The straight line is tried first; when it is free, it is the path.
///  3. Otherwise OMPL 1.5 searches the box of DB's position limits (RRTConnect by default) within
///     `solve_time`. Only an exact solution counts: when the time runs out, the result says so and
///     carries no path (never a straight line, never OMPL's approximate solution).
///  4. The path is shortened (OMPL's vertex reduction and shortcutting, no B-spline smoothing, which
///     would turn it into hundreds of corners) within `simplify_time`.
///  5. JointTrajectory times it: every straight segment rest to rest, the fastest synchronised
///     trapezoid under the scaled velocity and acceleration limits of every joint.
/// Validity: a posture is valid when it is within the limits and no checked pair of shapes is closer
/// than `margin`. A motion between two postures is valid when states spaced at most `resolution`
/// apart in every joint are valid. The margin covers what lies between two checked states: with
/// the default 1 deg and 1 cm, a segment checked valid has no contact when re-checked densely
/// (the tests check every planned path every 1 deg with margin 0).
///
/// Threads: a planner owns its MuJoCo model and data and its OMPL objects; one planner per thread.
/// Making the first planner turns OMPL's console messages below warnings off (process-wide).
/// Plan() takes milliseconds: call it off the real-time loop and hand the JointTrajectory over
/// (sampling it is const and allocation-free).
///
/// Frames and units: joint angles in radians in DB's joint order (KinematicModel::Db(), the URDF
/// order); distances in metres; times in seconds.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"
#include "sim/planning/collision_checker.h"
#include "sim/planning/joint_trajectory.h"

namespace mimic {

/// The OMPL planner that searches for a path (measured in tests/bench/planner_benchmark.cc).
enum class PlannerAlgorithm { kRRTConnect, kBiEST, kBKPIECE1, kLBKPIECE1, kSTRIDE };

/// "RRTConnect", "BiEST", "BKPIECE1", "LBKPIECE1", "STRIDE".
const char* PlannerAlgorithmName(PlannerAlgorithm algorithm);
/// The algorithm of that name (as PlannerAlgorithmName spells it); throws std::invalid_argument
/// listing the names for any other.
PlannerAlgorithm ParsePlannerAlgorithm(const std::string& name);

/// Every setting of a planner. Validate() checks them all.
struct PlannerOptions {
  /// Clearance (m) required between checked shapes, >= 0. When an end of the request is valid but
  /// closer than this (e.g. a measured posture with a hand 5 mm from the thigh), the plan uses half
  /// that end's clearance instead (PlanResult::margin says which margin held); an end in
  /// penetration is always refused.
  double margin = 0.01;
  /// Largest joint step (rad) between two checked states of a motion, > 0.
  double resolution = 1.0 * 3.14159265358979323846 / 180.0;
  /// Wall-clock budget (s) of the search, > 0.
  double solve_time = 1.0;
  /// Wall-clock budget (s) of path simplification, >= 0 (0: none).
  double simplify_time = 0.05;
  /// Fraction of DB's velocity limits the timing uses, in (0, 1].
  double velocity_scale = 1.0;
  /// Fraction of DB's acceleration limits the timing uses, in (0, 1].
  double acceleration_scale = 1.0;
  /// The search algorithm.
  PlannerAlgorithm algorithm = PlannerAlgorithm::kRRTConnect;
  /// The planner's extension step (rad, Euclidean in joint space), >= 0; 0: OMPL's default (a fifth
  /// of the diagonal of DB's joint box).
  double range = 0.0;
  /// 0: OMPL seeds itself (results vary). Otherwise every Plan() reseeds OMPL with this value and
  /// creates its planner afresh, so equal requests give equal paths (tests, benchmarks). Seeding is
  /// process-wide in OMPL: seeded Plan() calls are serialised across all planners, and are
  /// repeatable only while no unseeded planner runs at the same time.
  std::uint32_t seed = 0;
  /// MuJoCo model (URDF or MJCF) of DB, with any static obstacles (CollisionChecker); empty: DB's
  /// sim/db/db.urdf.
  std::string model_path;

  /// Throws std::invalid_argument naming the first invalid field and its value.
  void Validate() const;
};

/// The outcome of a request.
enum class PlanStatus {
  kSolved,        ///< path and trajectory are set
  kBadRequest,    ///< wrong size or non-finite joint angles
  kStartInvalid,  ///< the start is outside DB's limits or in collision
  kGoalInvalid,   ///< the goal is outside DB's limits or in collision
  kNoPathInTime,  ///< the search found no path within solve_time
};

/// "solved", "bad request", "start invalid", "goal invalid", "no path in time".
const char* PlanStatusName(PlanStatus status);

/// A plan, or why there is none.
struct PlanResult {
  PlanStatus status = PlanStatus::kBadRequest;
  /// Empty when solved; otherwise what failed, naming the joint and limit or the colliding bodies.
  std::string message;
  /// kStartInvalid / kGoalInvalid in collision: the offending shape pairs, deepest first.
  std::vector<ShapeContact> contacts;
  /// The piecewise-linear path (rad), start first, goal last (exactly the requested ends).
  std::vector<Eigen::VectorXd> path;
  /// The path timed under DB's (scaled) velocity and acceleration limits.
  JointTrajectory trajectory;
  /// The clearance (m) every checked state of the path keeps (options.margin or less, see there).
  double margin = 0.0;
  /// True when the straight line was free and no search ran.
  bool direct = false;
  /// Waypoints of the search's path before simplification (0 when direct).
  int raw_waypoints = 0;
  /// Wall-clock times (s): search, simplification, the whole call.
  double solve_seconds = 0.0;
  double simplify_seconds = 0.0;
  double total_seconds = 0.0;

  bool ok() const { return status == PlanStatus::kSolved; }
};

/// Plans collision-free, timed transitions between DB postures (file comment).
class TransitionPlanner {
 public:
  /// `db` gives the joint order and DB's position, velocity and acceleration limits (every joint
  /// needs positive velocity and acceleration limits). Throws std::invalid_argument for invalid
  /// options or limits (naming the field or joint), MujocoLoadError / ModelError for the model.
  explicit TransitionPlanner(const KinematicModel& db, PlannerOptions options = {});
  ~TransitionPlanner();
  TransitionPlanner(const TransitionPlanner&) = delete;
  TransitionPlanner& operator=(const TransitionPlanner&) = delete;

  /// A collision-free path from `q_start` to `q_goal` (rad, DB order) and its timing. Never
  /// throws for a bad request: the status and message say what is wrong.
  PlanResult Plan(const Eigen::VectorXd& q_start, const Eigen::VectorXd& q_goal);

  /// Empty when `q` is a valid posture (within limits, clear by `margin`, m); otherwise why not,
  /// naming the joint and limit or the bodies in contact.
  std::string Explain(const Eigen::VectorXd& q, double margin);
  /// Whether `q` is within DB's limits and clear by the planner's margin.
  bool IsValid(const Eigen::VectorXd& q);
  /// Whether the straight motion from `q_from` to `q_to` is valid at the planner's resolution and
  /// margin (both ends included), e.g. to decide whether a jump needs a plan.
  bool IsMotionValid(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to);

  int num_joints() const;
  const PlannerOptions& options() const;
  /// DB's position limits (rad), and the velocity (rad/s) and acceleration (rad/s^2) limits the
  /// timing uses (DB's, scaled by the options).
  const Eigen::VectorXd& lower_limit() const;
  const Eigen::VectorXd& upper_limit() const;
  const Eigen::VectorXd& velocity_limit() const;
  const Eigen::VectorXd& acceleration_limit() const;
  /// The planner's collision checker (its model, the excluded body pairs).
  CollisionChecker& checker();

  /// The implementation (OMPL stays out of this header).
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mimic
