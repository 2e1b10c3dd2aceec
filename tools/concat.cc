// mimic-concat: joins joint trajectories (the CSV of mimic-convert, or mimic-synth's *_truth.csv)
// into one, with collision-free transitions planned between consecutive clips, resampled at one
// uniform frame rate and written atomically. The logic is ConcatenateClips
// (sim/planning/clip_concat.h); the file format is in sim/planning/joint_clip.h and --help.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "sim/planning/clip_concat.h"
#include "sim/planning/joint_clip.h"
#include "sim/planning/transition_planner.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-concat CLIP.csv CLIP.csv [...] --out OUT.csv [options]

Joins joint trajectories into one, with a planned transition between consecutive clips: from the
last frame of one clip to the first frame of the next, along a joint-space path free of DB's
self-collision and within DB's position limits, timed under DB's velocity and acceleration limits
(each transition starts and ends at rest). The result is resampled at one uniform frame rate and
written atomically (a temporary file renamed over OUT.csv; nothing is written on failure).

File format (input and output), one header line and one line per frame:
  frame,time,rx,ry,rz,dx,dy,dz,<DB's 30 joint names in DB's order>
  frame     frame number (the output counts from 1)
  time      s (the output starts at 0 and steps by 1/rate)
  rx ry rz  root (performer's body frame) orientation, rotation vector (rad)
  dx dy dz  root position (m)
  joints    DB joint angles (rad): waist_pitch,waist_roll,waist_yaw,neck_pitch,neck_roll,neck_yaw,
            l_eye_pan,l_eye_tilt,r_eye_pan,r_eye_tilt,l_shoulder_flex,l_shoulder_abd,
            l_shoulder_rot,l_elbow,l_wrist_flex,l_wrist_dev,r_shoulder_flex,r_shoulder_abd,
            r_shoulder_rot,r_elbow,r_wrist_flex,r_wrist_dev,l_hip_flex,l_hip_abd,l_knee,l_ankle,
            r_hip_flex,r_hip_abd,r_knee,r_ankle
Input files may carry further columns after these 38; they are ignored (not written). This is the
format of mimic-convert and of mimic-synth's *_truth.csv, so the output is read wherever those are.
During a transition the root pose moves (slerp) from one clip's to the next's.

  --out FILE              the joined trajectory (required)
  --rate HZ               output frame rate (default: the first clip's)
  --pause S               hold still S seconds before and after each transition (default 0)
  --from-zero             begin with a transition from DB's zero posture to the first clip
  --to-zero               end with a transition from the last clip back to the zero posture
  --clamp-to-limits       clamp every frame into DB's position limits (default: frames are copied;
                          a transition whose end is outside the limits fails, naming the joint)
  --margin M              clearance (m) the transitions keep between DB's shapes (default 0.01)
  --velocity-scale F      fraction of DB's velocity limits for transitions, (0, 1] (default 1)
  --acceleration-scale F  fraction of DB's acceleration limits, (0, 1] (default 1)
  --solve-time S          search budget per transition (s, default 1)
  --simplify-time S       path shortening budget per transition (s, default 0.05)
  --planner NAME          RRTConnect (default), BiEST, BKPIECE1, LBKPIECE1, STRIDE
  --seed N                seed the planner (same input, same output); default: unseeded
  --model FILE            MuJoCo model of DB with static obstacles (default sim/db/db.urdf)
  -h, --help              this text

Exit status: 0 on success, 1 when a file cannot be read or written or a transition cannot be
planned (the message names the clips and the colliding bodies or the joint), 2 for bad usage.
)";

/// Command-line configuration; every field is set by one flag.
struct ConcatConfig {
  std::vector<std::string> clips;  ///< the input files, in order (positional)
  std::string out;                 ///< --out
  mimic::ConcatOptions concat;     ///< --rate, --pause, --from-zero, --to-zero, --clamp-to-limits
  mimic::PlannerOptions planner;   ///< --margin, --velocity-scale, --acceleration-scale, --solve-time,
                                   ///< --simplify-time, --planner, --seed, --model
};

/// Thrown for bad usage (exit status 2).
struct UsageError {
  std::string message;
};

double Number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') throw UsageError{flag + " needs a number (got '" + std::string(text) + "')"};
  return v;
}

ConcatConfig ParseArgs(int argc, char** argv) {
  ConcatConfig config;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) throw UsageError{arg + " needs a value"};
      return argv[++i];
    };
    if (arg == "--out") {
      config.out = value();
    } else if (arg == "--rate") {
      config.concat.rate_hz = Number(arg, value());
      if (!(config.concat.rate_hz > 0)) throw UsageError{"--rate must be positive"};
    } else if (arg == "--pause") {
      config.concat.pause = Number(arg, value());
    } else if (arg == "--from-zero") {
      config.concat.from_zero = true;
    } else if (arg == "--to-zero") {
      config.concat.to_zero = true;
    } else if (arg == "--clamp-to-limits") {
      config.concat.clamp_to_limits = true;
    } else if (arg == "--margin") {
      config.planner.margin = Number(arg, value());
    } else if (arg == "--velocity-scale") {
      config.planner.velocity_scale = Number(arg, value());
    } else if (arg == "--acceleration-scale") {
      config.planner.acceleration_scale = Number(arg, value());
    } else if (arg == "--solve-time") {
      config.planner.solve_time = Number(arg, value());
    } else if (arg == "--simplify-time") {
      config.planner.simplify_time = Number(arg, value());
    } else if (arg == "--planner") {
      try {
        config.planner.algorithm = mimic::ParsePlannerAlgorithm(value());
      } catch (const std::invalid_argument& e) {
        throw UsageError{std::string("--planner: ") + e.what()};
      }
    } else if (arg == "--seed") {
      const double seed = Number(arg, value());
      if (!(seed >= 1 && seed <= 4294967295.0) || seed != static_cast<double>(static_cast<std::uint32_t>(seed)))
        throw UsageError{"--seed must be an integer from 1 to 4294967295"};
      config.planner.seed = static_cast<std::uint32_t>(seed);
    } else if (arg == "--model") {
      config.planner.model_path = value();
    } else if (!arg.empty() && arg[0] == '-') {
      throw UsageError{"unknown option '" + arg + "'"};
    } else {
      config.clips.push_back(arg);
    }
  }
  if (config.clips.empty()) throw UsageError{"no input clips given"};
  if (config.out.empty()) throw UsageError{"--out is required"};
  // every option validated here, naming the flag
  try {
    config.planner.Validate();
    config.concat.Validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError{e.what()};
  }
  return config;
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
  ConcatConfig config;
  try {
    config = ParseArgs(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "mimic-concat: " << e.message << "\n\n" << kUsage;
    return 2;
  }
  try {
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    std::vector<mimic::NamedClip> clips;
    for (const std::string& path : config.clips) {
      mimic::NamedClip c{std::filesystem::path(path).filename().string(), mimic::ReadJointClipCsv(path, db)};
      std::printf("%-28s %6d frames  %8.3f s  %6.1f Hz\n", c.name.c_str(), c.clip.num_frames(), c.clip.duration(),
                  c.clip.rate_hz());
      clips.push_back(std::move(c));
    }
    mimic::TransitionPlanner planner(db, config.planner);
    const mimic::ConcatResult result = mimic::ConcatenateClips(clips, planner, config.concat);
    for (const mimic::TransitionReport& t : result.transitions)
      std::printf("transition at %8.3f s: %.3f s, %d waypoints%s, planned in %.1f ms: %s -> %s\n", t.start,
                  t.duration, t.waypoints, t.direct ? " (straight line)" : "", 1e3 * t.planning_seconds,
                  t.from.c_str(), t.to.c_str());
    if (result.clamped_values > 0) std::printf("clamped %d joint values into DB's limits\n", result.clamped_values);
    mimic::WriteJointClipCsv(result.clip, db, config.out);
    std::printf("wrote %s: %d frames, %.3f s at %g Hz\n", config.out.c_str(), result.clip.num_frames(),
                result.clip.duration(), result.rate_hz);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-concat: " << e.what() << "\n";
    return 1;
  }
}
