#include "core/ik/marker_residual.h"

#include <cmath>
#include <limits>
#include <string>

namespace mimic {

MarkerResidual::MarkerResidual(const KinematicModel& model, std::span<const BodyPoint> markers,
                               std::span<const double> weights, IkBounds bounds, int num_linear_priors)
    : model_(&model),
      markers_(markers.begin(), markers.end()),
      estimated_index_(model.num_joints(), -1),
      ws_(model) {
  if (markers_.empty()) throw IkConfigError("MarkerResidual: the marker list is empty");
  if (model.num_joints() > kIkMaxJoints) {
    throw IkConfigError("MarkerResidual: the model has " + std::to_string(model.num_joints()) +
                        " joints; at most " + std::to_string(kIkMaxJoints) + " are supported");
  }
  if (!weights.empty() && weights.size() != markers_.size()) {
    throw IkConfigError("MarkerResidual: " + std::to_string(weights.size()) + " weights for " +
                        std::to_string(markers_.size()) + " markers");
  }
  for (size_t i = 0; i < markers_.size(); ++i) {
    if (markers_[i].link < 0 || markers_[i].link >= model.num_links()) {
      throw IkConfigError("MarkerResidual: marker " + std::to_string(i) + " is on link " +
                          std::to_string(markers_[i].link) + ", which the model does not have");
    }
  }

  // estimated joints and their bounds (Eq. 10)
  constexpr double kInf = std::numeric_limits<double>::infinity();
  lower_.assign(6, -kInf);
  upper_.assign(6, kInf);
  for (int j = 0; j < model.num_joints(); ++j) {
    const Joint& joint = model.joint(j);
    if (!joint.mocap) continue;
    estimated_index_[j] = static_cast<int>(estimated_joint_.size());
    estimated_joint_.push_back(j);
    lower_.push_back(bounds == IkBounds::kHuman ? joint.human_lower : joint.lower);
    upper_.push_back(bounds == IkBounds::kHuman ? joint.human_upper : joint.upper);
  }
  if (num_estimated() > 64) throw IkConfigError("MarkerResidual: more than 64 estimated joints");

  // which estimated joints move each marker
  const int m = num_markers();
  sqrt_weight_.resize(m);
  moved_by_.assign(m, 0);
  for (int i = 0; i < m; ++i) {
    sqrt_weight_[i] = weights.empty() ? 1.0 : std::sqrt(weights[i]);
    for (const ChainStep& s : model.PathToLink(markers_[i].link)) {
      const int e = estimated_index_[s.joint];
      if (e >= 0) moved_by_[i] |= std::uint64_t{1} << e;
    }
  }

  // per-frame buffers, sized once
  used_.assign(m, 0);
  used_points_.assign(m, BodyPoint{});
  y_used_ = Eigen::VectorXd::Zero(3 * m);
  row_weight_ = Eigen::VectorXd::Zero(3 * m);
  prior_stiffness_ = Eigen::VectorXd::Zero(num_estimated());
  prior_theta_ = Eigen::VectorXd::Zero(num_estimated());
  if (num_linear_priors < 0) throw IkConfigError("MarkerResidual: a negative number of linear priors");
  linear_unknowns_.assign(num_linear_priors, {0, 0, 0});
  linear_c_.assign(num_linear_priors, Eigen::Vector3d::Zero());
  linear_reference_.assign(num_linear_priors, Eigen::Vector3d::Zero());
  theta_ = Eigen::VectorXd::Zero(model.num_joints());
  p_ = Eigen::VectorXd::Zero(3 * m);
  J_all_ = Eigen::MatrixXd::Zero(3 * m, 6 + model.num_joints());
}

void MarkerResidual::SetMarkers(std::span<const int> used, const Eigen::Ref<const Eigen::Matrix3Xd>& y_world) {
  num_used_ = static_cast<int>(used.size());
  observed_ = 0;
  for (int k = 0; k < num_used_; ++k) {
    const int i = used[k];
    used_[k] = i;
    used_points_[k] = markers_[i];
    y_used_.segment<3>(3 * k) = y_world.col(i);
    row_weight_.segment<3>(3 * k).setConstant(sqrt_weight_[i]);
    observed_ |= moved_by_[i];
  }
  prior_stiffness_.setZero();
  for (Eigen::Vector3d& c : linear_c_) c.setZero();
}

void MarkerResidual::SetPrior(int e, double stiffness, double theta_prior) {
  prior_stiffness_[e] = stiffness;
  prior_theta_[e] = theta_prior;
}

void MarkerResidual::SetLinearPrior(int g, const std::array<int, 3>& unknowns, const Eigen::Vector3d& c,
                                    const Eigen::Vector3d& reference) {
  linear_unknowns_[g] = unknowns;
  linear_c_[g] = c;
  linear_reference_[g] = reference;
}

double MarkerResidual::LinearPriorResidual(int g, const double* x) const {
  const std::array<int, 3>& u = linear_unknowns_[g];
  const Eigen::Vector3d& c = linear_c_[g];
  const Eigen::Vector3d& ref = linear_reference_[g];
  return c[0] * (x[u[0]] - ref[0]) + c[1] * (x[u[1]] - ref[1]) + c[2] * (x[u[2]] - ref[2]);
}

void MarkerResidual::LoadConfiguration(const double* x) {
  for (int e = 0; e < num_estimated(); ++e) theta_[estimated_joint_[e]] = x[6 + e];
  UpdateKinematics(*model_, Eigen::Vector3d(x[0], x[1], x[2]), Eigen::Vector3d(x[3], x[4], x[5]), theta_, ws_);
}

void MarkerResidual::Evaluate(const double* x, double* residuals, double* jacobian, int jacobian_cols) {
  LoadConfiguration(x);
  const int m = num_markers();
  const int ne = num_estimated();
  const int rows_used = 3 * num_used_;
  const std::span<const BodyPoint> points(used_points_.data(), static_cast<size_t>(num_used_));

  // model marker positions, with the Jacobian of Eq. 3 w.r.t. r, d and all joint angles
  if (jacobian != nullptr) {
    PointsAndJacobian(*model_, ws_, points, p_.head(rows_used), J_all_.topRows(rows_used),
                      {.r = 0, .d = 3, .theta = 6});
  } else {
    for (int k = 0; k < num_used_; ++k) p_.segment<3>(3 * k) = PointInWorld(ws_, points[k]);
  }

  // weighted marker residuals, zero rows for markers not used, prior rows
  Eigen::Map<Eigen::VectorXd> res(residuals, num_residuals());
  res.head(rows_used) = row_weight_.head(rows_used).cwiseProduct(p_.head(rows_used) - y_used_.head(rows_used));
  res.segment(rows_used, 3 * m - rows_used).setZero();
  const Eigen::Map<const Eigen::VectorXd> theta_e(x + 6, ne);
  res.segment(3 * m, ne) = prior_stiffness_.cwiseProduct(theta_e - prior_theta_);
  const int nl = num_linear_priors();
  for (int g = 0; g < nl; ++g) res[3 * m + ne + g] = LinearPriorResidual(g, x);
  if (jacobian == nullptr) return;

  // Jacobian: root pose columns, then the estimated joints' columns, then the prior diagonal
  Eigen::Map<Eigen::MatrixXd> J(jacobian, num_residuals(), jacobian_cols);
  J.setZero();
  for (int c = 0; c < 6; ++c) {
    J.col(c).head(rows_used) = row_weight_.head(rows_used).cwiseProduct(J_all_.col(c).head(rows_used));
  }
  for (int e = 0; e < ne; ++e) {
    J.col(6 + e).head(rows_used) =
        row_weight_.head(rows_used).cwiseProduct(J_all_.col(6 + estimated_joint_[e]).head(rows_used));
    J(3 * m + e, 6 + e) = prior_stiffness_[e];
  }
  for (int g = 0; g < nl; ++g) {
    for (int a = 0; a < 3; ++a) J(3 * m + ne + g, linear_unknowns_[g][a]) += linear_c_[g][a];
  }
}

double MarkerResidual::Cost(const double* x) {
  LoadConfiguration(x);
  double sum = 0.0;
  for (int k = 0; k < num_used_; ++k) {
    const double w = row_weight_[3 * k];
    sum += w * w * (PointInWorld(ws_, used_points_[k]) - y_used_.segment<3>(3 * k)).squaredNorm();
  }
  for (int e = 0; e < num_estimated(); ++e) {
    const double r = prior_stiffness_[e] * (x[6 + e] - prior_theta_[e]);
    sum += r * r;
  }
  for (int g = 0; g < num_linear_priors(); ++g) {
    const double r = LinearPriorResidual(g, x);
    sum += r * r;
  }
  return 0.5 * sum;
}

void MarkerResidual::MarkerErrors(const double* x, std::span<double> errors) {
  LoadConfiguration(x);
  for (int k = 0; k < num_used_; ++k) {
    errors[k] = (PointInWorld(ws_, used_points_[k]) - y_used_.segment<3>(3 * k)).norm();
  }
}

void MarkerResidual::AllMarkerPositions(const double* x, Eigen::Ref<Eigen::Matrix3Xd> p_world) {
  LoadConfiguration(x);
  for (int i = 0; i < num_markers(); ++i) p_world.col(i) = PointInWorld(ws_, markers_[i]);
}

void MarkerResidual::JointAngles(const double* x, IkJointVector& theta) const {
  theta.setZero(model_->num_joints());
  for (int e = 0; e < num_estimated(); ++e) theta[estimated_joint_[e]] = x[6 + e];
}

}  // namespace mimic
