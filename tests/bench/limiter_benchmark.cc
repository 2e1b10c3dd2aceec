// The limiter's per-frame cost: LimiterCore::Step (limits, the planned tracker, the collision
// guard's checks) per pose, p50 / p99 / max per step as counters. Streams:
//  * smooth: every mocap joint inside DB's limits (the exact landing, two collision checks);
//  * saturating: every mocap joint beyond DB's velocity and acceleration limits (the planned
//    tracker on every joint), with the left forearm swung into the thigh (the guard brakes);
//  * clip: the joint CSV in $MIMIC_LIMITER_CLIP (e.g. the bundled dance through mimic-convert, as
//    tests/bench/limiter_offline.sh makes it), when set.
// Each live without and with the collision guard, and with preview 0.1 s and the guard; the first of
// each is the default live path (mimic-limiter as tools/launch.sh starts it: horizon 0.25 s, no
// preview, no guard); plan_iterations is the tracker's budget (0: by the mode, see
// JointLimiterConfig::plan_iterations), given on the clip at other values for its cost. Run: build/tests/bench/limiter_benchmark (tools/mimic bench limiter).
// Per step: p50_us / p99_us / max_us are wall clock (steady_clock) on whatever load the machine has
// (with more runnable threads than cores, p99 and max measure the scheduler); cpu_p50_us /
// cpu_p99_us are the step's own CPU time (CLOCK_THREAD_CPUTIME_ID, which a preemption does not
// advance; each reading costs a system call, about 0.3 us, included). Instruction counts, which no
// load changes: valgrind --tool=callgrind --toggle-collect='mimic::nodes::LimiterCore::Step*'.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <time.h>
#include <vector>

#include <benchmark/benchmark.h>

#include "nodes/limiter_core.h"
#include "sim/planning/joint_clip.h"

namespace mimic::nodes {
namespace {

namespace msg = mimic_msgs::msg;

constexpr double kRate = 95.8;  // the bundled clip's frame rate

std::vector<std::vector<double>> Stream(const KinematicModel& db, bool saturating, int frames) {
  std::vector<std::vector<double>> out(frames, std::vector<double>(db.num_joints(), 0.0));
  const int flex = db.JointIndex("l_shoulder_flex"), abd = db.JointIndex("l_shoulder_abd");
  const int elbow = db.JointIndex("l_elbow"), hip = db.JointIndex("l_hip_flex");
  for (int k = 0; k < frames; ++k) {
    const double t = k / kRate;
    for (int j = 0; j < db.num_joints(); ++j) {
      const Joint& jt = db.joint(j);
      if (!jt.mocap) continue;
      const double mid = 0.5 * (jt.lower + jt.upper), range = jt.upper - jt.lower;
      const double w = saturating ? 9.0 + 0.3 * j : 0.8 + 0.03 * j;  // rad/s
      out[k][j] = mid + (saturating ? 0.45 : 0.2) * range * std::sin(w * t);
    }
    if (saturating) {
      const double s = 0.5 - 0.5 * std::cos(2 * M_PI * t / 3.0);
      out[k][flex] = 0.25 * s;
      out[k][abd] = -0.30 * s;
      out[k][elbow] = 0.9 * s;
      out[k][hip] = 1.2 * s;
    }
  }
  return out;
}

void Run(benchmark::State& state, const std::vector<std::vector<double>>& stream, double rate) {
  const KinematicModel db = KinematicModel::Db();
  LimiterCoreConfig config;
  config.start_from_plant = true;
  config.limiter.preview = static_cast<double>(state.range(0)) * 1e-3;
  config.collision_guard = state.range(1) != 0;
  config.limiter.plan_iterations = static_cast<int>(state.range(2));
  config.limiter.nominal_period = 1.0 / rate;
  LimiterCore core(db, config);
  msg::PlantState plant;
  plant.num_joints(static_cast<uint32_t>(db.num_joints()));
  std::copy(stream.front().begin(), stream.front().end(), plant.reference().begin());
  core.OnPlantState(plant);
  std::vector<msg::BodyPose> poses(stream.size());
  const auto period_ns = static_cast<int64_t>(1e9 / rate);
  for (size_t k = 0; k < stream.size(); ++k) {
    poses[k].seq(k);  // a loop of the stream is a restarted upstream (seq back to 0): tracked on
    poses[k].source_seq(k);
    poses[k].num_joints(static_cast<uint32_t>(db.num_joints()));
    std::copy(stream[k].begin(), stream[k].end(), poses[k].joint_angles().begin());
    poses[k].status(msg::POSE_OK);
  }
  std::vector<double> us, cpu_us;
  us.reserve(1 << 20);
  cpu_us.reserve(1 << 20);
  auto thread_cpu_ns = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  msg::JointCommand out;
  int64_t t = 1'000'000'000;
  size_t k = 0;
  for (auto _ : state) {
    msg::BodyPose& p = poses[k];
    t += period_ns;
    p.stamps().capture_ns(t);
    const int64_t cpu_a = thread_cpu_ns();
    const auto a = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(core.Step(t, &p, out));
    const auto b = std::chrono::steady_clock::now();
    const int64_t cpu_b = thread_cpu_ns();
    us.push_back(std::chrono::duration<double, std::micro>(b - a).count());
    cpu_us.push_back(static_cast<double>(cpu_b - cpu_a) * 1e-3);
    k = (k + 1) % poses.size();
  }
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["max_us"] = us.back();
  std::sort(cpu_us.begin(), cpu_us.end());
  state.counters["cpu_p50_us"] = cpu_us[cpu_us.size() / 2];
  state.counters["cpu_p99_us"] = cpu_us[std::min(cpu_us.size() - 1, cpu_us.size() * 99 / 100)];
  state.counters["guard"] = static_cast<double>(core.guard_interventions());
  state.counters["planned_steps"] = static_cast<double>(core.limiter().planned_steps());
}

void BM_LimiterStepSmooth(benchmark::State& state) {
  static const auto stream = Stream(KinematicModel::Db(), false, 2000);
  Run(state, stream, kRate);
}
void BM_LimiterStepSaturating(benchmark::State& state) {
  static const auto stream = Stream(KinematicModel::Db(), true, 2000);
  Run(state, stream, kRate);
}
void BM_LimiterStepClip(benchmark::State& state) {
  const char* path = std::getenv("MIMIC_LIMITER_CLIP");
  if (!path || !*path) {
    state.SkipWithError("set MIMIC_LIMITER_CLIP to a joint CSV (tests/bench/limiter_offline.sh makes one)");
    return;
  }
  static const JointClip clip = ReadJointClipCsv(path, KinematicModel::Db());
  static std::vector<std::vector<double>> stream;
  if (stream.empty()) {
    for (const Eigen::VectorXd& q : clip.theta) stream.emplace_back(q.data(), q.data() + q.size());
  }
  Run(state, stream, clip.rate_hz());
}

BENCHMARK(BM_LimiterStepSmooth)->ArgNames({"preview_ms", "guard", "plan_iterations"})->Args({0, 0, 0})->Args({0, 1, 0})->Args({100, 1, 0})->Iterations(20000);
BENCHMARK(BM_LimiterStepSaturating)->ArgNames({"preview_ms", "guard", "plan_iterations"})->Args({0, 0, 0})->Args({0, 1, 0})->Args({100, 1, 0})->Iterations(20000);
BENCHMARK(BM_LimiterStepClip)
    ->ArgNames({"preview_ms", "guard", "plan_iterations"})
    ->Args({0, 0, 0})->Args({0, 0, 3})->Args({0, 0, 4})->Args({0, 1, 0})->Args({100, 0, 0})->Args({100, 1, 0})
    ->Iterations(20000);

}  // namespace
}  // namespace mimic::nodes

BENCHMARK_MAIN();
