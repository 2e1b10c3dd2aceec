#pragma once
/// The residual of the per-frame problem (paper Eq. 9) with its analytic Jacobian, over the
/// unknowns x = [r (3), d (3), theta_e (num_estimated)]: the root pose g(r, d) of the body frame B
/// in the world and the angles of the estimated joints (those motion capture drives, Joint::mocap,
/// in model order). Joints not estimated (wrists, eyes) are held at 0.
///
/// Residual rows (num_residuals = 3 * num_markers + num_estimated + num_linear_priors, fixed for the
/// model, so that the solvers' buffers never change size):
///   rows 3k..3k+2, k < number of markers used: sqrt(w_i) (h_i(x) - y_i) for the k-th used marker i
///     (h_i: Eq. 3; y_i: measured world position; w_i: the marker's weight);
///   the remaining 3 * num_markers rows: 0 (markers not used this frame);
///   row 3 * num_markers + e: s_e (theta_e - theta_prior_e), the weak prior of estimated joint e
///     (s_e = 0 unless the estimator sets it, see motion_estimator.h);
///   row 3 * num_markers + num_estimated + g: c_g . (x[u_g] - x_ref_g), a linear prior over three
///     unknowns u_g (the continuity prior of continuity_prior.h; c_g = 0 unless it is set).
/// Built once per model and marker list; SetMarkers, SetPrior and every evaluation allocate nothing.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/ik/ik_options.h"
#include "core/ik/ik_result.h"
#include "core/kinematics/forward_kinematics.h"

namespace mimic {

class MarkerResidual {
 public:
  /// `markers` (num_markers) are the model's marker points; `weights` (num_markers, or empty for
  /// all 1) the w_i; `bounds` selects the box of Eq. 10. The model must outlive this object.
  /// Throws IkConfigError for an empty marker list, a marker on a link the model does not have,
  /// more than 64 estimated joints or more than kIkMaxJoints joints. `num_linear_priors` rows of
  /// linear priors are reserved (SetLinearPrior).
  MarkerResidual(const KinematicModel& model, std::span<const BodyPoint> markers,
                 std::span<const double> weights, IkBounds bounds, int num_linear_priors = 0);

  const KinematicModel& model() const { return *model_; }
  int num_markers() const { return static_cast<int>(markers_.size()); }
  int num_estimated() const { return static_cast<int>(estimated_joint_.size()); }
  int num_unknowns() const { return 6 + num_estimated(); }
  int num_linear_priors() const { return static_cast<int>(linear_unknowns_.size()); }
  int num_residuals() const { return 3 * num_markers() + num_estimated() + num_linear_priors(); }
  const std::vector<BodyPoint>& markers() const { return markers_; }

  /// The model joint of estimated joint e, and the estimated index of a model joint (-1 if held).
  int EstimatedJoint(int e) const { return estimated_joint_[e]; }
  int EstimatedIndex(int joint) const { return estimated_index_[joint]; }
  /// Box bounds per unknown (num_unknowns); -inf / +inf for r and d.
  const std::vector<double>& lower() const { return lower_; }
  const std::vector<double>& upper() const { return upper_; }

  /// Sets the markers used this frame: `used` holds marker indices (each < num_markers, no repeats),
  /// `y_world` (3 x num_markers) their measured world positions (only the used columns are read).
  /// Also resets every prior and linear prior to 0 and updates observed().
  void SetMarkers(std::span<const int> used, const Eigen::Ref<const Eigen::Matrix3Xd>& y_world);
  /// The markers used this frame, in the order of the residual rows.
  std::span<const int> used() const { return {used_.data(), static_cast<size_t>(num_used_)}; }
  /// Whether some marker used this frame moves with estimated joint e.
  bool observed(int e) const { return (observed_ >> e) & 1u; }
  /// Sets the weak prior of estimated joint e: stiffness s_e (m/rad, 0 for none) toward theta_prior.
  void SetPrior(int e, double stiffness, double theta_prior);
  /// Sets linear prior row g (< num_linear_priors): c . (x[unknowns] - reference), c in m/rad.
  void SetLinearPrior(int g, const std::array<int, 3>& unknowns, const Eigen::Vector3d& c,
                      const Eigen::Vector3d& reference);

  /// Residuals (num_residuals) at x (num_unknowns) and, when `jacobian` is not null, their Jacobian:
  /// column-major, num_residuals rows, `jacobian_cols` >= num_unknowns columns, the columns beyond
  /// num_unknowns set to 0.
  void Evaluate(const double* x, double* residuals, double* jacobian, int jacobian_cols);
  /// 0.5 |residuals|^2 at x.
  double Cost(const double* x);
  /// |h_i(x) - y_i| (m, unweighted) for each used marker, in the order of used().
  void MarkerErrors(const double* x, std::span<double> errors);
  /// World positions (3 x num_markers) of all markers at x.
  void AllMarkerPositions(const double* x, Eigen::Ref<Eigen::Matrix3Xd> p_world);
  /// All joint angles of the model (num_joints) at x; held joints are 0.
  void JointAngles(const double* x, IkJointVector& theta) const;

 private:
  // theta_ and ws_ for configuration x
  void LoadConfiguration(const double* x);
  // linear prior row g at x
  double LinearPriorResidual(int g, const double* x) const;

  const KinematicModel* model_;
  std::vector<BodyPoint> markers_;        // (num_markers)
  std::vector<double> sqrt_weight_;       // (num_markers)
  std::vector<std::uint64_t> moved_by_;   // (num_markers) bit e: the marker moves with estimated joint e
  std::vector<int> estimated_joint_;      // (num_estimated)
  std::vector<int> estimated_index_;      // (num_joints)
  std::vector<double> lower_, upper_;     // (num_unknowns)

  // this frame
  int num_used_ = 0;
  std::vector<int> used_;                 // (num_markers) first num_used_ entries
  std::vector<BodyPoint> used_points_;    // (num_markers) first num_used_ entries
  Eigen::VectorXd y_used_;                // (3 num_markers) measured positions of the used markers
  Eigen::VectorXd row_weight_;            // (3 num_markers) sqrt(w) per row of the used markers
  Eigen::VectorXd prior_stiffness_;       // (num_estimated)
  Eigen::VectorXd prior_theta_;           // (num_estimated)
  std::vector<std::array<int, 3>> linear_unknowns_;  // (num_linear_priors)
  std::vector<Eigen::Vector3d> linear_c_;            // (num_linear_priors) 0: row off
  std::vector<Eigen::Vector3d> linear_reference_;    // (num_linear_priors)
  std::uint64_t observed_ = 0;

  // scratch
  Eigen::VectorXd theta_;                 // (num_joints)
  KinematicsWorkspace ws_;
  Eigen::VectorXd p_;                     // (3 num_markers)
  Eigen::MatrixXd J_all_;                 // (3 num_markers x 6 + num_joints) from PointsAndJacobian
};

}  // namespace mimic
