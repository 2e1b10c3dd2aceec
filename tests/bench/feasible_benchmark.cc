// The offline bound's cost (core/limits/feasible_trajectory.h): a whole clip of DB's 30 joints
// through the interior-point solver, for the bundled clip's size (64 s at 95.8 Hz) and an HDM05
// take's (5 min at 120 Hz), and one joint alone. The performer is a jerky random motion far outside
// DB's velocity and acceleration limits (the solver's hard case: many active rows), plus a plateau
// beyond a position limit. Run: build/tests/bench/feasible_benchmark (tools/mimic bench feasible).
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/limits/feasible_trajectory.h"

namespace mimic {
namespace {

struct Clip {
  std::vector<double> time;
  std::vector<Eigen::VectorXd> theta;
};

Clip RandomClip(const KinematicModel& db, int frames, double rate_hz) {
  const double dt = 1.0 / rate_hz;
  Clip c;
  c.time.resize(static_cast<size_t>(frames));
  c.theta.assign(static_cast<size_t>(frames), Eigen::VectorXd::Zero(db.num_joints()));
  std::mt19937 rng(11);
  std::normal_distribution<double> kick(0.0, 1.0);
  for (int i = 0; i < frames; ++i) c.time[static_cast<size_t>(i)] = i * dt;
  for (int j = 0; j < db.num_joints(); ++j) {
    const Joint& jt = db.joint(j);
    if (!jt.mocap) continue;
    const double mid = 0.5 * (jt.lower + jt.upper), range = jt.upper - jt.lower;
    double x = mid, v = 0.0;
    for (int i = 0; i < frames; ++i) {
      v = 0.97 * v - 20.0 * (x - mid) * dt + 1.5 * jt.acceleration * dt * kick(rng);
      x += v * dt;
      double p = x + 0.01 * kick(rng);
      if (i % 1000 < 50) p = jt.upper + 0.1 * range;  // beyond the upper limit for 50 frames
      c.theta[static_cast<size_t>(i)][j] = p;
    }
  }
  return c;
}

// A whole clip: state.range(0) frames at state.range(1) / 10 Hz.
void BM_WholeClip(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const Clip c = RandomClip(db, static_cast<int>(state.range(0)), static_cast<double>(state.range(1)) / 10.0);
  FeasibleOptions options;
  options.margin = 1e-4;
  double iterations = 0.0, rms = 0.0;
  for (auto _ : state) {
    const FeasibleTrajectory r = SolveFeasibleTrajectory(db, c.time, c.theta, options);
    iterations = 0.0;
    for (int j : r.mocap) iterations += r.joints[static_cast<size_t>(j)].iterations;
    iterations /= static_cast<double>(r.mocap.size());
    rms = r.rms;
    benchmark::DoNotOptimize(r.theta.data());
  }
  state.counters["frames"] = static_cast<double>(state.range(0));
  state.counters["ip_iterations_per_joint"] = iterations;
  state.counters["bound_rms_deg"] = rms * 180.0 / M_PI;
}
BENCHMARK(BM_WholeClip)->Args({6131, 958})->Args({36000, 1200})->Unit(benchmark::kMillisecond)->UseRealTime();

// One joint (l_shoulder_flex) of a 64 s clip.
void BM_OneJoint(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const Clip c = RandomClip(db, 6131, 95.8);
  const int j = db.JointIndex("l_shoulder_flex");
  std::vector<double> p(c.time.size());
  for (size_t i = 0; i < p.size(); ++i) p[i] = c.theta[i][j];
  for (auto _ : state) {
    const FeasibleJoint r = SolveFeasibleJoint(c.time, p, FeasibleLimits::Of(db.joint(j)));
    benchmark::DoNotOptimize(r.q.data());
    state.counters["ip_iterations"] = r.iterations;
  }
}
BENCHMARK(BM_OneJoint)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
