// Per-frame motion estimation (core/ik): the warm-started solve of paper Eq. 9-10 on a synthetic
// expressive trial (DB's model, 46 markers, 120 Hz, 0.2 mm noise, 5 % occlusion), for both
// solvers, and the cold start (Section 6 initialiser + solve).
//
// Counters: median_us / p99_us are percentiles of the per-frame solve time IkResult::solve_time
// (wall time of Estimate(), which includes any preemption on a busy machine); cpu_median_us /
// cpu_p99_us the same for the thread's CPU time per Estimate() (CLOCK_THREAD_CPUTIME_ID);
// iter_median / iter_mean the solver iterations per frame, beside the paper's 7 / 10 (lsqnonlin,
// Fig. 5); resid_median_mm the median over frames of the per-frame median marker residual,
// resid_rms_mm the RMS over all frames of the per-frame RMS residual (what the solvers minimise);
// joint_rms_deg the joint-angle error over the mocap joints (meaningless for the DB-limit runs,
// whose truth lies outside the bounds).
//
//   ik_benchmark --benchmark_repetitions=3
//   chrt -f 10 ik_benchmark     (SCHED_FIFO, as a real-time node runs: the p99 without preemption)

#include <algorithm>
#include <cmath>
#include <vector>

#include <time.h>

#include <benchmark/benchmark.h>

#include "core/ik/motion_estimator.h"
#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

struct Data {
  KinematicModel model = KinematicModel::Db();
  ik_test::Trial trial = ik_test::MakeTrial(model, [] {
    ik_test::TrialOptions o;
    o.num_frames = 3600;  // 30 s
    return o;
  }());
};

const Data& GetData() {
  static const Data data;
  return data;
}

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Per-frame series of a run.
struct Series {
  std::vector<double> wall, cpu, iterations, residual;
  double residual_sq = 0.0;
  double joint_sq = 0.0;
  long joint_n = 0;
  Series() {
    for (auto* v : {&wall, &cpu, &iterations, &residual}) v->reserve(1 << 20);
  }
  void Add(const KinematicModel& model, const Eigen::VectorXd& truth, const IkResult& r, double cpu_seconds) {
    wall.push_back(r.solve_time);
    cpu.push_back(cpu_seconds);
    iterations.push_back(r.iterations);
    residual.push_back(r.median_residual);
    residual_sq += r.rms_residual * r.rms_residual;
    for (int j = 0; j < model.num_joints(); ++j) {
      if (!model.joint(j).mocap) continue;
      joint_sq += (r.theta[j] - truth[j]) * (r.theta[j] - truth[j]);
      ++joint_n;
    }
  }
};

double Percentile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void Report(benchmark::State& state, const Series& s) {
  double mean_iterations = 0.0;
  for (double i : s.iterations) mean_iterations += i;
  state.counters["median_us"] = 1e6 * Percentile(s.wall, 0.5);
  state.counters["p99_us"] = 1e6 * Percentile(s.wall, 0.99);
  state.counters["cpu_median_us"] = 1e6 * Percentile(s.cpu, 0.5);
  state.counters["cpu_p99_us"] = 1e6 * Percentile(s.cpu, 0.99);
  state.counters["iter_median"] = Percentile(s.iterations, 0.5);
  state.counters["iter_mean"] = mean_iterations / static_cast<double>(s.iterations.size());
  state.counters["resid_median_mm"] = 1e3 * Percentile(s.residual, 0.5);
  state.counters["resid_rms_mm"] = 1e3 * std::sqrt(s.residual_sq / static_cast<double>(s.residual.size()));
  state.counters["joint_rms_deg"] = std::sqrt(s.joint_sq / static_cast<double>(s.joint_n)) * 180.0 / M_PI;
}

// Warm-started frames, in order; at the end of the trial the estimator starts over (untimed).
void BM_WarmStartedFrame(benchmark::State& state, IkSolver solver, IkBounds bounds) {
  const Data& d = GetData();
  const ik_test::Trial& trial = d.trial;
  IkOptions options;
  options.solver = solver;
  options.bounds = bounds;
  MotionEstimator est(d.model, trial.markers, options);
  auto info = [&](int k) { return IkFrameInfo{.frame = k, .time = trial.time(k)}; };
  est.Estimate(info(0), trial.frames[0]);

  Series series;
  int k = 1;
  for (auto _ : state) {
    if (k == trial.num_frames()) {
      state.PauseTiming();
      est.Reset();
      est.Estimate(info(0), trial.frames[0]);
      k = 1;
      state.ResumeTiming();
    }
    const double cpu0 = ThreadCpuSeconds();
    const IkResult& r = est.Estimate(info(k), trial.frames[k]);
    const double cpu = ThreadCpuSeconds() - cpu0;
    benchmark::DoNotOptimize(r.theta.data());
    series.Add(d.model, trial.theta[k], r, cpu);
    ++k;
  }
  Report(state, series);
}

// A first frame every time: initialiser, then the solve.
void BM_ColdStartFrame(benchmark::State& state, IkSolver solver) {
  const Data& d = GetData();
  const ik_test::Trial& trial = d.trial;
  IkOptions options;
  options.solver = solver;
  MotionEstimator est(d.model, trial.markers, options);
  Series series;
  int k = 0;
  for (auto _ : state) {
    est.Reset();
    const double cpu0 = ThreadCpuSeconds();
    const IkResult& r = est.Estimate(IkFrameInfo{.frame = k, .time = trial.time(k)}, trial.frames[k]);
    const double cpu = ThreadCpuSeconds() - cpu0;
    benchmark::DoNotOptimize(r.theta.data());
    series.Add(d.model, trial.theta[k], r, cpu);
    k = (k + 37) % trial.num_frames();
  }
  Report(state, series);
}

BENCHMARK_CAPTURE(BM_WarmStartedFrame, tiny_human_limits, IkSolver::kTiny, IkBounds::kHuman)
    ->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_WarmStartedFrame, ceres_human_limits, IkSolver::kCeres, IkBounds::kHuman)
    ->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_WarmStartedFrame, tiny_db_limits, IkSolver::kTiny, IkBounds::kDb)
    ->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_WarmStartedFrame, ceres_db_limits, IkSolver::kCeres, IkBounds::kDb)
    ->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_ColdStartFrame, tiny, IkSolver::kTiny)->Unit(benchmark::kMicrosecond)->MinTime(1.0);
BENCHMARK_CAPTURE(BM_ColdStartFrame, ceres, IkSolver::kCeres)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
