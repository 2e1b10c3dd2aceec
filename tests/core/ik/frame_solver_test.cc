#include "core/ik/frame_solver.h"

#include <vector>

#include <gtest/gtest.h>

#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

using ik_test::kDeg;

constexpr double kExact = 1e-7;               // rad or m: noise-free frame solved from a perturbed start
constexpr double kSolversAgree = 1e-5;        // rad or m: TinySolver and Ceres on the same problem
constexpr double kPerturbation = 5.0 * kDeg;  // start this far from the truth, in every joint

class FrameSolverTest : public ::testing::TestWithParam<IkSolver> {
 protected:
  // A frame of a trial, the problem set up on it, and its true unknowns.
  struct Problem {
    std::unique_ptr<MarkerResidual> residual;
    std::vector<double> x_true;
  };
  Problem Make(const ik_test::TrialOptions& o, int k, IkBounds bounds) const {
    const ik_test::Trial trial = ik_test::MakeTrial(model_, o);
    Problem p;
    p.residual = std::make_unique<MarkerResidual>(model_, trial.markers, std::span<const double>{}, bounds);
    std::vector<int> used;
    for (int i = 0; i < p.residual->num_markers(); ++i) {
      if (trial.frames[k].col(i).allFinite()) used.push_back(i);
    }
    p.residual->SetMarkers(used, trial.frames[k]);
    p.x_true.assign(p.residual->num_unknowns(), 0.0);
    for (int c = 0; c < 3; ++c) {
      p.x_true[c] = trial.r[k][c];
      p.x_true[3 + c] = trial.d[k][c];
    }
    for (int e = 0; e < p.residual->num_estimated(); ++e) {
      p.x_true[6 + e] = trial.theta[k][p.residual->EstimatedJoint(e)];
    }
    return p;
  }

  std::vector<double> Perturbed(const Problem& p) const {
    std::vector<double> x = p.x_true;
    for (size_t u = 0; u < x.size(); ++u) x[u] += (u % 2 ? 1.0 : -1.0) * (u < 6 ? 0.02 : kPerturbation);
    return x;
  }

  static ik_test::TrialOptions NoiseFree(int frames) {
    ik_test::TrialOptions o;
    o.num_frames = frames;
    o.noise = 0.0;
    o.occlusion = 0.0;
    return o;
  }

  const KinematicModel model_ = KinematicModel::Db();
};

TEST_P(FrameSolverTest, SolvesANoiseFreeFrameFromAPerturbedStart) {
  for (int k : {30, 400}) {
    Problem p = Make(NoiseFree(k + 1), k, IkBounds::kHuman);
    IkOptions options;
    options.solver = GetParam();
    const std::unique_ptr<FrameSolver> solver = MakeFrameSolver(*p.residual, options);
    std::vector<double> x = Perturbed(p);
    const FrameSolveSummary s = solver->Solve(x.data());
    EXPECT_GT(s.iterations, 0);
    for (size_t u = 0; u < x.size(); ++u) {
      EXPECT_NEAR(x[u], p.x_true[u], kExact) << "frame " << k << " unknown " << u;
    }
  }
}

TEST_P(FrameSolverTest, DbBoundsHoldForAMotionBeyondThem) {
  ik_test::TrialOptions o = NoiseFree(600);
  o.exceed_db_limits = 25 * kDeg;
  IkOptions options;
  options.solver = GetParam();
  int frames_at_a_bound = 0;
  for (int k = 0; k < 600; k += 60) {
    Problem p = Make(o, k, IkBounds::kDb);
    const std::unique_ptr<FrameSolver> solver = MakeFrameSolver(*p.residual, options);
    std::vector<double> x = p.x_true;  // start at the truth, outside DB's limits in some joints
    solver->Solve(x.data());
    bool at_bound = false;
    for (int e = 0; e < p.residual->num_estimated(); ++e) {
      const Joint& j = model_.joint(p.residual->EstimatedJoint(e));
      EXPECT_GE(x[6 + e], j.lower) << j.name << " frame " << k;
      EXPECT_LE(x[6 + e], j.upper) << j.name << " frame " << k;
      at_bound |= (x[6 + e] == j.lower || x[6 + e] == j.upper);
    }
    frames_at_a_bound += at_bound;
  }
  EXPECT_GT(frames_at_a_bound, 5);  // the motion does press against DB's limits
}

// Frames of a noisy, occluded trial set up on `residual`, each with a start 2 deg and 1 cm off.
struct ComparisonFrames {
  ik_test::Trial trial;
  std::vector<std::vector<int>> used;
  std::vector<std::vector<double>> start;
};
ComparisonFrames MakeComparisonFrames(const KinematicModel& model, const ik_test::TrialOptions& o,
                                      const MarkerResidual& residual) {
  ComparisonFrames f{ik_test::MakeTrial(model, o), {}, {}};
  for (int k = 0; k < f.trial.num_frames(); k += 50) {
    std::vector<int> used;
    for (int i = 0; i < residual.num_markers(); ++i) {
      if (f.trial.frames[k].col(i).allFinite()) used.push_back(i);
    }
    std::vector<double> start(residual.num_unknowns(), 0.0);
    for (int c = 0; c < 3; ++c) {
      start[c] = f.trial.r[k][c];
      start[3 + c] = f.trial.d[k][c] + 0.01;
    }
    for (int e = 0; e < residual.num_estimated(); ++e) {
      start[6 + e] = f.trial.theta[k][residual.EstimatedJoint(e)] + 2 * kDeg;
    }
    f.used.push_back(used);
    f.start.push_back(start);
  }
  return f;
}

TEST(FrameSolverComparisonTest, TinySolverAndCeresAgreeWhereNoBoundIsActive) {
  const KinematicModel model = KinematicModel::Db();
  ik_test::TrialOptions o;
  o.num_frames = 500;
  o.margin = 10 * kDeg;  // well inside the human limits
  const std::vector<BodyPoint> markers = ik_test::MakeMarkers(model);
  MarkerResidual residual(model, markers, {}, IkBounds::kHuman);
  const ComparisonFrames f = MakeComparisonFrames(model, o, residual);
  IkOptions tiny_options, ceres_options;
  tiny_options.solver = IkSolver::kTiny;
  ceres_options.solver = IkSolver::kCeres;
  tiny_options.function_tolerance = ceres_options.function_tolerance = 1e-10;  // compare minimisers
  const std::unique_ptr<FrameSolver> tiny = MakeFrameSolver(residual, tiny_options);
  const std::unique_ptr<FrameSolver> ceres = MakeFrameSolver(residual, ceres_options);
  for (size_t k = 0; k < f.used.size(); ++k) {
    residual.SetMarkers(f.used[k], f.trial.frames[50 * k]);
    std::vector<double> a = f.start[k], b = f.start[k];
    tiny->Solve(a.data());
    ceres->Solve(b.data());
    for (size_t u = 0; u < a.size(); ++u) {
      EXPECT_NEAR(a[u], b[u], kSolversAgree) << "frame " << 50 * k << " unknown " << u;
    }
  }
}

TEST(FrameSolverComparisonTest, TinySolverMeetsTheBoundedOptimalityConditions) {
  // DB's limits and a motion beyond them: bounds are active. At a solution of the bounded problem
  // the gradient g of the cost vanishes in the free coordinates and points into the box at the
  // active ones (KKT). ceres::Solve projects its unconstrained step and can stop short of this
  // point; TinySolver's projected active-set scheme must reach it and so cost no more.
  const KinematicModel model = KinematicModel::Db();
  ik_test::TrialOptions o;
  o.num_frames = 500;
  o.exceed_db_limits = 20 * kDeg;
  const std::vector<BodyPoint> markers = ik_test::MakeMarkers(model);
  MarkerResidual residual(model, markers, {}, IkBounds::kDb);
  const ComparisonFrames f = MakeComparisonFrames(model, o, residual);
  IkOptions tiny_options, ceres_options;
  tiny_options.solver = IkSolver::kTiny;
  ceres_options.solver = IkSolver::kCeres;
  tiny_options.function_tolerance = ceres_options.function_tolerance = 1e-10;  // compare minimisers
  const std::unique_ptr<FrameSolver> tiny = MakeFrameSolver(residual, tiny_options);
  const std::unique_ptr<FrameSolver> ceres = MakeFrameSolver(residual, ceres_options);
  constexpr double kStationary = 1e-5;    // free-coordinate gradient relative to the start's
  constexpr double kCostSlack = 1e-9;     // relative
  int active_bounds = 0;
  for (size_t k = 0; k < f.used.size(); ++k) {
    residual.SetMarkers(f.used[k], f.trial.frames[50 * k]);
    const int R = residual.num_residuals(), N = residual.num_unknowns();
    Eigen::VectorXd r(R);
    Eigen::MatrixXd J(R, N);
    std::vector<double> start = f.start[k];
    for (int u = 6; u < N; ++u) start[u] = std::clamp(start[u], residual.lower()[u], residual.upper()[u]);
    residual.Evaluate(start.data(), r.data(), J.data(), N);
    const double g0 = (J.transpose() * r).cwiseAbs().maxCoeff();

    std::vector<double> a = f.start[k], b = f.start[k];
    const FrameSolveSummary sa = tiny->Solve(a.data());
    const FrameSolveSummary sb = ceres->Solve(b.data());
    EXPECT_NEAR(sa.final_cost, residual.Cost(a.data()), kCostSlack * sa.final_cost);
    EXPECT_LE(sa.final_cost, sb.final_cost * (1 + kCostSlack)) << "frame " << 50 * k;

    residual.Evaluate(a.data(), r.data(), J.data(), N);
    const Eigen::VectorXd g = J.transpose() * r;
    for (int u = 0; u < N; ++u) {
      const bool at_lower = a[u] == residual.lower()[u], at_upper = a[u] == residual.upper()[u];
      active_bounds += at_lower || at_upper;
      if (at_lower) {
        EXPECT_GT(g[u], -kStationary * g0) << "frame " << 50 * k << " unknown " << u;
      } else if (at_upper) {
        EXPECT_LT(g[u], kStationary * g0) << "frame " << 50 * k << " unknown " << u;
      } else {
        EXPECT_LT(std::abs(g[u]), kStationary * g0) << "frame " << 50 * k << " unknown " << u;
      }
    }
  }
  EXPECT_GT(active_bounds, 10);
}

TEST(FrameSolverComparisonTest, AStartOutsideTheBoundsIsProjected) {
  const KinematicModel model = KinematicModel::Db();
  const std::vector<BodyPoint> markers = ik_test::MakeMarkers(model);
  MarkerResidual residual(model, markers, {}, IkBounds::kHuman);
  // no marker used, no prior: the cost is 0 everywhere, so the solver only projects the start
  residual.SetMarkers({}, Eigen::Matrix3Xd::Zero(3, residual.num_markers()));
  for (IkSolver kind : {IkSolver::kTiny, IkSolver::kCeres}) {
    IkOptions options;
    options.solver = kind;
    const std::unique_ptr<FrameSolver> solver = MakeFrameSolver(residual, options);
    std::vector<double> x(residual.num_unknowns(), 10.0);
    solver->Solve(x.data());
    for (int u = 0; u < 6; ++u) EXPECT_EQ(x[u], 10.0) << "root pose is unbounded";
    for (int u = 6; u < residual.num_unknowns(); ++u) EXPECT_EQ(x[u], residual.upper()[u]) << u;
  }
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, FrameSolverTest, ::testing::Values(IkSolver::kTiny, IkSolver::kCeres),
                         [](const auto& info) { return info.param == IkSolver::kTiny ? "Tiny" : "Ceres"; });

}  // namespace
}  // namespace mimic
