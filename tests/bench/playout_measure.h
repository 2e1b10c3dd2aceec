#pragma once
// The measurement of the plant's playout on a command stream, shared by tests/bench/playout_benchmark
// (the current playout, and the robot) and tests/bench/playout_before_after (the playout as it was
// before 88e541b against the current one): the stream (DB's joints and the limiter's commands with
// their capture and arrival instants) and its file form, the playout of the stream on the 420 Hz
// tick grid, and the figures of the reference. Standard C++ only, so that a playout from the
// repository's history compiles against it; the playout type is a template parameter (either API of
// TargetInterpolator: before 88e541b it had no acceleration limits, no arrival age, no guards).
//
// The figures, over the ticks after the first kSettle s (the limiter's start-up ramp), per joint,
// with R_n the reference at tick n and T the tick period:
// * jerk (R_n - 3 R_n-1 + 3 R_n-2 - R_n-3) / T^3: max over joint-ticks (and its joint), p99.9, p99,
//   and the max away from DB's velocity and position limits (where no guard may act);
// * velocity step (R_n - 2 R_n-1 + R_n-2) / T: the change of the velocity from one tick to the next
//   (the 420 Hz ripple of a reference whose velocity jumps at the commands), max (and its joint) and
//   p99.9; the largest acceleration is the same second difference over T^2;
// * the RMS of the reference against the command stream (the commands at their capture instants,
//   joined linearly) over the mocap joints, at lag 0 and at the lag in [-10, 40] ms that fits best;
// * capture -> the first tick whose reference depends on the command, p50 / p99 / max;
// * the largest velocity relative to DB's limit, and whether the reference left DB's position limits.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace mimic::playout {

constexpr double kSettle = 3.0;  // s: the limiter's start-up ramp from DB's zero
constexpr double kPhase = 0.37e-3;  // s: of the tick grid against the capture clock
constexpr double kDeg = 180.0 / M_PI;

struct Joint {
  std::string name;
  double lower = 0.0, upper = 0.0;  // rad
  double velocity = 0.0;            // rad/s, 0: none
  double acceleration = 0.0;        // rad/s^2, 0: none
  bool mocap = false;               // driven by the performer (counted in the RMS)
};

struct Command {
  double capture = 0.0;  // s
  double arrival = 0.0;  // s
  double period = 0.0;   // s of motion since the previous command
  std::vector<double> q;  // (joints) rad
};

struct Stream {
  double tick = 0.0;  // s, the plant's tick period
  std::vector<Joint> joints;
  std::vector<Command> commands;
  int num_joints() const { return static_cast<int>(joints.size()); }
};

// The file form: a text header, then one line per joint and per command, numbers to 17 digits
// (read back exactly).
inline void WriteStream(const Stream& s, const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fprintf(f, "mimic-playout-stream 1\ntick %.17g\njoints %d\n", s.tick, s.num_joints());
  for (const Joint& j : s.joints) {
    std::fprintf(f, "%s %.17g %.17g %.17g %.17g %d\n", j.name.c_str(), j.lower, j.upper, j.velocity, j.acceleration,
                 j.mocap ? 1 : 0);
  }
  std::fprintf(f, "commands %zu\n", s.commands.size());
  for (const Command& c : s.commands) {
    std::fprintf(f, "%.17g %.17g %.17g", c.capture, c.arrival, c.period);
    for (double q : c.q) std::fprintf(f, " %.17g", q);
    std::fputc('\n', f);
  }
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path);
}

inline Stream ReadStream(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) throw std::runtime_error("cannot read " + path);
  Stream s;
  int version = 0, joints = 0;
  size_t commands = 0;
  bool ok = std::fscanf(f, "mimic-playout-stream %d tick %lf joints %d", &version, &s.tick, &joints) == 3 &&
            version == 1 && s.tick > 0.0 && joints > 0;
  char name[256];
  for (int j = 0; ok && j < joints; ++j) {
    Joint jt;
    int mocap = 0;
    ok = std::fscanf(f, "%255s %lf %lf %lf %lf %d", name, &jt.lower, &jt.upper, &jt.velocity, &jt.acceleration,
                     &mocap) == 6;
    jt.name = name;
    jt.mocap = mocap != 0;
    s.joints.push_back(jt);
  }
  ok = ok && std::fscanf(f, " commands %zu", &commands) == 1 && commands > 0;
  for (size_t k = 0; ok && k < commands; ++k) {
    Command c;
    ok = std::fscanf(f, "%lf %lf %lf", &c.capture, &c.arrival, &c.period) == 3;
    c.q.resize(static_cast<size_t>(joints));
    for (int j = 0; ok && j < joints; ++j) ok = std::fscanf(f, "%lf", &c.q[j]) == 1;
    s.commands.push_back(std::move(c));
  }
  std::fclose(f);
  if (!ok) throw std::runtime_error(path + ": not a playout stream (tests/bench/playout_measure.h)");
  return s;
}

inline std::vector<double> Field(const Stream& s, double Joint::*f) {
  std::vector<double> v;
  for (const Joint& j : s.joints) v.push_back(j.*f);
  return v;
}

// A playout of DB's limits: the current TargetInterpolator takes acceleration limits as well.
template <class Playout, class Config>
Playout MakePlayout(const Stream& s, const Config& config) {
  using V = std::vector<double>;
  if constexpr (std::is_constructible_v<Playout, V, V, V, V, double, const Config&>) {
    return Playout(Field(s, &Joint::lower), Field(s, &Joint::upper), Field(s, &Joint::velocity),
                   Field(s, &Joint::acceleration), s.tick, config);
  } else {
    return Playout(Field(s, &Joint::lower), Field(s, &Joint::upper), Field(s, &Joint::velocity), s.tick, config);
  }
}

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
  return v[i];
}

struct Run {
  std::vector<double> tick_time;  // s, tick n's deadline
  std::vector<double> ref;        // (ticks x n)
  std::vector<double> apply;      // s, capture -> the tick that applied each command
  std::vector<char> guarded;      // whether a guard of the playout acted at the tick (empty: no guards)
};

// The ticks of the grid that cover the stream.
inline size_t Ticks(const Stream& s) { return static_cast<size_t>((s.commands.back().arrival - kPhase) / s.tick) + 2; }

// The playout of the whole stream on the tick grid: the commands that arrived by a tick's deadline
// are added before it, with their age (for a playout that times itself on the arrivals; before
// 88e541b the playout took them as arrived at the tick).
template <class Playout, class Config>
void Play(const Stream& s, const Config& config, Run& run, std::vector<int64_t>& vertex) {
  const std::vector<Command>& c = s.commands;
  const size_t n = static_cast<size_t>(s.num_joints());
  const size_t ticks = Ticks(s);
  run.tick_time.resize(ticks);
  run.ref.resize(ticks * n);
  run.apply.clear();
  vertex.resize(c.size());
  Playout ip = MakePlayout<Playout>(s, config);
  constexpr bool kGuards = requires { ip.guarded_ticks(); };
  if (kGuards) {
    run.guarded.assign(ticks, 0);
  } else {
    run.guarded.clear();
  }
  size_t next = 0, applied = 0;
  for (size_t t = 0; t < ticks; ++t) {
    const double now = kPhase + static_cast<double>(t) * s.tick;
    while (next < c.size() && c[next].arrival <= now) {
      if constexpr (requires { ip.AddTarget(c[next].q, c[next].period, nullptr, 0.0); }) {
        vertex[next] = ip.AddTarget(c[next].q, c[next].period, nullptr, now - c[next].arrival);
      } else {
        vertex[next] = ip.AddTarget(c[next].q, c[next].period, nullptr);
      }
      ++next;
    }
    if constexpr (kGuards) {
      const int64_t guarded = ip.guarded_ticks();
      ip.Advance();
      run.guarded[t] = ip.guarded_ticks() != guarded;
    } else {
      ip.Advance();
    }
    run.tick_time[t] = now;
    std::copy(ip.reference().begin(), ip.reference().end(), run.ref.begin() + static_cast<long>(t * n));
    while (applied < next && vertex[applied] <= ip.applied_through()) {
      if (c[applied].capture >= kSettle) run.apply.push_back(now - c[applied].capture);
      ++applied;
    }
  }
}

// The command polyline of joint j at time t (s).
inline double CommandAt(const std::vector<Command>& s, int j, double t, size_t& hint) {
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
  double max_vel_step = 0.0, vel_step_999 = 0.0;  // rad/s
  std::string max_vel_step_joint;
  bool inside = true;
  double best_lag = 0.0, best_rms = 0.0, rms0 = 0.0;  // s, rad
};

inline Figures Measure(const Stream& stream, const Run& run, double lag_step) {
  const std::vector<Command>& s = stream.commands;
  const int n = stream.num_joints();
  const double T = stream.tick;
  const size_t ticks = run.tick_time.size();
  auto R = [&](size_t t, int j) { return run.ref[t * static_cast<size_t>(n) + j]; };
  Figures f;
  std::vector<double> jerk, vel_step;
  double max_jerk = 0.0, max_acc = 0.0, max_vel_ratio = 0.0;
  std::string max_jerk_joint;
  bool inside = true;
  for (size_t t = 3; t < ticks; ++t) {
    if (run.tick_time[t] < kSettle) continue;
    for (int j = 0; j < n; ++j) {
      const Joint& jt = stream.joints[j];
      const double jk = (R(t, j) - 3 * R(t - 1, j) + 3 * R(t - 2, j) - R(t - 3, j)) / (T * T * T);
      const double acc = (R(t, j) - 2 * R(t - 1, j) + R(t - 2, j)) / (T * T);
      const double vel = (R(t, j) - R(t - 1, j)) / T;
      jerk.push_back(std::abs(jk));
      vel_step.push_back(std::abs(acc) * T);
      // at a limit (velocity or position) over the jerk's four ticks, the guards may act
      bool at_limit = false;
      for (size_t g = t - 2; g <= t; ++g) {
        at_limit = at_limit || std::abs(R(g, j) - R(g - 1, j)) >= 0.999 * jt.velocity * T ||
                   R(g, j) <= jt.lower + 1e-9 || R(g, j) >= jt.upper - 1e-9;
      }
      if (!at_limit) f.max_jerk_unguarded = std::max(f.max_jerk_unguarded, std::abs(jk));
      if (j == 0 && !run.guarded.empty()) f.guarded_ticks += run.guarded[t];
      if (std::abs(jk) > max_jerk) {
        max_jerk = std::abs(jk);
        max_jerk_joint = jt.name;
      }
      if (std::abs(acc) > max_acc) {
        max_acc = std::abs(acc);
        f.max_vel_step_joint = jt.name;
      }
      if (jt.velocity > 0) max_vel_ratio = std::max(max_vel_ratio, std::abs(vel) / jt.velocity);
      inside = inside && R(t, j) >= jt.lower && R(t, j) <= jt.upper;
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
        if (!stream.joints[j].mocap) continue;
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
  f.max_vel_step = max_acc * T;
  f.vel_step_999 = Percentile(vel_step, 99.9);
  f.max_vel_ratio = max_vel_ratio;
  f.inside = inside;
  return f;
}

inline Figures Report(const char* what, const Stream& s, const Run& run) {
  const Figures f = Measure(s, run, 0.0002);
  const size_t ticks = run.tick_time.size();
  std::printf("%s on the bundled clip's command stream (%zu commands, %zu ticks):\n", what, s.commands.size(), ticks);
  std::printf("  jerk: max %.0f rad/s^3 (%s), p99.9 %.0f, p99 %.0f; max acceleration %.1f rad/s^2\n", f.max_jerk,
              f.max_jerk_joint.c_str(), f.jerk_999, f.jerk_99, f.max_acc);
  std::printf("  jerk away from DB's velocity and position limits: max %.0f rad/s^3; ticks a guard acted at: %s\n",
              f.max_jerk_unguarded, run.guarded.empty() ? "(no guards)" : std::to_string(f.guarded_ticks).c_str());
  std::printf("  velocity step between ticks: max %.4f rad/s (%s), p99.9 %.4f rad/s\n", f.max_vel_step,
              f.max_vel_step_joint.c_str(), f.vel_step_999);
  std::printf("  capture -> first tick applying the command: p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              Percentile(run.apply, 50) * 1e3, Percentile(run.apply, 99) * 1e3, Percentile(run.apply, 100) * 1e3);
  std::printf("  vs commands: best lag %.1f ms (RMS %.3f deg), at lag 0 RMS %.3f deg\n", f.best_lag * 1e3,
              f.best_rms * kDeg, f.rms0 * kDeg);
  std::printf("  max velocity %.3f of DB's limit; inside DB's position limits: %s\n", f.max_vel_ratio,
              f.inside ? "yes" : "NO");
  return f;
}

}  // namespace mimic::playout
