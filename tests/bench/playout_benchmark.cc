// The plant's playout (sim/plant/target_interpolator) on the command stream of the bundled clip, as
// the pipeline makes it: the synthetic dance resampled as a Certus records it (95.8 Hz, strobed
// markers, 0.2 mm noise, 2 % occlusion: what mimic-replayer publishes), solved by the ik's estimator
// (core/convert), limited by DB's limits (JointLimiter), each command arriving 0.35 ms + an
// exponential 0.1 ms after its capture instant (about the capture -> plant receive that
// tests/bench/pipeline_latency.sh measures), and played at 420 Hz on a tick grid of arbitrary phase.
//
// Prints, after the first 3 s (the start-up ramp):
// * the reference's jerk (third difference of the 420 Hz reference, per joint), max and p99.9 over
//   joint-ticks, and its largest acceleration (second difference);
// * capture -> the first tick whose reference depends on the command (the tick's deadline), p50/p99;
// * the lag of the reference behind the command stream (the limiter's positions at their capture
//   instants, joined linearly) that fits best, and the RMS difference at that lag and at lag 0;
// * the largest change of the reference's velocity from one tick to the next (the 420 Hz ripple);
// * the largest velocity relative to DB's limit, and whether the reference left DB's position limits.
// The definitions are in tests/bench/playout_measure.h, shared with tests/bench/playout_before_after.sh
// (the playout before 88e541b against the current one on this stream, which this program writes with
// --write_stream=FILE).
// BM_PlayoutDance times the playout alone (AddTarget + Advance per tick); BM_PlantDance runs the
// whole plant (PlantController: playout, PD, MuJoCo) once and prints the same figures for DB's
// measured joint angles: how closely and how late the robot follows the commands.
//
// Needs the build's synthetic data (<build>/data/synthetic, made by the build); $MIMIC_BUILD_DIR
// overrides the build directory (default: two levels above this program).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
#include "core/kinematics/kinematic_model.h"
#include "core/limits/joint_limiter.h"
#include "core/model/performer_model.h"
#include "core/timing/optotrak_sampler.h"
#include "sim/plant/pd_plant.h"
#include "sim/plant/plant_controller.h"
#include "sim/plant/target_interpolator.h"
#include "tests/bench/playout_measure.h"

namespace mimic {
namespace {

constexpr double kTick = 1.0 / static_cast<double>(kPlantRateHz);

using playout::Command;
using playout::Figures;
using playout::Percentile;
using playout::Run;

std::string BuildDir() {
  if (const char* b = std::getenv("MIMIC_BUILD_DIR")) return b;
  return std::filesystem::canonical("/proc/self/exe").parent_path().parent_path().parent_path().string();
}

// The command stream of the bundled clip (file comment) and DB's joints; built once.
const playout::Stream& Stream(const KinematicModel& db) {
  static const playout::Stream stream = [&] {
    const std::string dir = BuildDir() + "/data/synthetic";
    const PerformerModel model = LoadPerformerModel(dir + "/performer.yaml");
    const MarkerTrial trial = ReadCaptureFile(dir + "/dance.c3d");
    OptotrakSamplerConfig sc;
    for (int c : ModelColumns(model, trial)) {
      if (c >= 0) sc.columns.push_back(c);
    }
    sc.noise_sigma = 0.2e-3;
    sc.occlusion.fraction = 0.02;
    sc.seed = 11;
    const MarkerTrial certus = ResampleTrial(trial, sc);
    const ConvertedTrial converted = ConvertTrial(model, certus, ModelColumns(model, certus), IkOptions{});
    JointLimiter limiter(db);
    std::mt19937 rng(5);
    std::exponential_distribution<double> transport(1.0 / 0.1e-3);
    playout::Stream out;
    out.tick = kTick;
    for (const Joint& j : db.joints()) out.joints.push_back({j.name, j.lower, j.upper, j.velocity, j.acceleration, j.mocap});
    std::vector<double> pose(static_cast<size_t>(db.num_joints()));
    for (size_t k = 0; k < converted.frames.size(); ++k) {
      const IkResult& r = converted.frames[k];
      if (r.status == IkStatus::kFailed) continue;
      for (int j = 0; j < db.num_joints(); ++j) pose[j] = r.theta[j];
      const double t = static_cast<double>(k) / certus.rate_hz;
      const auto ns = static_cast<int64_t>(std::llround(t * 1e9));
      if (!limiter.OnTarget(pose, ns, ns)) continue;
      out.commands.push_back({t, t + 0.35e-3 + transport(rng), limiter.period(),
                              std::vector<double>(limiter.position().begin(), limiter.position().end())});
    }
    std::fprintf(stderr, "playout_benchmark: %zu commands at %.1f Hz from %s\n", out.commands.size(), certus.rate_hz,
                 (dir + "/dance.c3d").c_str());
    return out;
  }();
  return stream;
}

// The playout of the whole stream on the tick grid.
void Play(const playout::Stream& s, const TargetInterpolatorConfig& config, Run& run, std::vector<int64_t>& vertex) {
  playout::Play<TargetInterpolator>(s, config, run, vertex);
}

void BM_PlayoutDance(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const playout::Stream& s = Stream(db);
  Run run;
  std::vector<int64_t> vertex;
  for (auto _ : state) {
    Play(s, {}, run, vertex);
    benchmark::DoNotOptimize(run.ref.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(run.tick_time.size()));
  static bool reported = false;
  if (!reported) {
    reported = true;
    playout::Report("playout reference", s, run);
  }
}
BENCHMARK(BM_PlayoutDance)->Unit(benchmark::kMillisecond);

// The trade-off of the playout's settings on the same stream: lag, blend time, acceleration gain.
void BM_PlayoutSettings(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const playout::Stream& s = Stream(db);
  Run run;
  std::vector<int64_t> vertex;
  for (auto _ : state) {
    std::printf("playout settings (lag ms, blend ms, acceleration gain): jerk max / p99.9 rad/s^3, RMS vs commands "
                "at lag 0 and at the best lag (deg), capture -> apply p50 / p99 (ms)\n");
    for (const double lag : {0.0, 2.5e-3, 5e-3}) {
      for (const double blend : {20.8e-3, 40e-3, 60e-3, 80e-3}) {
        for (const double gain : {0.5, 1.0}) {
          TargetInterpolatorConfig c;
          c.lag = lag;
          c.blend = blend;
          c.acceleration_gain = gain;
          Play(s, c, run, vertex);
          const Figures f = playout::Measure(s, run, 0.0005);
          std::printf("  %4.1f %5.1f %3.1f: jerk %7.0f (off limits %7.0f, %ld guarded ticks) / %7.0f, RMS %.3f / %.3f at %5.1f ms, apply %.2f / %.2f\n",
                      lag * 1e3, blend * 1e3, gain, f.max_jerk, f.max_jerk_unguarded, f.guarded_ticks, f.jerk_999, f.rms0 * playout::kDeg, f.best_rms * playout::kDeg,
                      f.best_lag * 1e3, Percentile(run.apply, 50) * 1e3, Percentile(run.apply, 99) * 1e3);
          std::fflush(stdout);
        }
      }
    }
  }
}
BENCHMARK(BM_PlayoutSettings)->Unit(benchmark::kMillisecond)->Iterations(1);

// The robot itself: PlantController (playout, PD, MuJoCo) on the same stream; the measured joint
// angles take the place of the reference in the figures.
void BM_PlantDance(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const playout::Stream& stream = Stream(db);
  const std::vector<Command>& s = stream.commands;
  const int n = db.num_joints();
  const size_t ticks = playout::Ticks(stream);
  Run run;
  run.tick_time.resize(ticks);
  run.ref.resize(ticks * static_cast<size_t>(n));
  std::vector<int64_t> vertex(s.size());
  for (auto _ : state) {
    PlantController plant(db);
    run.apply.clear();
    size_t next = 0, applied = 0;
    for (size_t t = 0; t < ticks; ++t) {
      const double now = playout::kPhase + static_cast<double>(t) * kTick;
      while (next < s.size() && s[next].arrival <= now) {
        vertex[next] = plant.AddTarget(s[next].q, s[next].period, nullptr, true, now - s[next].arrival);
        ++next;
      }
      plant.Tick();
      run.tick_time[t] = now;
      std::copy(plant.position().begin(), plant.position().end(), run.ref.begin() + static_cast<long>(t * n));
      while (applied < next && vertex[applied] <= plant.interpolator().applied_through()) {
        if (s[applied].capture >= playout::kSettle) run.apply.push_back(now - s[applied].capture);
        ++applied;
      }
    }
    benchmark::DoNotOptimize(run.ref.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(ticks));
  static bool reported = false;
  if (!reported) {
    reported = true;
    playout::Report("robot (plant position)", stream, run);
  }
}
BENCHMARK(BM_PlantDance)->Unit(benchmark::kMillisecond)->Iterations(1);

// --write_stream=FILE: the command stream and DB's joints to FILE (playout_measure.h's file form,
// for tests/bench/playout_before_after.sh), no benchmark.
int WriteStream(const char* path) {
  const KinematicModel db = KinematicModel::Db();
  const playout::Stream& s = Stream(db);
  playout::WriteStream(s, path);
  std::fprintf(stderr, "playout_benchmark: %zu commands, %d joints, tick %.6f s -> %s\n", s.commands.size(),
               s.num_joints(), s.tick, path);
  return 0;
}

}  // namespace
}  // namespace mimic

int main(int argc, char** argv) {
  constexpr const char* kWrite = "--write_stream=";
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], kWrite, std::strlen(kWrite)) == 0) return mimic::WriteStream(argv[i] + std::strlen(kWrite));
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
