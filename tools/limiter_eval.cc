// mimic-limiter-eval: how near the live limiter keeps DB to the performer, offline. Feeds a joint
// trajectory CSV (mimic-convert's output: the performer's stream) through the limiter node's core
// (LimiterCore: limits, tracking, preview, transitions, collision guard) at the frames' own times,
// as body poses, and compares each tracking command with the performer's angles of the frame it was
// made for, on the capture clock (DESIGN section 10).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "nodes/limiter_core.h"
#include "sim/planning/joint_clip.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-limiter-eval --in JOINTS.csv [options]

Plays the joint trajectory (the performer's stream, e.g. mimic-convert --out) through mimic-limiter's
core at the frames' own times and prints, for each preview, the limiter's commands against the
performer over the 22 mocap joints: RMS (deg) at lag 0 and at the best constant lag (the lag is the
delay a viewer sees, beyond the preview), per joint and overall, the largest error, the frames that
got no tracking command, the collision guard's work and contacts, and the cost of a step.
The limiter starts where the performer starts (as a plant standing in the first frame would).

  --in FILE            joint trajectory CSV (sim/planning/joint_clip.h)
  --previews LIST      comma-separated look-aheads, s (default 0,0.05,0.1,0.2,0.5)
  --bound DEG          the offline bound's RMS on this clip (mimic-feasible): ratios are printed
  --horizon S          the tracker's horizon (default: the limiter's; 0 = the plain braking tracker)
  --prediction-window S  the past the prediction fits (default: the limiter's; 0 = no prediction)
  --prediction-span S  how far the fitted acceleration is extrapolated (default: the limiter's)
  --plan-iterations N  the planned tracker's Newton steps per joint and step, 0-16 (default 0: the
                       limiter's, 2 live, 4 with preview)
  --collision-guard B  true|false (default false, as mimic-limiter)
  --transitions B      true|false (default true, as mimic-limiter)
  --per-joint          print every joint's figures (default: the five worst)
  --contacts           list the body pairs in contact in the performer's stream (frames, deepest)
  -h, --help           this text
)";

constexpr double kDeg = 180.0 / M_PI;

struct Result {
  double rms0 = 0.0, rms_best = 0.0, best_lag = 0.0, max_err = 0.0;
  std::string max_joint;
  std::vector<double> joint_rms0, joint_rms_best, joint_max;
  long frames = 0, commanded = 0;
  uint64_t in_place = 0;
  uint64_t fast_steps = 0;
  uint64_t transitions = 0, guard = 0, guard_unresolved = 0, out_of_order = 0, planned = 0, iterations = 0;
  long contacts = 0, performer_contacts = 0;
  double deepest = 0.0, performer_deepest = 0.0;
  double step_p50 = 0.0, step_p99 = 0.0, step_max = 0.0;
};

// The performer's angle of joint j at time t (s), linear between frames, clamped at the ends.
double At(const mimic::JointClip& clip, int j, double t) {
  const auto& time = clip.time;
  if (t <= time.front()) return clip.theta.front()[j];
  if (t >= time.back()) return clip.theta.back()[j];
  const size_t k = static_cast<size_t>(std::upper_bound(time.begin(), time.end(), t) - time.begin());
  const double a = (t - time[k - 1]) / (time[k] - time[k - 1]);
  return clip.theta[k - 1][j] * (1 - a) + clip.theta[k][j] * a;
}

Result Evaluate(const mimic::KinematicModel& db, const mimic::JointClip& clip, mimic::nodes::LimiterCoreConfig config,
                const std::vector<int>& joints) {
  namespace msg = mimic_msgs::msg;
  using mimic::nodes::LimiterCore;
  config.start_from_plant = true;
  LimiterCore core(db, config);
  const int n = db.num_joints();
  // a plant standing in the first frame
  msg::PlantState state;
  state.num_joints(static_cast<uint32_t>(n));
  for (int j = 0; j < n; ++j) state.reference()[j] = clip.theta.front()[j];
  core.OnPlantState(state);

  const int frames = clip.num_frames();
  std::vector<std::vector<double>> command(frames);  // per frame: the tracking command made for it
  msg::BodyPose pose;
  msg::JointCommand out;
  std::vector<double> step_us;
  step_us.reserve(static_cast<size_t>(frames));
  const int64_t t0_ns = 1'000'000'000;  // capture clock of the first frame
  for (int k = 0; k < frames; ++k) {
    const int64_t t_ns = t0_ns + static_cast<int64_t>(std::llround((clip.time[k] - clip.time.front()) * 1e9));
    pose.seq(static_cast<uint64_t>(k));
    pose.source_seq(static_cast<uint64_t>(k));
    pose.stamps(msg::StageStamps());
    pose.stamps().capture_ns(t_ns);
    pose.num_joints(static_cast<uint32_t>(n));
    for (int j = 0; j < n; ++j) pose.joint_angles()[j] = clip.theta[k][j];
    pose.status(msg::POSE_OK);
    // transition samples due before this frame
    while (core.transitioning() && core.next_step_ns(t_ns) <= t_ns) {
      if (!core.Step(core.next_step_ns(t_ns), nullptr, out)) break;
    }
    const auto a = std::chrono::steady_clock::now();
    const bool made = core.Step(t_ns, &pose, out);
    const auto b = std::chrono::steady_clock::now();
    step_us.push_back(std::chrono::duration<double, std::micro>(b - a).count());
    if (made && out.status() == msg::COMMAND_TRACKING) {
      command[out.source_seq()].assign(out.position().begin(), out.position().begin() + n);
    }
  }

  Result r;
  r.frames = frames;
  r.transitions = core.transitions();
  r.in_place = core.jumps_in_place();
  r.fast_steps = core.fast_steps();
  r.guard = core.guard_interventions();
  r.guard_unresolved = core.guard_unresolved();
  r.out_of_order = core.out_of_order();
  r.planned = core.limiter().planned_steps();
  r.iterations = core.limiter().plan_iterations();
  std::sort(step_us.begin(), step_us.end());
  r.step_p50 = step_us[step_us.size() / 2];
  r.step_p99 = step_us[std::min(step_us.size() - 1, step_us.size() * 99 / 100)];
  r.step_max = step_us.back();
  // contacts of the commands and of the performer's own stream
  mimic::CollisionChecker checker(db);
  for (int k = 0; k < frames; ++k) {
    const double d_perf = checker.Clearance(clip.theta[k], 0.0);
    if (d_perf < 0.0) {
      ++r.performer_contacts;
      r.performer_deepest = std::min(r.performer_deepest, d_perf);
    }
    if (command[k].empty()) continue;
    ++r.commanded;
    const Eigen::Map<const Eigen::VectorXd> q(command[k].data(), n);
    const double d = checker.Clearance(q, 0.0);
    if (d < 0.0) {
      ++r.contacts;
      r.deepest = std::min(r.deepest, d);
    }
  }
  // errors at a lag: the command of frame k against the performer at t_k - lag
  auto rms_at = [&](double lag, std::vector<double>* per_joint, std::vector<double>* worst) {
    double sum = 0.0;
    long count = 0;
    if (per_joint) per_joint->assign(joints.size(), 0.0);
    if (worst) worst->assign(joints.size(), 0.0);
    std::vector<long> counts(joints.size(), 0);
    for (int k = 0; k < frames; ++k) {
      if (command[k].empty()) continue;
      for (size_t i = 0; i < joints.size(); ++i) {
        const int j = joints[i];
        const double e = command[k][j] - At(clip, j, clip.time[k] - lag);
        sum += e * e;
        ++count;
        if (per_joint) (*per_joint)[i] += e * e;
        if (worst) (*worst)[i] = std::max((*worst)[i], std::abs(e));
        ++counts[i];
      }
    }
    if (per_joint) {
      for (size_t i = 0; i < joints.size(); ++i) (*per_joint)[i] = std::sqrt((*per_joint)[i] / std::max(1L, counts[i]));
    }
    return std::sqrt(sum / std::max(1L, count));
  };
  r.rms0 = rms_at(0.0, &r.joint_rms0, &r.joint_max);
  double best = r.rms0, best_lag = 0.0;
  for (int ms = -50; ms <= 300; ++ms) {
    const double e = rms_at(ms * 1e-3, nullptr, nullptr);
    if (e < best) {
      best = e;
      best_lag = ms * 1e-3;
    }
  }
  r.rms_best = rms_at(best_lag, &r.joint_rms_best, nullptr);
  r.best_lag = best_lag;
  for (size_t i = 0; i < joints.size(); ++i) {
    if (r.joint_max[i] > r.max_err) {
      r.max_err = r.joint_max[i];
      r.max_joint = db.joint(joints[i]).name;
    }
  }
  return r;
}

bool ParseBool(const std::string& s, const std::string& flag) {
  if (s == "true" || s == "1" || s == "yes") return true;
  if (s == "false" || s == "0" || s == "no") return false;
  std::cerr << "mimic-limiter-eval: " << flag << " expects true or false, got '" << s << "'\n";
  std::exit(2);
}

double ParseNumber(const std::string& s, const std::string& flag, double lo, double hi) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !(v >= lo && v <= hi)) {
    std::cerr << "mimic-limiter-eval: " << flag << " expects a number in [" << lo << ", " << hi << "], got '" << s
              << "'\n";
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::string in;
  std::vector<double> previews = {0.0, 0.05, 0.1, 0.2, 0.5};
  double bound = 0.0;
  bool per_joint = false, contacts = false;
  mimic::nodes::LimiterCoreConfig config;
  config.transitions = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "mimic-limiter-eval: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--in") {
      in = value();
    } else if (a == "--previews") {
      previews.clear();
      std::stringstream ss(value());
      for (std::string item; std::getline(ss, item, ',');) previews.push_back(ParseNumber(item, a, 0.0, 1.0));
    } else if (a == "--bound") {
      bound = ParseNumber(value(), a, 1e-6, 180.0);
    } else if (a == "--horizon") {
      config.limiter.horizon = ParseNumber(value(), a, 0.0, 1.0);
    } else if (a == "--prediction-window") {
      config.limiter.prediction_window = ParseNumber(value(), a, 0.0, 0.5);
    } else if (a == "--prediction-span") {
      config.limiter.prediction_span = ParseNumber(value(), a, 0.0, 1.0);
    } else if (a == "--plan-iterations") {
      const double n = ParseNumber(value(), a, 0, 16);
      if (n != std::floor(n)) {
        std::cerr << "mimic-limiter-eval: " << a << " expects a whole number, got " << n << "\n";
        return 2;
      }
      config.limiter.plan_iterations = static_cast<int>(n);
    } else if (a == "--collision-guard") {
      config.collision_guard = ParseBool(value(), a);
    } else if (a == "--transitions") {
      config.transitions = ParseBool(value(), a);
    } else if (a == "--contacts") {
      contacts = true;
    } else if (a == "--per-joint") {
      per_joint = true;
    } else {
      std::cerr << "mimic-limiter-eval: unknown option '" << a << "'\n(see mimic-limiter-eval --help)\n";
      return 2;
    }
  }
  if (in.empty()) {
    std::cerr << "mimic-limiter-eval: --in: a joint trajectory CSV is required\n";
    return 2;
  }
  try {
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    const mimic::JointClip clip = mimic::ReadJointClipCsv(in, db);
    if (clip.num_frames() < 3) throw std::runtime_error(in + ": fewer than 3 frames");
    std::vector<int> joints;
    for (int j = 0; j < db.num_joints(); ++j)
      if (db.joint(j).mocap) joints.push_back(j);
    if (contacts) {
      mimic::CollisionChecker checker(db);
      std::map<std::string, std::pair<int, double>> pairs;
      for (int k = 0; k < clip.num_frames(); ++k) {
        for (const mimic::ShapeContact& c : checker.Contacts(clip.theta[k], 0.0)) {
          auto& p = pairs[c.body1 + " - " + c.body2];
          ++p.first;
          p.second = std::min(p.second, c.distance);
        }
      }
      std::printf("the performer's stream in self-contact (DB's shapes), frames and deepest:\n");
      for (const auto& [name, p] : pairs) std::printf("  %-36s %6d frames, %6.1f mm\n", name.c_str(), p.first, -p.second * 1e3);
    }
    const double rate = clip.rate_hz();
    config.limiter.nominal_period = std::min(1.0 / rate, config.limiter.timeout);
    std::printf("%s: %d frames, %.2f Hz, %.1f s; tracker horizon %.3f s, prediction window %.3f s, span %.3f s, "
                "plan iterations %d; collision guard %s, transitions %s\n",
                in.c_str(), clip.num_frames(), rate, clip.duration(), config.limiter.horizon,
                config.limiter.prediction_window, config.limiter.prediction_span, config.limiter.plan_iterations,
                config.collision_guard ? "on" : "off", config.transitions ? "on" : "off");
    std::printf("%8s %9s %9s %8s %9s %-18s %7s %6s %6s %6s %9s %9s\n", "preview", "rms0_deg", "best_deg", "lag_ms",
                "max_deg", "(joint)", "ratio", "uncmd", "trans", "guard", "contacts", "step_p99");
    for (double preview : previews) {
      mimic::nodes::LimiterCoreConfig c = config;
      c.limiter.preview = preview;
      const Result r = Evaluate(db, clip, c, joints);
      char ratio[32] = "-";
      if (bound > 0) std::snprintf(ratio, sizeof ratio, "%.2fx", r.rms_best * kDeg / bound);
      std::printf("%8.3f %9.3f %9.3f %8.0f %9.2f %-18s %7s %6ld %6llu %6llu %4ld/%-4ld %7.1fus\n", preview,
                  r.rms0 * kDeg, r.rms_best * kDeg, r.best_lag * 1e3, r.max_err * kDeg, ("(" + r.max_joint + ")").c_str(),
                  ratio, r.frames - r.commanded, static_cast<unsigned long long>(r.transitions),
                  static_cast<unsigned long long>(r.guard), r.contacts, r.performer_contacts, r.step_p99);
      // the joints, worst first
      std::vector<size_t> order(joints.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return r.joint_rms0[a] > r.joint_rms0[b]; });
      const size_t shown = per_joint ? order.size() : std::min<size_t>(5, order.size());
      std::printf("         joints rms0/best/max deg:");
      for (size_t k = 0; k < shown; ++k) {
        const size_t i = order[k];
        std::printf(" %s %.2f/%.2f/%.1f", db.joint(joints[i]).name.c_str(), r.joint_rms0[i] * kDeg,
                    r.joint_rms_best[i] * kDeg, r.joint_max[i] * kDeg);
      }
      std::printf("\n         step p50 %.1f us, p99 %.1f us, max %.1f us; planned steps %llu (%llu solver iterations); "
                  "out of order %llu; deepest contact %.1f mm (performer %.1f mm); guard unresolved %llu; joint jumps in place %llu, "
                  "with the links' speed kept %llu\n",
                  r.step_p50, r.step_p99, r.step_max, static_cast<unsigned long long>(r.planned),
                  static_cast<unsigned long long>(r.iterations),
                  static_cast<unsigned long long>(r.out_of_order), -r.deepest * 1e3, -r.performer_deepest * 1e3,
                  static_cast<unsigned long long>(r.guard_unresolved), static_cast<unsigned long long>(r.in_place),
                  static_cast<unsigned long long>(r.fast_steps));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::cerr << "mimic-limiter-eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
