#include "core/ik/tiny_frame_solver.h"

#include <algorithm>
#include <array>
#include <string>

#include <ceres/tiny_solver.h>

namespace mimic {
namespace {

// Unknowns of DB's structure: root pose and the 22 mocap joints; and room for all 30 joints.
constexpr int kTableOneUnknowns = 6 + 22;
constexpr int kMaxUnknowns = 6 + 30;

template <int N>
class TinyFrameSolver final : public FrameSolver {
 public:
  TinyFrameSolver(MarkerResidual& residual, const IkOptions& options)
      : residual_(residual),
        num_unknowns_(residual.num_unknowns()),
        relative_function_tolerance_(options.function_tolerance),
        max_restarts_(options.max_bound_restarts),
        function_{this},
        r_(Eigen::VectorXd::Zero(residual.num_residuals())),
        J_(Eigen::Matrix<double, Eigen::Dynamic, N>::Zero(residual.num_residuals(), N)) {
    // padding unknowns (beyond num_unknowns) are pinned to 0
    lower_.setZero();
    upper_.setZero();
    for (int i = 0; i < num_unknowns_; ++i) {
      lower_[i] = residual.lower()[i];
      upper_[i] = residual.upper()[i];
    }
    frozen_.fill(false);
    solver_.options.max_num_iterations = options.max_iterations;
    solver_.options.parameter_tolerance = options.parameter_tolerance;

    // TinySolver sizes its buffers on its first Solve: do it now, on the residual as constructed
    // (no marker used, no prior: cost 0, it returns at once), so that no frame allocates.
    Parameters x = Parameters::Zero();
    solver_.Solve(function_, &x);
  }

  FrameSolveSummary Solve(double* x_inout) override {
    Parameters x = Parameters::Zero();
    for (int i = 0; i < num_unknowns_; ++i) x[i] = std::clamp(x_inout[i], lower_[i], upper_[i]);

    FrameSolveSummary out;
    std::array<bool, N> frozen_before{};
    bool left_box = false;
    for (int run = 0;; ++run) {
      // active set at the start point; converged if it is the one the last run ended with
      const double cost0 = StartRun(x);
      if (run > 0 && !left_box && frozen_ == frozen_before) break;
      // TinySolver stops when 2 |cost change| falls below function_tolerance, an absolute value;
      // relative to the cost at convergence, estimated by the previous solve's final cost (frames
      // alike in noise), capped by this start's cost. With no estimate (0) the step size decides.
      solver_.options.function_tolerance = 2.0 * relative_function_tolerance_ * std::min(reference_cost_, cost0);
      const auto& summary = solver_.Solve(function_, &x);
      out.iterations += summary.iterations;
      out.final_cost = summary.final_cost;

      // project; a coordinate that left the box, or a frozen one, calls for another run
      left_box = false;
      bool any_frozen = false;
      for (int i = 0; i < num_unknowns_; ++i) {
        if (x[i] < lower_[i] || x[i] > upper_[i]) {
          left_box = true;
          x[i] = std::clamp(x[i], lower_[i], upper_[i]);
        }
        any_frozen |= frozen_[i];
      }
      frozen_before = frozen_;
      if ((!left_box && !any_frozen) || run == max_restarts_) break;
    }
    for (int i = 0; i < num_unknowns_; ++i) x_inout[i] = x[i];
    reference_cost_ = out.final_cost;
    return out;
  }

 private:
  struct Function {
    using Scalar = double;
    enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = N };
    TinyFrameSolver* self;
    int NumResiduals() const { return self->residual_.num_residuals(); }
    bool operator()(const double* x, double* residuals, double* jacobian) const {
      return self->EvaluateProjected(x, residuals, jacobian);
    }
  };
  using Solver = ceres::TinySolver<Function>;
  using Parameters = typename Solver::Parameters;

  // f(x) = residual(P(x)); zero Jacobian columns for coordinates outside the box or frozen
  bool EvaluateProjected(const double* x, double* residuals, double* jacobian) {
    Parameters xp;
    for (int i = 0; i < N; ++i) xp[i] = std::clamp(x[i], lower_[i], upper_[i]);
    residual_.Evaluate(xp.data(), residuals, jacobian, N);
    if (jacobian != nullptr) {
      const int rows = residual_.num_residuals();
      for (int i = 0; i < num_unknowns_; ++i) {
        if (frozen_[i] || x[i] != xp[i]) std::fill_n(jacobian + static_cast<size_t>(i) * rows, rows, 0.0);
      }
    }
    return true;
  }

  // Freezes the coordinates on a bound that steepest descent would push out of the box; returns
  // the cost at x.
  double StartRun(const Parameters& x) {
    frozen_.fill(false);
    bool on_bound = false;
    for (int i = 0; i < num_unknowns_; ++i) on_bound |= (x[i] == lower_[i] || x[i] == upper_[i]);
    if (!on_bound) return residual_.Cost(x.data());

    residual_.Evaluate(x.data(), r_.data(), J_.data(), N);
    const Eigen::Matrix<double, N, 1> g = J_.transpose() * r_;  // gradient of 0.5 |r|^2
    for (int i = 0; i < num_unknowns_; ++i) {
      frozen_[i] = (x[i] == lower_[i] && g[i] > 0.0) || (x[i] == upper_[i] && g[i] < 0.0);
    }
    return 0.5 * r_.squaredNorm();
  }

  MarkerResidual& residual_;
  const int num_unknowns_;
  const double relative_function_tolerance_;
  const int max_restarts_;
  double reference_cost_ = 0.0;  // final cost of the previous solve
  Function function_;
  Parameters lower_, upper_;
  std::array<bool, N> frozen_{};
  Solver solver_;
  Eigen::VectorXd r_;                            // (num_residuals) for the active set
  Eigen::Matrix<double, Eigen::Dynamic, N> J_;   // (num_residuals x N) for the active set
};

}  // namespace

std::unique_ptr<FrameSolver> MakeTinyFrameSolver(MarkerResidual& residual, const IkOptions& options) {
  if (residual.num_unknowns() == kTableOneUnknowns) {
    return std::make_unique<TinyFrameSolver<kTableOneUnknowns>>(residual, options);
  }
  if (residual.num_unknowns() <= kMaxUnknowns) {
    return std::make_unique<TinyFrameSolver<kMaxUnknowns>>(residual, options);
  }
  throw IkConfigError("TinySolver backend: " + std::to_string(residual.num_unknowns()) +
                      " unknowns; at most " + std::to_string(kMaxUnknowns) + " are supported");
}

}  // namespace mimic
