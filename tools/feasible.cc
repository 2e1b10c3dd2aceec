// mimic-feasible: the offline bound. Reads a joint trajectory (the CSV of mimic-convert), computes
// per joint the trajectory nearest the performer's (least squares) inside DB's position, velocity
// and acceleration limits (core/limits/feasible_trajectory.h), prints how far it is from the
// performer, and writes it in the same format, so `tools/mimic launch --joints` can play it.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "core/limits/feasible_trajectory.h"
#include "core/limits/joint_limiter.h"
#include "sim/planning/joint_clip.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-feasible --in JOINTS.csv --out FEASIBLE.csv [options]

The offline bound: with the whole clip known, the trajectory nearest the performer's (least squares,
per joint) that stays inside DB's position, velocity and acceleration limits (sim/db/db.urdf,
sim/db/limits.yaml), on the clip's own frame times: velocity and acceleration are the differences
of consecutive samples over their spacing, as the live limiter defines them. Prints, per mocap
joint and overall, the RMS and largest deviation from the input (the bound) and the frames at
which each limit is active, and writes the result atomically (a temporary file renamed over
FEASIBLE.csv; nothing is written on failure).

File format (input and output): the joint trajectory CSV of mimic-convert and mimic-concat,
  frame,time,rx,ry,rz,dx,dy,dz,<DB's 30 joint names in DB's order>
(time in s, strictly increasing; angles in rad). The root pose is copied; the output's frames are
numbered from 1; further input columns are not written.

  --in FILE        the performer's joint trajectory (required)
  --out FILE       the feasible trajectory (required)
  --from-rest      DB starts at rest at the first frame (the velocity before it is zero), as it
                   does after the limiter's lead-in of `--joints` playback; default: a free start
  --braking        also keep the live limiter's braking envelope before the position limits (it
                   brakes in continuous time, q + v^2 / (2 amax) <= upper, where the discrete rows
                   allow a little closer): the result then plays through the limiter unchanged.
                   For `--joints` playback (with --from-rest); the bound without it is DB's
  --margin F       tighten the velocity and acceleration limits by this fraction, so that the
                   file's 9 significant digits and the playback's ns stamps stay inside them
                   (default 1e-4; 0 for the exact limits)
  --quiet          print the summary line only
  -h, --help       this text

On success the last line printed is
  feasible: joints N, frames F, bound RMS X deg, max Y deg
(N mocap joints; X and Y over all of them and every frame).

Exit status: 0 on success, 1 when the input cannot be read (the message names the file, line and
column) or the output cannot be written or the solver fails (naming the joint), 2 for bad usage.
)";

constexpr double kDeg = 180.0 / M_PI;

/// Command-line configuration; every field is set by one flag.
struct FeasibleConfig {
  std::string in;                   ///< --in
  std::string out;                  ///< --out
  mimic::FeasibleOptions options;   ///< --from-rest, --braking, --margin
  bool quiet = false;               ///< --quiet
};

/// Thrown for bad usage (exit status 2).
struct UsageError {
  std::string message;
};

FeasibleConfig ParseArgs(int argc, char** argv) {
  FeasibleConfig config;
  config.options.margin = 1e-4;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) throw UsageError{arg + " needs a value"};
      return argv[++i];
    };
    if (arg == "--in") {
      config.in = value();
    } else if (arg == "--out") {
      config.out = value();
    } else if (arg == "--from-rest") {
      config.options.from_rest = true;
    } else if (arg == "--braking") {
      config.options.braking = true;
    } else if (arg == "--margin") {
      const char* text = value();
      char* end = nullptr;
      config.options.margin = std::strtod(text, &end);
      if (end == text || *end != '\0') throw UsageError{"--margin needs a number (got '" + std::string(text) + "')"};
    } else if (arg == "--quiet") {
      config.quiet = true;
    } else {
      throw UsageError{"unknown option '" + arg + "'"};
    }
  }
  if (config.in.empty()) throw UsageError{"--in is required"};
  if (config.out.empty()) throw UsageError{"--out is required"};
  try {
    config.options.Validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError{std::string("--margin: ") + e.what()};
  }
  return config;
}

/// The live limiter run over the result as `--joints` playback feeds it (at rest at the first
/// frame after the lead-in, the frames at their own instants): the largest change it makes to a
/// mocap joint (rad) and its saturations.
struct LimiterCheck {
  double max_change = 0.0;
  mimic::SaturationCount saturations;
};

LimiterCheck RunLimiter(const mimic::KinematicModel& db, const mimic::JointClip& clip, const std::vector<int>& mocap) {
  mimic::JointLimiter limiter(db);
  const int nj = db.num_joints();
  std::vector<double> target(static_cast<size_t>(nj));
  auto set_target = [&](size_t f) {
    for (int j = 0; j < nj; ++j) target[static_cast<size_t>(j)] = clip.theta[f][j];
  };
  set_target(0);
  limiter.Reset(target);
  LimiterCheck check;
  for (size_t f = 0; f < clip.theta.size(); ++f) {
    set_target(f);
    const int64_t t_ns = std::llround(1e9 * (clip.time[f] - clip.time[0]));
    limiter.OnTarget(target, t_ns, t_ns);
    for (int j : mocap)
      check.max_change = std::max(check.max_change, std::abs(limiter.position()[static_cast<size_t>(j)] - target[static_cast<size_t>(j)]));
  }
  for (int j : mocap) {
    const mimic::SaturationCount& s = limiter.saturations()[static_cast<size_t>(j)];
    check.saturations.position += s.position;
    check.saturations.velocity += s.velocity;
    check.saturations.acceleration += s.acceleration;
  }
  return check;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    }
  }
  FeasibleConfig config;
  try {
    config = ParseArgs(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "mimic-feasible: " << e.message << "\n\n" << kUsage;
    return 2;
  }
  try {
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    mimic::JointClip clip = mimic::ReadJointClipCsv(config.in, db);
    mimic::FeasibleTrajectory result;
    try {
      result = mimic::SolveFeasibleTrajectory(db, clip.time, clip.theta, config.options);
    } catch (const std::exception& e) {
      throw std::runtime_error(config.in + ": " + e.what());
    }

    if (!config.quiet) {
      // the clip's spacing: the longest interval against the median
      std::vector<double> dt;
      for (size_t f = 1; f < clip.time.size(); ++f) dt.push_back(clip.time[f] - clip.time[f - 1]);
      std::printf("%s: %d frames, %.3f s at %.1f Hz", config.in.c_str(), clip.num_frames(), clip.duration(),
                  clip.rate_hz());
      if (!dt.empty()) {
        std::vector<double> sorted = dt;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const double median = sorted[sorted.size() / 2];
        const auto gaps = std::count_if(dt.begin(), dt.end(), [&](double x) { return x > 1.5 * median; });
        std::printf(", %td intervals over 1.5x the median (longest %.4f s)", gaps, *std::max_element(dt.begin(), dt.end()));
      }
      std::printf("\n%s start, limits tightened by %g%s\n", config.options.from_rest ? "from-rest" : "free",
                  config.options.margin, config.options.braking ? ", with the limiter's braking envelope" : "");
      std::printf("%-17s %9s %9s %20s %6s %9s\n", "joint", "RMS deg", "max deg",
                  config.options.braking ? "active pos/vel/acc/brk" : "active pos/vel/acc", "iters",
                  "polished");
      for (int j : result.mocap) {
        const mimic::FeasibleJoint& r = result.joints[static_cast<size_t>(j)];
        const std::string active = std::to_string(r.active_position) + "/" + std::to_string(r.active_velocity) + "/" +
                                   std::to_string(r.active_acceleration) +
                                   (config.options.braking ? "/" + std::to_string(r.active_braking) : "");
        std::printf("%-17s %9.3f %9.3f %20s %6d %9s\n", db.joint(j).name.c_str(), r.rms * kDeg, r.max * kDeg,
                    active.c_str(), r.iterations, r.iterations == 0 ? "-" : r.polished ? "yes" : "no");
      }
      int pos = 0, vel = 0, acc = 0;
      for (int j : result.mocap) {
        pos += result.joints[static_cast<size_t>(j)].active_position;
        vel += result.joints[static_cast<size_t>(j)].active_velocity;
        acc += result.joints[static_cast<size_t>(j)].active_acceleration;
      }
      const std::string active = std::to_string(pos) + "/" + std::to_string(vel) + "/" + std::to_string(acc);
      std::printf("%-17s %9.3f %9.3f %20s\n", "all mocap joints", result.rms * kDeg, result.max * kDeg, active.c_str());
    }

    clip.theta = result.theta;
    mimic::WriteJointClipCsv(clip, db, config.out);
    if (!config.quiet) {
      std::printf("wrote %s\n", config.out.c_str());
      // the file as it will be played (9 significant digits), through the live limiter
      const mimic::JointClip written = mimic::ReadJointClipCsv(config.out, db);
      const LimiterCheck lim = RunLimiter(db, written, result.mocap);
      std::printf("the live limiter over the result (at rest at frame 0): largest change %.4f deg, saturations "
                  "position %llu, velocity %llu, acceleration %llu\n",
                  lim.max_change * kDeg, static_cast<unsigned long long>(lim.saturations.position),
                  static_cast<unsigned long long>(lim.saturations.velocity),
                  static_cast<unsigned long long>(lim.saturations.acceleration));
    }
    std::printf("feasible: joints %zu, frames %d, bound RMS %.3f deg, max %.3f deg\n", result.mocap.size(),
                clip.num_frames(), result.rms * kDeg, result.max * kDeg);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-feasible: " << e.what() << "\n";
    return 1;
  }
}
