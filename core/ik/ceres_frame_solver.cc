#include "core/ik/ceres_frame_solver.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mimic {

MarkerCostFunction::MarkerCostFunction(MarkerResidual& residual)
    : residual_(&residual), J_(residual.num_residuals(), residual.num_unknowns()) {
  set_num_residuals(residual.num_residuals());
  mutable_parameter_block_sizes()->push_back(residual.num_unknowns());
}

bool MarkerCostFunction::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
  residual_->Evaluate(parameters[0], residuals, want_jacobian ? J_.data() : nullptr,
                      residual_->num_unknowns());
  if (want_jacobian) {
    // Ceres wants the block row-major
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        jacobians[0], J_.rows(), J_.cols()) = J_;
  }
  return true;
}

namespace {

class CeresFrameSolver final : public FrameSolver {
 public:
  CeresFrameSolver(MarkerResidual& residual, const IkOptions& options)
      : residual_(residual), cost_(residual), x_(residual.num_unknowns(), 0.0), problem_(ProblemOptions()) {
    problem_.AddResidualBlock(&cost_, nullptr, x_.data());
    for (int i = 0; i < residual.num_unknowns(); ++i) {
      if (std::isfinite(residual.lower()[i])) problem_.SetParameterLowerBound(x_.data(), i, residual.lower()[i]);
      if (std::isfinite(residual.upper()[i])) problem_.SetParameterUpperBound(x_.data(), i, residual.upper()[i]);
    }
    options_.minimizer_type = ceres::TRUST_REGION;
    options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options_.linear_solver_type = ceres::DENSE_QR;
    options_.max_num_iterations = options.max_iterations;
    options_.function_tolerance = options.function_tolerance;
    options_.parameter_tolerance = options.parameter_tolerance;
    options_.num_threads = 1;
    options_.logging_type = ceres::SILENT;
    options_.minimizer_progress_to_stdout = false;
  }

  FrameSolveSummary Solve(double* x) override {
    // Ceres needs a feasible start
    for (int i = 0; i < residual_.num_unknowns(); ++i) {
      x_[i] = std::clamp(x[i], residual_.lower()[i], residual_.upper()[i]);
    }
    ceres::Solve(options_, &problem_, &summary_);
    std::copy(x_.begin(), x_.end(), x);
    return {summary_.num_successful_steps + summary_.num_unsuccessful_steps, summary_.final_cost};
  }

 private:
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options o;
    o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }

  MarkerResidual& residual_;
  MarkerCostFunction cost_;
  std::vector<double> x_;
  ceres::Problem problem_;
  ceres::Solver::Options options_;
  ceres::Solver::Summary summary_;
};

}  // namespace

std::unique_ptr<FrameSolver> MakeCeresFrameSolver(MarkerResidual& residual, const IkOptions& options) {
  return std::make_unique<CeresFrameSolver>(residual, options);
}

}  // namespace mimic
