#include "core/ik/frame_solver.h"

#include "core/ik/ceres_frame_solver.h"
#include "core/ik/tiny_frame_solver.h"

namespace mimic {

std::unique_ptr<FrameSolver> MakeFrameSolver(MarkerResidual& residual, const IkOptions& options) {
  switch (options.solver) {
    case IkSolver::kCeres: return MakeCeresFrameSolver(residual, options);
    case IkSolver::kTiny: break;
  }
  return MakeTinyFrameSolver(residual, options);
}

}  // namespace mimic
