// Whole-body calibration (Sections 3-4).
//
// BM_CalibrateWholeBody2000Frames/<threads>: a random performer (seed 1: asymmetric, axes off
// their link origins, markers 3-6 cm off the bone) with a 2,000-frame full-range ROM trial (120 Hz,
// shoulders to 180 deg flexion and abduction, 0.2 mm noise, 5 % burst occlusion). Target: <= 1 s
// on one thread. Counter cpu_s: the process CPU time of the calibration (all threads), the figure
// to read on a shared machine.
//
// BM_SeedSweep/<noise um>/<seeds>: accuracy over random performers at 120 Hz, a 20 s full-range
// ROM and a 10 s free motion; prints a line per seed and the worst seed, and reports the worst
// axis error and joint RMS as counters. Run it with
//   build/tests/bench/calibration_benchmark --benchmark_filter=SeedSweep
#include <cmath>
#include <cstdio>
#include <ctime>

#include <benchmark/benchmark.h>

#include "core/calibration/calibrate.h"
#include "core/convert/convert.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kDeg = M_PI / 180.0;

CalibrationOptions WholeStand(const SyntheticSession& s, int threads) {
  CalibrationOptions o;
  o.zero_first = 0;
  o.zero_last = s.zero.markers.num_frames() - 1;
  o.axes.num_threads = threads;
  return o;
}

void BM_CalibrateWholeBody2000Frames(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  SyntheticSessionOptions so;
  so.seed = 1;
  so.rom_seconds = 2000 / 120.0;
  so.free_seconds = 0.0;
  const SyntheticSession s = MakeSyntheticSession(db, so);
  const LabelledMarkers lm = LabelsFromModel(s.truth, s.rom.markers, "LSHO", "RSHO");
  const CalibrationOptions o = WholeStand(s, static_cast<int>(state.range(0)));
  PerformerModel model;
  double cpu = 0.0;
  for (auto _ : state) {
    // process CPU time (all threads): on a loaded machine wall time says more about the others
    const std::clock_t c0 = std::clock();
    model = Calibrate(db, s.zero.markers, lm, s.rom.markers, lm, o);
    cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    benchmark::DoNotOptimize(model.markers.data());
  }
  state.counters["cpu_s"] = cpu;
  state.counters["frames"] = s.rom.markers.num_frames();
  double worst = 0.0;
  for (int j = 0; j < db.num_joints(); ++j) {
    if (db.joint(j).mocap) worst = std::max(worst, (model.kinematics.joint(j).q_B - s.truth.kinematics.joint(j).q_B).norm());
  }
  state.counters["worst_axis_mm"] = worst * 1e3;
  for (const auto& [name, c] : model.chains) {
    state.counters["iter_" + name] = c.iterations;
    state.counters["restarts_" + name] = c.restarts;
  }
}
BENCHMARK(BM_CalibrateWholeBody2000Frames)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

void BM_SeedSweep(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const double noise = state.range(0) * 1e-6;
  const int seeds = static_cast<int>(state.range(1));
  double worst_axis = 0.0, worst_joint = 0.0, worst_chain = 0.0;
  int worst_axis_seed = 0, worst_joint_seed = 0, not_converged = 0, restarted = 0;
  for (auto _ : state) {
    for (int seed = 1; seed <= seeds; ++seed) {
      SyntheticSessionOptions so;
      so.seed = seed;
      so.noise_sigma = noise;
      const SyntheticSession s = MakeSyntheticSession(db, so);
      const LabelledMarkers lm = LabelsFromModel(s.truth, s.rom.markers, "LSHO", "RSHO");
      const PerformerModel est = Calibrate(db, s.zero.markers, lm, s.rom.markers, lm, WholeStand(s, 2));
      double axis = 0.0;
      std::string joint;
      for (int j = 0; j < db.num_joints(); ++j) {
        if (!db.joint(j).mocap) continue;
        const double d = (est.kinematics.joint(j).q_B - s.truth.kinematics.joint(j).q_B).norm();
        if (d > axis) axis = d, joint = db.joint(j).name;
      }
      double chain = 0.0;
      std::string verdicts;
      for (const auto& [name, c] : est.chains) {
        chain = std::max(chain, c.rms_residual);
        not_converged += c.convergence == ChainConvergence::kNotConverged;
        restarted += c.convergence == ChainConvergence::kRestarted;
        if (c.convergence != ChainConvergence::kConverged) verdicts += " " + name + ": " + ChainConvergenceName(c.convergence);
      }
      const ConvertedTrial c = ConvertTrial(est, s.free.markers, ModelColumns(est, s.free.markers), IkOptions{});
      double sum = 0.0;
      int n = 0;
      for (size_t f = 0; f < c.frames.size(); ++f) {
        for (int j = 0; j < db.num_joints(); ++j) {
          if (!db.joint(j).mocap) continue;
          const double e = c.frames[f].theta[j] - s.free.theta[f][j];
          sum += e * e;
          ++n;
        }
      }
      const double joint_rms = std::sqrt(sum / n);
      std::printf("noise %.1f mm seed %2d: worst axis %6.3f mm (%s), joint RMS %.3f deg, worst chain RMS %.3f mm%s\n",
                  noise * 1e3, seed, axis * 1e3, joint.c_str(), joint_rms / kDeg, chain * 1e3, verdicts.c_str());
      if (axis > worst_axis) worst_axis = axis, worst_axis_seed = seed;
      if (joint_rms > worst_joint) worst_joint = joint_rms, worst_joint_seed = seed;
      worst_chain = std::max(worst_chain, chain);
    }
  }
  std::printf("noise %.1f mm, %d seeds: worst axis %.3f mm (seed %d), worst joint RMS %.3f deg (seed %d), "
              "worst chain RMS %.3f mm, %d chains restarted, %d not converged\n",
              noise * 1e3, seeds, worst_axis * 1e3, worst_axis_seed, worst_joint / kDeg, worst_joint_seed,
              worst_chain * 1e3, restarted, not_converged);
  state.counters["worst_axis_mm"] = worst_axis * 1e3;
  state.counters["worst_axis_seed"] = worst_axis_seed;
  state.counters["worst_joint_rms_deg"] = worst_joint / kDeg;
  state.counters["worst_joint_seed"] = worst_joint_seed;
  state.counters["not_converged"] = not_converged;
}
BENCHMARK(BM_SeedSweep)->Args({200, 40})->Args({1000, 40})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
