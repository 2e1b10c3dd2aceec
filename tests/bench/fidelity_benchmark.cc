// The cost of the fidelity figures: LiveFidelity per robot sample (420 Hz on the dashboard: every
// sample is interpolated at every grid lag) and View(), and the offline CompareJointSeries of 60 s.
// DB's 22 mocap joints, lags 0-300 ms by 1 ms.
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/fidelity/fidelity.h"
#include "core/fidelity/live_fidelity.h"

namespace mimic {
namespace {

double Angle(int j, double t) { return 0.5 * std::sin(2 * M_PI * (0.3 + 0.05 * j) * t + j); }

void BM_LiveFidelityPerRobotSample(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const std::vector<int> joints = MocapJoints(db);
  LiveFidelity live(joints, db.num_joints());
  std::vector<double> q(db.num_joints());
  int64_t t = 0;
  int64_t next_performer = 0;
  constexpr int64_t kTick = 1'000'000'000 / 420, kFrame = 1'000'000'000 / 96;
  for (auto _ : state) {
    t += kTick;
    while (next_performer <= t) {  // the performer a frame at a time, as it arrives
      for (int j = 0; j < db.num_joints(); ++j) q[j] = Angle(j, next_performer * 1e-9);
      live.AddPerformer(next_performer, q);
      next_performer += kFrame;
    }
    for (int j = 0; j < db.num_joints(); ++j) q[j] = Angle(j, (t - 30'000'000) * 1e-9);
    live.AddRobot(t, q);
  }
  benchmark::DoNotOptimize(live.View());
  state.SetLabel(std::to_string(live.num_lags()) + " lags x " + std::to_string(joints.size()) + " joints");
}
BENCHMARK(BM_LiveFidelityPerRobotSample);

void BM_LiveFidelityView(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const std::vector<int> joints = MocapJoints(db);
  LiveFidelity live(joints, db.num_joints());
  std::vector<double> q(db.num_joints());
  for (int64_t t = 0; t < 12'000'000'000; t += 2'380'952) {  // 12 s: a full window
    for (int j = 0; j < db.num_joints(); ++j) q[j] = Angle(j, t * 1e-9);
    if (t % 4 == 0) live.AddPerformer(t, q);
    live.AddRobot(t, q);
  }
  for (auto _ : state) benchmark::DoNotOptimize(live.View());
}
BENCHMARK(BM_LiveFidelityView);

void BM_CompareJointSeries60s(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  JointSeriesBuilder performer(db.num_joints()), robot(db.num_joints());
  std::vector<double> q(db.num_joints());
  for (int64_t t = 0; t < 60'000'000'000; t += 10'416'667) {
    for (int j = 0; j < db.num_joints(); ++j) q[j] = Angle(j, t * 1e-9);
    performer.Add(t, q);
  }
  for (int64_t t = 0; t < 60'000'000'000; t += 2'380'952) {
    for (int j = 0; j < db.num_joints(); ++j) q[j] = Angle(j, t * 1e-9 - 0.03);
    robot.Add(t, q);
  }
  const JointSeries p = performer.Build(), r = robot.Build();
  for (auto _ : state) benchmark::DoNotOptimize(CompareJointSeries(db, p, r, MocapJoints(db)));
}
BENCHMARK(BM_CompareJointSeries60s)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
