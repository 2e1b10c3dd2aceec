#pragma once
/// The per-frame solve with ceres::Solve: one CostFunction over the analytic Jacobian of
/// MarkerResidual, one parameter block x = [r, d, theta_e], the problem built once with the bounds
/// of Eq. 10 set by SetParameterLowerBound / SetParameterUpperBound. ceres::Solve rebuilds its
/// program, evaluator and linear solver on every call and allocates inside (see DESIGN section 4).

#include <memory>

#include <ceres/ceres.h>

#include "core/ik/frame_solver.h"

namespace mimic {

/// Eq. 9 as a ceres::CostFunction: num_residuals() = residual.num_residuals(), one parameter block
/// of residual.num_unknowns(). Jacobians are the analytic ones of the kinematics core.
class MarkerCostFunction final : public ceres::CostFunction {
 public:
  explicit MarkerCostFunction(MarkerResidual& residual);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  MarkerResidual* residual_;
  mutable Eigen::MatrixXd J_;  // (num_residuals x num_unknowns) column-major scratch
};

std::unique_ptr<FrameSolver> MakeCeresFrameSolver(MarkerResidual& residual, const IkOptions& options);

}  // namespace mimic
