// Forward kinematics plus the full Jacobian (r, d, theta, axis locations) of 40 markers spread over
// all 15 body parts of DB.
#include <random>

#include <benchmark/benchmark.h>

#include "core/kinematics/forward_kinematics.h"

namespace mimic {
namespace {

std::vector<BodyPoint> FortyMarkers(const KinematicModel& m) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  std::vector<BodyPoint> pts;
  for (int k = 0; k < 40; ++k) {
    const int link = m.PartLink(static_cast<BodyPart>(k % kNumBodyParts));
    pts.push_back({link, m.link(link).X_B_link0 * Eigen::Vector3d(u(rng), u(rng), u(rng))});
  }
  return pts;
}

void BM_FkAndFullJacobian40Markers(benchmark::State& state) {
  const KinematicModel model = KinematicModel::Db();
  const std::vector<BodyPoint> pts = FortyMarkers(model);
  const int nj = model.num_joints();
  KinematicsWorkspace ws(model);
  Eigen::VectorXd p(3 * pts.size());
  Eigen::MatrixXd J(3 * pts.size(), 6 + 3 * nj);
  const JacobianLayout layout{.r = 0, .d = 3, .theta = 6, .axis = 6 + nj};
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(nj, 0.2);
  const Eigen::Vector3d r(0.1, -0.2, 0.3), d(0.0, 0.0, 1.0);
  for (auto _ : state) {
    theta[0] += 1e-9;  // a new configuration each time
    UpdateKinematics(model, r, d, theta, ws);
    PointsAndJacobian(model, ws, pts, p, J, layout);
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_FkAndFullJacobian40Markers)->Unit(benchmark::kMicrosecond);

void BM_FkAndPoseJacobian40Markers(benchmark::State& state) {
  // the IK's per-iteration work: r, d and theta columns only
  const KinematicModel model = KinematicModel::Db();
  const std::vector<BodyPoint> pts = FortyMarkers(model);
  const int nj = model.num_joints();
  KinematicsWorkspace ws(model);
  Eigen::VectorXd p(3 * pts.size());
  Eigen::MatrixXd J(3 * pts.size(), 6 + nj);
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(nj, 0.2);
  const Eigen::Vector3d r(0.1, -0.2, 0.3), d(0.0, 0.0, 1.0);
  for (auto _ : state) {
    theta[0] += 1e-9;
    UpdateKinematics(model, r, d, theta, ws);
    PointsAndJacobian(model, ws, pts, p, J, {.r = 0, .d = 3, .theta = 6});
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_FkAndPoseJacobian40Markers)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
