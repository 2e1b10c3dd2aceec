#pragma once
/// The offline bound (DESIGN section 10): with the whole clip known, the trajectory nearest the
/// performer's that stays inside DB's position, velocity and acceleration limits. It is what DB could
/// do at best; a live limiter is judged by its ratio to it, and a recorded take can be played to DB
/// through it (mimic-feasible, then `--joints` playback).
///
/// Discretisation, per joint (the joints are independent), on the clip's own frame times
/// t_0 < t_1 < ... < t_{N-1} (any spacing; h_i = t_i - t_{i-1}), with p_i the performer's angle and
/// q_i the result (rad):
///
///   minimise   1/2 sum_{i=0}^{N-1} (q_i - p_i)^2
///   subject to lower <= q_i <= upper                          i = 0 .. N-1       (position)
///              |v_i| <= vmax,  v_i = (q_i - q_{i-1}) / h_i      i = 1 .. N-1       (velocity)
///              |a_i| <= amax,  a_i = (v_i - v_{i-1}) / h_i      i = 2 .. N-1       (acceleration)
///
/// These are the live limiter's own definitions (core/limits/joint_limiter.h): its velocity is the
/// difference of consecutive samples over their spacing, and each step changes it by at most
/// amax h_i, h_i that step's spacing. A free start leaves the velocity before frame 0 free; from
/// rest (FeasibleOptions::from_rest) it is v_0 = 0, which adds the acceleration row i = 1,
/// |q_1 - q_0| / h_1^2 <= amax: the limiter starts there at rest after its lead-in transition, so a
/// trajectory solved from rest plays through it without a ramp at the start. amax = 0 means no
/// acceleration limit (Joint::acceleration unknown), as in the limiter. A long interval is one
/// step like any other: the limits then bound the mean velocity over it and its change, as the
/// limiter does for spacings up to its timeout (beyond that the limiter holds and ramps).
///
/// The braking envelope (FeasibleOptions::braking). The live limiter also caps each step's velocity
/// so that DB could still stop before a position limit braking at amax in continuous time,
/// q_i + v_i^2 / (2 amax) <= upper for v_i > 0 (and the mirror at lower): stricter than the rows
/// above, which let a trajectory brake in discrete steps (up to v h / 2 closer). A trajectory at
/// its acceleration limit has no slack to catch up, so a deviation the limiter makes there persists.
/// With the option, the envelope is kept by K = 6 chords of v^2 / (2 amax) over [0, vmax], each a
/// linear row (an inner approximation: at most (vmax / K)^2 / (8 amax) stricter than the envelope):
///   braking      i = 1 .. N-1, k = 0 .. K-1, v_k = k vmax / K:
///                q_i + ((v_k + v_{k+1}) v_i - v_k v_{k+1}) / (2 amax) <= upper
///                -q_i + ((v_k + v_{k+1}) (-v_i) - v_k v_{k+1}) / (2 amax) <= -lower
///                (each row's other side is set where it is never reached)
/// The bound is without it (mimic-feasible adds it with --braking only): the envelope is the
/// limiter's, not DB's.
///
/// The constraint rows as the multipliers refer to them (rad; both sides of each are finite):
///   position     i = 0 .. N-1:  lower <= q_i <= upper
///   velocity     i = 1 .. N-1:  -vmax h_i <= q_i - q_{i-1} <= vmax h_i
///   acceleration i = 2 .. N-1:  -amax h_i^2 <= q_i - q_{i-1} - (h_i / h_{i-1}) (q_{i-1} - q_{i-2})
///                               <= amax h_i^2
///                (from rest, also i = 1: -amax h_1^2 <= q_1 - q_0 <= amax h_1^2)
/// With g_k(q) a row, l_k and u_k its sides and z_lower, z_upper >= 0 their multipliers, the
/// optimum satisfies the KKT conditions
///   q - p - sum_k (z_lower_k - z_upper_k) grad g_k = 0,
///   l_k <= g_k(q) <= u_k,   z_lower_k (g_k(q) - l_k) = 0,   z_upper_k (u_k - g_k(q)) = 0.
/// (The braking rows' multipliers refer to the rows as written above, both sides finite.)
///
/// Solver: a primal-dual interior-point method (Mehrotra's predictor-corrector) on the QP. The
/// Newton step reduces to (I + A^T W A) dq = r with W diagonal and A the rows above, a
/// pentadiagonal symmetric positive definite matrix, factorised by Eigen's sparse LDL^T in its
/// natural order (no fill outside the band): O(N) per iteration, a few dozen iterations to the
/// tolerance. Then a polish: with the rows the interior point ends on as equalities, the least
/// squares is solved exactly (q = p - A_S^T nu, with A_S A_S^T banded) and kept when it passes
/// the KKT conditions itself (inside every row within 1e-12 rad, multipliers of the right sign):
/// the optimum to rounding rather than to the interior point's tolerance, with the polish's own
/// primal-dual active-set corrections. The QP is strictly convex and always feasible (a constant
/// inside the position limits satisfies every row), so the optimum exists and is unique. An input that satisfies every row is
/// returned unchanged (it is its own nearest point). Speed: tests/bench/feasible_benchmark.cc.

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// One joint's limits (DB's: Joint::lower/upper/velocity/acceleration of KinematicModel::Db()).
struct FeasibleLimits {
  double lower = 0.0;         ///< rad
  double upper = 0.0;         ///< rad, >= lower
  double velocity = 0.0;      ///< rad/s, > 0
  double acceleration = 0.0;  ///< rad/s^2, >= 0; 0 = no acceleration limit

  static FeasibleLimits Of(const Joint& joint) {
    return {joint.lower, joint.upper, joint.velocity, joint.acceleration};
  }
  /// Throws std::invalid_argument naming the field for a value out of range.
  void Validate() const;
};

struct FeasibleOptions {
  bool from_rest = false;    ///< v_0 = 0: the velocity before frame 0 is zero (file comment)
  double margin = 0.0;       ///< fraction in [0, 0.1) by which the velocity and acceleration limits
                             ///< are tightened (e.g. to stay inside after a file's rounding)
  double tolerance = 1e-9;   ///< rad: largest stationarity, primal and complementarity residual at
                             ///< which the solver stops (in the rows' units above)
  int max_iterations = 200;  ///< interior-point iterations before giving up
  bool polish = true;        ///< polish the interior point's result (file comment)
  bool braking = false;      ///< also keep the live limiter's braking envelope before the position
                             ///< limits (file comment), so that the result plays through it unchanged

  /// Throws std::invalid_argument naming the field for a value out of range.
  void Validate() const;
};

/// The multipliers of one family of rows (file comment), one entry per row, both >= 0.
struct FeasibleMultipliers {
  std::vector<double> lower;  ///< of the row's lower side
  std::vector<double> upper;  ///< of the row's upper side
};

/// One joint's optimum.
struct FeasibleJoint {
  std::vector<double> q;  ///< rad, one per frame (N)
  /// Multipliers, per family: position N rows (frame i), velocity N-1 rows (frame i = 1 ..),
  /// acceleration N-2 rows (frames 2 ..) or, from rest, N-1 rows (frames 1 ..); none without an
  /// acceleration limit.
  /// With the braking envelope, braking 2 K (N-1) rows: for frame i = 1 .., chord k = 0 .. K-1,
  /// the upper limit's row then the lower limit's.
  FeasibleMultipliers position, velocity, acceleration, braking;
  /// Rows at one of their sides (within 1e-6 of the row's half-width), per family.
  int active_position = 0, active_velocity = 0, active_acceleration = 0, active_braking = 0;
  int iterations = 0;       ///< interior-point iterations (0: the input was feasible)
  bool polished = false;    ///< the exact solve on the active rows passed its KKT check (file comment)
  double rms = 0.0;         ///< rad, RMS of q - p over the frames
  double max = 0.0;         ///< rad, largest |q - p|
};

/// Thrown when the solver does not reach the tolerance within max_iterations.
class FeasibleSolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The optimum of one joint (file comment) for the frame times `time` (s, strictly increasing) and
/// the performer's angles `p` (rad, as many). Throws std::invalid_argument for empty or
/// mismatched inputs, a non-finite value, a time that does not increase, bad limits or options;
/// FeasibleSolveError when the solver does not converge.
FeasibleJoint SolveFeasibleJoint(std::span<const double> time, std::span<const double> p,
                                 const FeasibleLimits& limits, const FeasibleOptions& options = {});

/// The optimum of a whole clip for `db`'s joints.
struct FeasibleTrajectory {
  std::vector<Eigen::VectorXd> theta;  ///< rad, one vector of db.num_joints() angles per frame
  std::vector<FeasibleJoint> joints;   ///< per joint, in db's order (q is also in theta)
  std::vector<int> mocap;              ///< the mocap joints' indices (what the bound is over)
  double rms = 0.0;  ///< rad, RMS deviation over every mocap joint and frame (the bound)
  double max = 0.0;  ///< rad, largest deviation of a mocap joint
};

/// Solves every joint of `db` (its limits: Joint::lower/upper/velocity/acceleration) for the frame
/// times `time` (s) and the performer's angles `theta` (one vector of db.num_joints() angles per
/// frame, rad). Throws as SolveFeasibleJoint, the message naming the joint (and the frame for a
/// wrongly sized or non-finite entry).
FeasibleTrajectory SolveFeasibleTrajectory(const KinematicModel& db, std::span<const double> time,
                                           const std::vector<Eigen::VectorXd>& theta,
                                           const FeasibleOptions& options = {});

}  // namespace mimic
