#pragma once
/// The per-frame solve with ceres::TinySolver (ceres/tiny_solver.h): dense Levenberg-Marquardt whose
/// buffers are sized once, so a solve allocates nothing. TinySolver has no bounds; they are added
/// by projection:
///
/// * the function TinySolver sees is f(x) = residual(P(x)), P the projection onto the box, and
///   the Jacobian columns of coordinates outside the box are zero (f is flat there), so a coordinate
///   that steps out of the box stays where it left it for the rest of that run;
/// * a run starts with an active set: a coordinate on a bound whose steepest-descent direction
///   points out of the box is frozen (zero column) for the run;
/// * after a run the solution is projected and the active set recomputed there; if a coordinate
///   had left the box, or the active set changed (a frozen coordinate's gradient now points into
///   the box), the solve restarts from the projected point, at most IkOptions::max_bound_restarts
///   times. The cost never rises from one run to the next, since f(x) = residual(P(x)). At the end
///   the free coordinates are stationary and the gradient points out of the box at the active ones
///   (the bounded optimality conditions, tested in frame_solver_test.cc).
///
/// TinySolver needs the number of unknowns at compile time to avoid heap temporaries; it is built
/// for 6 + 22 unknowns (DB's 22 mocap joints, paper Table 1) and, padded, for up to 6 + 30.

#include <memory>

#include "core/ik/frame_solver.h"

namespace mimic {

/// Throws IkConfigError if the residual has more than 36 unknowns.
std::unique_ptr<FrameSolver> MakeTinyFrameSolver(MarkerResidual& residual, const IkOptions& options);

}  // namespace mimic
