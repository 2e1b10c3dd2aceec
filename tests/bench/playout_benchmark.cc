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
// * the largest velocity relative to DB's limit, and whether the reference left DB's position limits.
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

namespace mimic {
namespace {

constexpr double kTick = 1.0 / static_cast<double>(kPlantRateHz);
constexpr double kSettle = 3.0;  // s: the limiter's start-up ramp from DB's zero

struct Command {
  double capture = 0.0;  // s
  double arrival = 0.0;  // s
  double period = 0.0;   // s of motion since the previous command
  std::vector<double> q;
};

std::string BuildDir() {
  if (const char* b = std::getenv("MIMIC_BUILD_DIR")) return b;
  return std::filesystem::canonical("/proc/self/exe").parent_path().parent_path().parent_path().string();
}

// The command stream of the bundled clip (file comment); built once.
const std::vector<Command>& Stream(const KinematicModel& db) {
  static const std::vector<Command> stream = [&] {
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
    std::vector<Command> out;
    std::vector<double> pose(static_cast<size_t>(db.num_joints()));
    for (size_t k = 0; k < converted.frames.size(); ++k) {
      const IkResult& r = converted.frames[k];
      if (r.status == IkStatus::kFailed) continue;
      for (int j = 0; j < db.num_joints(); ++j) pose[j] = r.theta[j];
      const double t = static_cast<double>(k) / certus.rate_hz;
      const auto ns = static_cast<int64_t>(std::llround(t * 1e9));
      if (!limiter.OnTarget(pose, ns, ns)) continue;
      out.push_back({t, t + 0.35e-3 + transport(rng), limiter.period(),
                     std::vector<double>(limiter.position().begin(), limiter.position().end())});
    }
    std::fprintf(stderr, "playout_benchmark: %zu commands at %.1f Hz from %s\n", out.size(), certus.rate_hz,
                 (dir + "/dance.c3d").c_str());
    return out;
  }();
  return stream;
}

std::vector<double> Field(const KinematicModel& db, double Joint::*f) {
  std::vector<double> v;
  for (const Joint& j : db.joints()) v.push_back(j.*f);
  return v;
}

TargetInterpolator MakePlayout(const KinematicModel& db, const TargetInterpolatorConfig& config = {}) {
  return TargetInterpolator(Field(db, &Joint::lower), Field(db, &Joint::upper), Field(db, &Joint::velocity),
                            Field(db, &Joint::acceleration), kTick, config);
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
  return v[i];
}

struct Run {
  std::vector<double> tick_time;  // s, tick n's deadline
  std::vector<double> ref;        // (ticks x n)
  std::vector<double> apply;      // s, capture -> the tick that applied each command
  std::vector<char> guarded;      // whether a guard of the playout acted at the tick
};

// The command polyline of joint j at time t (s).
double CommandAt(const std::vector<Command>& s, int j, double t, size_t& hint) {
  while (hint + 1 < s.size() && s[hint + 1].capture <= t) ++hint;
  while (hint > 0 && s[hint].capture > t) --hint;
  if (hint + 1 >= s.size() || t <= s[hint].capture) return s[hint].q[j];
  const double a = (t - s[hint].capture) / (s[hint + 1].capture - s[hint].capture);
  return s[hint].q[j] + a * (s[hint + 1].q[j] - s[hint].q[j]);
}

struct Figures {
  double max_jerk_unguarded = 0.0;  // away from DB's velocity and position limits
  long guarded_ticks = 0;
  double max_jerk = 0.0, jerk_999 = 0.0, jerk_99 = 0.0, max_acc = 0.0, max_vel_ratio = 0.0;
  std::string max_jerk_joint;
  bool inside = true;
  double best_lag = 0.0, best_rms = 0.0, rms0 = 0.0;  // s, rad
};

Figures Measure(const KinematicModel& db, const std::vector<Command>& s, const Run& run, double lag_step) {
  const int n = db.num_joints();
  const size_t ticks = run.tick_time.size();
  auto R = [&](size_t t, int j) { return run.ref[t * static_cast<size_t>(n) + j]; };
  Figures f;
  std::vector<double> jerk;
  double max_jerk = 0.0, max_acc = 0.0, max_vel_ratio = 0.0;
  std::string max_jerk_joint;
  bool inside = true;
  for (size_t t = 3; t < ticks; ++t) {
    if (run.tick_time[t] < kSettle) continue;
    for (int j = 0; j < n; ++j) {
      const double jk = (R(t, j) - 3 * R(t - 1, j) + 3 * R(t - 2, j) - R(t - 3, j)) / (kTick * kTick * kTick);
      const double acc = (R(t, j) - 2 * R(t - 1, j) + R(t - 2, j)) / (kTick * kTick);
      const double vel = (R(t, j) - R(t - 1, j)) / kTick;
      jerk.push_back(std::abs(jk));
      // at a limit (velocity or position) over the jerk's four ticks, the guards may act
      bool at_limit = false;
      const Joint& jt = db.joint(j);
      for (size_t g = t - 2; g <= t; ++g) {
        at_limit = at_limit || std::abs(R(g, j) - R(g - 1, j)) >= 0.999 * jt.velocity * kTick ||
                   R(g, j) <= jt.lower + 1e-9 || R(g, j) >= jt.upper - 1e-9;
      }
      if (!at_limit) f.max_jerk_unguarded = std::max(f.max_jerk_unguarded, std::abs(jk));
      if (j == 0 && !run.guarded.empty()) f.guarded_ticks += run.guarded[t];
      if (std::abs(jk) > max_jerk) {
        max_jerk = std::abs(jk);
        max_jerk_joint = db.joint(j).name;
      }
      max_acc = std::max(max_acc, std::abs(acc));
      if (db.joint(j).velocity > 0) max_vel_ratio = std::max(max_vel_ratio, std::abs(vel) / db.joint(j).velocity);
      inside = inside && R(t, j) >= db.joint(j).lower && R(t, j) <= db.joint(j).upper;
    }
  }
  // the lag that fits best, over the mocap joints
  auto rms_at = [&](double lag) {
    double sum = 0.0;
    long count = 0;
    size_t hint = 0;
    for (size_t t = 0; t < ticks; ++t) {
      const double tt = run.tick_time[t];
      if (tt < kSettle || tt - lag > s.back().capture) continue;
      for (int j = 0; j < n; ++j) {
        if (!db.joint(j).mocap) continue;
        const double e = R(t, j) - CommandAt(s, j, tt - lag, hint);
        sum += e * e;
        ++count;
      }
    }
    return std::sqrt(sum / static_cast<double>(count));
  };
  f.best_rms = INFINITY;
  for (double lag = -0.01; lag <= 0.04; lag += lag_step) {
    const double e = rms_at(lag);
    if (e < f.best_rms) {
      f.best_rms = e;
      f.best_lag = lag;
    }
  }
  f.rms0 = rms_at(0.0);
  f.max_jerk = max_jerk;
  f.max_jerk_joint = max_jerk_joint;
  f.jerk_999 = Percentile(jerk, 99.9);
  f.jerk_99 = Percentile(jerk, 99);
  f.max_acc = max_acc;
  f.max_vel_ratio = max_vel_ratio;
  f.inside = inside;
  return f;
}

constexpr double kDeg = 180.0 / M_PI;

void Report(const char* what, const KinematicModel& db, const std::vector<Command>& s, const Run& run) {
  const Figures f = Measure(db, s, run, 0.0002);
  const size_t ticks = run.tick_time.size();
  std::printf("%s on the bundled clip's command stream (%zu commands, %zu ticks):\n", what, s.size(), ticks);
  std::printf("  jerk: max %.0f rad/s^3 (%s), p99.9 %.0f, p99 %.0f; max acceleration %.1f rad/s^2\n", f.max_jerk,
              f.max_jerk_joint.c_str(), f.jerk_999, f.jerk_99, f.max_acc);
  std::printf("  capture -> first tick applying the command: p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              Percentile(run.apply, 50) * 1e3, Percentile(run.apply, 99) * 1e3, Percentile(run.apply, 100) * 1e3);
  std::printf("  vs commands: best lag %.1f ms (RMS %.3f deg), at lag 0 RMS %.3f deg\n", f.best_lag * 1e3,
              f.best_rms * kDeg, f.rms0 * kDeg);
  std::printf("  max velocity %.3f of DB's limit; inside DB's position limits: %s\n", f.max_vel_ratio,
              f.inside ? "yes" : "NO");
}

// The playout of the whole stream on the tick grid.
void Play(const KinematicModel& db, const std::vector<Command>& s, const TargetInterpolatorConfig& config, Run& run,
          std::vector<int64_t>& vertex) {
  const int n = db.num_joints();
  const double phase = 0.37e-3;  // of the tick grid against the capture clock
  const size_t ticks = static_cast<size_t>((s.back().arrival - phase) / kTick) + 2;
  run.tick_time.resize(ticks);
  run.ref.resize(ticks * static_cast<size_t>(n));
  run.apply.clear();
  run.guarded.assign(ticks, 0);
  vertex.resize(s.size());
  TargetInterpolator ip = MakePlayout(db, config);
  size_t next = 0, applied = 0;
  for (size_t t = 0; t < ticks; ++t) {
    const double now = phase + static_cast<double>(t) * kTick;
    while (next < s.size() && s[next].arrival <= now) {
      vertex[next] = ip.AddTarget(s[next].q, s[next].period, nullptr, now - s[next].arrival);
      ++next;
    }
    const int64_t guarded = ip.guarded_ticks();
    ip.Advance();
    run.guarded[t] = ip.guarded_ticks() != guarded;
    run.tick_time[t] = now;
    std::copy(ip.reference().begin(), ip.reference().end(), run.ref.begin() + static_cast<long>(t * n));
    while (applied < next && vertex[applied] <= ip.applied_through()) {
      if (s[applied].capture >= kSettle) run.apply.push_back(now - s[applied].capture);
      ++applied;
    }
  }
}

void BM_PlayoutDance(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const std::vector<Command>& s = Stream(db);
  Run run;
  std::vector<int64_t> vertex;
  for (auto _ : state) {
    Play(db, s, {}, run, vertex);
    benchmark::DoNotOptimize(run.ref.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(run.tick_time.size()));
  static bool reported = false;
  if (!reported) {
    reported = true;
    Report("playout reference", db, s, run);
  }
}
BENCHMARK(BM_PlayoutDance)->Unit(benchmark::kMillisecond);

// The trade-off of the playout's settings on the same stream: lag, blend time, acceleration gain.
void BM_PlayoutSettings(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const std::vector<Command>& s = Stream(db);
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
          Play(db, s, c, run, vertex);
          const Figures f = Measure(db, s, run, 0.0005);
          std::printf("  %4.1f %5.1f %3.1f: jerk %7.0f (off limits %7.0f, %ld guarded ticks) / %7.0f, RMS %.3f / %.3f at %5.1f ms, apply %.2f / %.2f\n",
                      lag * 1e3, blend * 1e3, gain, f.max_jerk, f.max_jerk_unguarded, f.guarded_ticks, f.jerk_999, f.rms0 * kDeg, f.best_rms * kDeg,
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
  const std::vector<Command>& s = Stream(db);
  const int n = db.num_joints();
  const double phase = 0.37e-3;
  const size_t ticks = static_cast<size_t>((s.back().arrival - phase) / kTick) + 2;
  Run run;
  run.tick_time.resize(ticks);
  run.ref.resize(ticks * static_cast<size_t>(n));
  std::vector<int64_t> vertex(s.size());
  for (auto _ : state) {
    PlantController plant(db);
    run.apply.clear();
    size_t next = 0, applied = 0;
    for (size_t t = 0; t < ticks; ++t) {
      const double now = phase + static_cast<double>(t) * kTick;
      while (next < s.size() && s[next].arrival <= now) {
        vertex[next] = plant.AddTarget(s[next].q, s[next].period, nullptr, true, now - s[next].arrival);
        ++next;
      }
      plant.Tick();
      run.tick_time[t] = now;
      std::copy(plant.position().begin(), plant.position().end(), run.ref.begin() + static_cast<long>(t * n));
      while (applied < next && vertex[applied] <= plant.interpolator().applied_through()) {
        if (s[applied].capture >= kSettle) run.apply.push_back(now - s[applied].capture);
        ++applied;
      }
    }
    benchmark::DoNotOptimize(run.ref.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(ticks));
  static bool reported = false;
  if (!reported) {
    reported = true;
    Report("robot (plant position)", db, s, run);
  }
}
BENCHMARK(BM_PlantDance)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
