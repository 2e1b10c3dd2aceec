// Transition planning over 100 random start/goal pairs of valid DB postures (issue 8): success rate
// and whole-request planning time (checks, search, simplification, timing) p50 / p95 per OMPL
// planner, and the cost of one collision check. Run: build/tests/bench/planner_benchmark
// (tools/mimic bench planner). Figures are printed as a table and as benchmark counters.
//
// Two sets of 100 pairs, each posture uniform within DB's limits and valid (1 cm clearance):
//  * uniform: any such pair (most straight lines between them are free: no search runs);
//  * blocked: pairs whose straight line collides, so every request runs the search.
// Times are per request: wall clock (steady_clock, what a caller waits on this shared 2-core
// machine) and the planning thread's CPU time (what the request costs, free of other load).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "sim/planning/transition_planner.h"

namespace mimic {
namespace {

constexpr int kPairs = 100;
constexpr unsigned kPostureSeed = 2024;  // the random postures
constexpr std::uint32_t kPlannerSeed = 7;

struct Pair {
  Eigen::VectorXd start, goal;
};

// Uniform postures within DB's limits, kept when valid (limits and 1 cm clearance).
Eigen::VectorXd RandomValidPosture(TransitionPlanner& planner, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (;;) {
    Eigen::VectorXd q(planner.num_joints());
    for (int j = 0; j < q.size(); ++j)
      q[j] = planner.lower_limit()[j] + u(rng) * (planner.upper_limit()[j] - planner.lower_limit()[j]);
    if (planner.IsValid(q)) return q;
  }
}

enum class PairSet { kUniform, kBlocked };

std::vector<Pair> MakePairs(PairSet set) {
  TransitionPlanner planner(KinematicModel::Db());
  std::mt19937 rng(kPostureSeed + static_cast<unsigned>(set));
  std::vector<Pair> p;
  while (static_cast<int>(p.size()) < kPairs) {
    Pair pair;
    pair.start = RandomValidPosture(planner, rng);
    pair.goal = RandomValidPosture(planner, rng);
    if (set == PairSet::kBlocked && planner.IsMotionValid(pair.start, pair.goal)) continue;
    p.push_back(pair);
  }
  return p;
}

const std::vector<Pair>& Pairs(PairSet set) {
  static const std::vector<Pair> uniform = MakePairs(PairSet::kUniform);
  static const std::vector<Pair> blocked = MakePairs(PairSet::kBlocked);
  return set == PairSet::kUniform ? uniform : blocked;
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double x = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(x);
  const double f = x - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

void BM_PlanRandomPairs(benchmark::State& state, PlannerAlgorithm algorithm, PairSet set) {
  PlannerOptions options;
  options.algorithm = algorithm;
  options.seed = kPlannerSeed;
  TransitionPlanner planner(KinematicModel::Db(), options);
  const std::vector<Pair>& pairs = Pairs(set);
  std::vector<double> ms, cpu_ms;
  int solved = 0, direct = 0;
  double waypoints = 0.0, duration = 0.0, search_ms = 0.0, simplify_ms = 0.0;
  for (auto _ : state) {
    ms.clear();
    cpu_ms.clear();
    solved = direct = 0;
    waypoints = duration = search_ms = simplify_ms = 0.0;
    for (const Pair& pair : pairs) {
      const double cpu0 = ThreadCpuSeconds();
      const PlanResult r = planner.Plan(pair.start, pair.goal);
      cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu0));
      ms.push_back(1e3 * r.total_seconds);
      if (!r.ok()) continue;
      ++solved;
      direct += r.direct;
      waypoints += r.path.size();
      duration += r.trajectory.duration();
      search_ms += 1e3 * r.solve_seconds;
      simplify_ms += 1e3 * r.simplify_seconds;
    }
  }
  const double p50 = Percentile(ms, 0.50), p95 = Percentile(ms, 0.95), worst = Percentile(ms, 1.0);
  const double cpu50 = Percentile(cpu_ms, 0.50), cpu95 = Percentile(cpu_ms, 0.95);
  const double searched = std::max(1, solved - direct);
  state.counters["success_pct"] = 100.0 * solved / pairs.size();
  state.counters["direct_pct"] = 100.0 * direct / pairs.size();
  state.counters["p50_ms"] = p50;
  state.counters["p95_ms"] = p95;
  state.counters["max_ms"] = worst;
  state.counters["cpu_p50_ms"] = cpu50;
  state.counters["cpu_p95_ms"] = cpu95;
  std::printf(
      "%-7s %-10s %d pairs: solved %5.1f %%, straight line free %5.1f %% | per request wall p50 %6.2f ms p95 %6.2f ms "
      "max %7.2f ms, cpu p50 %6.2f ms p95 %6.2f ms | searched ones (mean): search %.2f ms, simplify %.2f ms | "
      "waypoints %.1f, duration %.2f s (mean)\n",
      set == PairSet::kUniform ? "uniform" : "blocked", PlannerAlgorithmName(algorithm), static_cast<int>(pairs.size()),
      100.0 * solved / pairs.size(), 100.0 * direct / pairs.size(), p50, p95, worst, cpu50, cpu95,
      search_ms / searched, simplify_ms / searched, waypoints / std::max(1, solved), duration / std::max(1, solved));
  std::fflush(stdout);
}

BENCHMARK_CAPTURE(BM_PlanRandomPairs, uniform/RRTConnect, PlannerAlgorithm::kRRTConnect, PairSet::kUniform)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, uniform/BiEST, PlannerAlgorithm::kBiEST, PairSet::kUniform)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, uniform/BKPIECE1, PlannerAlgorithm::kBKPIECE1, PairSet::kUniform)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, uniform/LBKPIECE1, PlannerAlgorithm::kLBKPIECE1, PairSet::kUniform)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, uniform/STRIDE, PlannerAlgorithm::kSTRIDE, PairSet::kUniform)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, blocked/RRTConnect, PlannerAlgorithm::kRRTConnect, PairSet::kBlocked)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, blocked/BiEST, PlannerAlgorithm::kBiEST, PairSet::kBlocked)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, blocked/BKPIECE1, PlannerAlgorithm::kBKPIECE1, PairSet::kBlocked)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, blocked/LBKPIECE1, PlannerAlgorithm::kLBKPIECE1, PairSet::kBlocked)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanRandomPairs, blocked/STRIDE, PlannerAlgorithm::kSTRIDE, PairSet::kBlocked)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// One collision check of a random valid posture (mj_kinematics + the checked shape pairs).
void BM_CollisionCheck(benchmark::State& state) {
  CollisionChecker checker(KinematicModel::Db());
  const std::vector<Pair>& pairs = Pairs(PairSet::kUniform);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(checker.IsFree(pairs[i % pairs.size()].start.data(), 0.01));
    ++i;
  }
}
BENCHMARK(BM_CollisionCheck)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
