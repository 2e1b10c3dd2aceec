#pragma once
/// Continuity at the singular joints of DB's structure (DESIGN section 10).
///
/// A 3-axis joint between two body parts (DB's shoulders, neck and waist; every axis parallel to a
/// body axis at zero configuration) turns the distal part by R = R_1(s_1 theta_1) R_2(s_2 theta_2)
/// R_3(s_3 theta_3), its angular velocity in the proximal part is A(theta) theta_dot with the axis
/// matrix A = [s_1 n_1, s_2 n_2, s_3 n_3] (the current unit axes), and the joint is in gimbal lock
/// where A is singular: the first and third axes align (DB's shoulder at 90 deg abduction, the
/// T-pose: flexion and rotation turn the arm about the same line). Near the lock, angle changes
/// along A's weakest right-singular vector v move no marker, and the markers alone cannot choose
/// between the angle sets that give nearly the same posture: noise and the solver's path choose,
/// and the estimate jumps (a flip, flip_detector.h).
///
/// The prior: the weighted least squares of Eq. 9 gets, per such joint, the residual row
///   s (v . (theta - theta_ref)),  s^2 = gain * K * (epsilon^2 - sigma^2) for sigma < epsilon, else 0,
/// with sigma the smallest singular value of A and v its right-singular vector, both at theta_ref
/// (the previous frame's angles), epsilon = IkOptions::singularity_conditioning, gain =
/// IkOptions::singularity_damping, and K = sum |p0_i - c|^2 over the frame's markers beyond the
/// joint (their squared distances from the joint centre c, m^2). A rotation of the joint by
/// v moves those markers by about sigma |p0_i - c| each: the markers' curvature of Eq. 9 along v is
/// about K sigma^2, and with the prior it stays at K epsilon^2 however near the lock (gain 1):
/// the variable damping of damped-least-squares IK near singularities (Nakamura and Hanafusa 1986),
/// applied to the one direction the markers do not see, and released smoothly as the joint leaves
/// the lock. Of the near-equivalent solutions the solve takes the one nearest the previous frame;
/// far from the lock (sigma >= epsilon) the problem is the paper's Eq. 9-10 unchanged. For DB's
/// shoulder sigma = sqrt(1 - |sin abd|): 0.2 is 73.7 deg (or 106.3 deg) of abduction.
///
/// Letting go of a held lag. Under the prior, each frame keeps the share h = s^2 / (s^2 + K sigma^2)
/// of the distance along v between the previous frame's split and the one the markers alone would
/// take (K sigma^2: the markers' curvature along v), h_sigma = gain (epsilon^2 - sigma^2) /
/// (gain (epsilon^2 - sigma^2) + sigma^2) near the lock. Held there while the arm moves along v (or
/// the torso turns against it), the estimate's split falls behind; when the arm then leaves the lock
/// in a few frames, h_sigma drops to 0 and the whole lag would be let go in one frame: a flip.
/// So the hold may only fade in time: h = max(h_sigma, h_previous exp(-dt / release_time)),
/// h_previous that of the last accepted frame (Accept), dt the time since it, and where the carried
/// share is the larger the row's weight is s^2 = K sigma^2 h / (1 - h). A lag is then let go at most
/// by the share 1 - h per frame, over about release_time. Only a joint that was held (near its lock
/// within the last few release times) is affected: away from the locks the problem is unchanged.
///
/// The re-initialiser (Section 6, pose_initializer.h) splits the angles of a locked joint
/// arbitrarily; NearestBranch re-splits them, and chooses between the two Euler solutions, nearest
/// the previous frame, so that a re-initialisation does not flip either.
///
/// Built once per MarkerResidual; Apply, Accept and NearestBranch allocate nothing.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/ik/body_axis_ik.h"
#include "core/ik/marker_residual.h"

namespace mimic {

/// A 3-axis joint between two body parts: its joints in the model, proximal first.
struct ThreeAxisJoint {
  std::array<int, 3> joints{};  ///< model joint indices
};

/// The 3-axis joints of `model` whose three joints are all estimated (Joint::mocap) and lie between
/// two body-part links with no body part in between (DB: waist, neck, both shoulders).
std::vector<ThreeAxisJoint> FindThreeAxisJoints(const KinematicModel& model);

class ContinuityPrior {
 public:
  /// `residual` must have been built with one linear prior row per entry of `joints` (in order),
  /// and must outlive this object. Throws IkConfigError if it has not.
  /// `gain` >= 0 (0: no prior), `conditioning` epsilon in (0, 1).
  ContinuityPrior(MarkerResidual& residual, const std::vector<ThreeAxisJoint>& joints, double gain,
                  double conditioning);

  /// Sets every joint's prior row toward the angles of `x_reference` (num_unknowns), weighted by
  /// the conditioning there (0 far from the lock), the markers used this frame and the hold carried
  /// from the last accepted frame: `carry` in [0, 1], exp(-dt / release_time), is the share of that
  /// frame's hold h kept (0: none, the hold follows the conditioning alone). Call after
  /// MarkerResidual::SetMarkers; calling it again in the same frame recomputes the same frame's
  /// holds. Returns how many joints got a prior.
  int Apply(const double* x_reference, double carry = 0.0);

  /// The frame solved with the last Apply is accepted: its holds become the previous frame's.
  void Accept();

  /// Forgets the holds: the next frame carries none.
  void Reset();

  /// Joint g's hold h of the last Apply (in [0, 1)).
  double hold(int g) const { return hold_[g]; }

  /// For each 3-axis joint, replaces its angles in x (num_unknowns) by the solution of the same
  /// rotation nearest those of `x_reference` (SolveBodyAxisJoints with a reference); within the
  /// prior's reach of the lock (sigma < epsilon) the first and third angles are re-split nearest
  /// the reference, for the solve to refine.
  void NearestBranch(const double* x_reference, double* x);

  /// Smallest singular value sigma of joint g's axis matrix at the angles of x, and (if not null)
  /// its right-singular vector v (joint space, unit).
  double Conditioning(int g, const double* x, Eigen::Vector3d* v = nullptr) const;

  int num_joints() const { return static_cast<int>(groups_.size()); }

 private:
  struct Group {
    std::array<int, 3> unknowns{};           // indices in x
    std::array<BodyAxisJoint, 3> axes{};     // body axis, sign, bounds per joint
    std::vector<double> r2;                  // (num_markers) |p0_i - c|^2 for markers beyond it, else 0
  };

  MarkerResidual* residual_;
  std::vector<Group> groups_;
  double gain_ = 0.0;
  double conditioning_ = 0.0;
  double lock_cosine_ = 0.0;  // |cos| of the middle angle at sigma = epsilon
  std::vector<double> hold_;           // (num_joints) this frame's hold h
  std::vector<double> hold_accepted_;  // (num_joints) the hold of the last accepted frame
};

}  // namespace mimic
