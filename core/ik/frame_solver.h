#pragma once
/// The bound-constrained nonlinear least-squares solve of one frame (paper Eq. 9-10), behind one
/// interface so that the two candidates, ceres::TinySolver and ceres::Solve, run the same problem.
/// Both are built once for a MarkerResidual and reused for every frame.

#include <memory>

#include "core/ik/ik_options.h"
#include "core/ik/marker_residual.h"

namespace mimic {

struct FrameSolveSummary {
  int iterations = 0;       ///< Levenberg-Marquardt iterations (steps tried, accepted or not)
  double final_cost = 0.0;  ///< 0.5 |residual|^2 at the solution (m^2)
};

class FrameSolver {
 public:
  virtual ~FrameSolver() = default;
  /// Minimises 0.5 |residual(x)|^2 subject to residual.lower() <= x <= residual.upper(), starting
  /// from x (num_unknowns; projected onto the box first) and overwriting it with the solution,
  /// which always lies in the box.
  virtual FrameSolveSummary Solve(double* x) = 0;
};

/// The solver `options.solver` names, for `residual` (which must outlive it).
std::unique_ptr<FrameSolver> MakeFrameSolver(MarkerResidual& residual, const IkOptions& options);

}  // namespace mimic
