// mimic-convert: a marker trial in, DB's joint trajectory out (paper Section 6), offline, through
// the same estimator the ik node runs.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
#include "core/resources/resource_path.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-convert --model MODEL.yaml --in TRIAL.c3d|.trc --out JOINTS.csv [options]

Estimates the performer's root pose and DB's joint angles in every frame (warm-started bounded
least squares, paper Eq. 9-10; Section 6 initialiser on the first frame, after gaps and when the
residual jumps) and writes them as CSV: frame, time, rx ry rz (rad), dx dy dz (m), then the 30 DB
joints in the model's order (rad).

  --model FILE       performer model (mimic-calibrate)
  --in FILE          C3D or TRC trial
  --out FILE         joint trajectory CSV (written atomically)
  --limits human|db  joint-angle bounds: the performer's (default) or DB's stricter ones
  --markerset NAME   match the trial's labels through a marker set (aliases, prefixes), with its
                     marker weights and off list (default: labels matched by the model's names,
                     unit weights)
  --marker NAME=off|on|W
                     this trial: leave a marker out, put it back, or weigh its residual by W
                     (repeatable; needs --markerset or the set named in the model)
  --solver tiny|ceres
  --singularity-damping G
                     gain of the continuity prior near a gimbal lock (DB's shoulder at 90 deg
                     abduction; default 1, 0 turns it off): of near-equivalent solutions the one
                     nearest the previous frame
  --singularity-conditioning E
                     where the prior acts: the joint's smallest axis singular value below E, in
                     (0, 1) (default 0.2: the shoulder within 16 deg of 90 deg abduction)
  --singularity-release S
                     the prior's hold fades in time, over about S seconds after the joint leaves
                     the lock, so that a held split is let go over several frames, not in one
                     (default 0.05; 0: the hold follows the conditioning alone)
  --continuity-step RAD
                     random-walk prior on every joint: a step of RAD between frames costs as much
                     as one marker off by the RMS residual (default 0.25; 0 turns it off)
  --max-rms-mm MM    a frame whose RMS marker residual stays above this after re-initialisation
                     fails (default 50; real performers on DB's limited structure may need more)
  --report DIR       per-frame residual and iteration series (the paper's Fig. 4 and 5) as CSV,
                     and PNG plots when python3 with matplotlib is present
  --up auto|+x|-x|+y|-y|+z|-z
                     which axis of the trial points up (default auto: detected from the model's
                     head and shoulder markers above its foot markers, and reported)
  --trc-y-up         the trial is Y up (OpenSim): the same as --up +y
  -h, --help         this text

The summary gives the per-frame RMS marker residual (median, 95th percentile, max) and, per model
marker, its RMS and max residual and the share of frames it is visible in.
Exit status: 0 every frame solved; 3 some frames failed (or every frame: the summary says so);
1 bad input; 2 bad usage.
)";

void Progress(int done, int total) {
  static const bool tty = isatty(STDERR_FILENO);
  if (!tty) return;
  const int width = 40, filled = total ? width * done / total : width;
  std::fprintf(stderr, "\r[%.*s%*s] %d/%d frames", filled, "========================================", width - filled,
               "", done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string model_path, in, out, limits = "human", markerset, solver = "tiny", report, up = "auto";
  std::vector<std::string> overrides;
  double max_rms_mm = 50.0;
  double singularity_damping = mimic::IkOptions{}.singularity_damping;
  double singularity_conditioning = mimic::IkOptions{}.singularity_conditioning;
  double singularity_release = mimic::IkOptions{}.singularity_release_time;
  double continuity_step = mimic::IkOptions{}.continuity_step;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "mimic-convert: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    // a number flag's value into `out`; false (with the message) when it is not a number or not `ok`
    auto number = [&](double& out, bool (*ok)(double), const char* expected) {
      const std::string v = value();
      char* end = nullptr;
      out = std::strtod(v.c_str(), &end);
      if (end != v.c_str() && *end == '\0' && ok(out)) return true;
      std::cerr << "mimic-convert: " << a << ": expected " << expected << ", got '" << v << "'\n";
      return false;
    };
    auto non_negative = [](double x) { return x >= 0.0 && std::isfinite(x); };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--model") model_path = value();
    else if (a == "--in") in = value();
    else if (a == "--out") out = value();
    else if (a == "--limits") limits = value();
    else if (a == "--markerset") markerset = value();
    else if (a == "--solver") solver = value();
    else if (a == "--report") report = value();
    else if (a == "--max-rms-mm") {
      max_rms_mm = std::atof(value().c_str());
      if (!(max_rms_mm > 0)) {
        std::cerr << "mimic-convert: --max-rms-mm must be a positive number\n";
        return 2;
      }
    }
    else if (a == "--trc-y-up") up = "+y";
    else if (a == "--up") {
      up = value();
      if (up != "auto" && up != "+x" && up != "-x" && up != "+y" && up != "-y" && up != "+z" && up != "-z") {
        std::cerr << "mimic-convert: --up: expected auto, +x, -x, +y, -y, +z or -z, got '" << up << "'\n";
        return 2;
      }
    }
    else if (a == "--marker") overrides.push_back(value());
    else if (a == "--singularity-damping") {
      if (!number(singularity_damping, non_negative, "a number >= 0")) return 2;
    }
    else if (a == "--singularity-conditioning") {
      if (!number(singularity_conditioning, [](double x) { return x > 0.0 && x < 1.0; }, "a number in (0, 1)")) return 2;
    }
    else if (a == "--singularity-release") {
      if (!number(singularity_release, non_negative, "a number of seconds >= 0")) return 2;
    }
    else if (a == "--continuity-step") {
      if (!number(continuity_step, non_negative, "a number >= 0")) return 2;
    }
    else {
      std::cerr << "mimic-convert: unknown option '" << a << "'\n(see mimic-convert --help)\n";
      return 2;
    }
  }
  if (model_path.empty() || in.empty() || out.empty()) {
    std::cerr << "mimic-convert: --model, --in and --out are required\n(see mimic-convert --help)\n";
    return 2;
  }
  if (limits != "human" && limits != "db") {
    std::cerr << "mimic-convert: --limits: expected human or db, got '" << limits << "'\n";
    return 2;
  }
  if (solver != "tiny" && solver != "ceres") {
    std::cerr << "mimic-convert: --solver: expected tiny or ceres, got '" << solver << "'\n";
    return 2;
  }
  try {
    const mimic::PerformerModel model = mimic::LoadPerformerModel(model_path);
    mimic::MarkerTrial trial = mimic::ReadCaptureFile(in);
    for (const std::string& w : trial.warnings) std::cerr << "warning: " << w << "\n";
    std::unique_ptr<mimic::MarkerSet> set;
    if (markerset.empty() && !overrides.empty()) {
      if (model.source.markerset.empty()) throw std::runtime_error("--marker needs --markerset (the model names no marker set)");
      markerset = model.source.markerset;
    }
    if (!markerset.empty()) set = std::make_unique<mimic::MarkerSet>(mimic::LoadMarkerSet(markerset));
    for (const std::string& spec : overrides) mimic::ApplyMarkerOverride(*set, spec);
    std::vector<int> columns = mimic::ModelColumns(model, trial, set.get());

    // the up axis, from the model's head and shoulder markers above its foot markers
    std::vector<int> upper, lower;
    for (size_t i = 0; i < columns.size(); ++i) {
      const mimic::BodyPart p = model.markers[i].part;
      if (columns[i] < 0) continue;
      if (p == mimic::BodyPart::kHead || p == mimic::BodyPart::kTorso) upper.push_back(columns[i]);
      if (p == mimic::BodyPart::kLeftFoot || p == mimic::BodyPart::kRightFoot) lower.push_back(columns[i]);
    }
    std::cerr << mimic::OrientTrial(trial, up, upper, lower) << "\n";

    // the marker set's weights and off list (with this trial's overrides)
    mimic::IkOptions options;
    int missing = 0, off = 0;
    for (size_t i = 0; i < columns.size(); ++i) {
      const int k = set ? set->MarkerIndex(model.markers[i].name) : -1;
      if (k >= 0 && set->off[k]) {
        columns[i] = -1;
        ++off;
        std::cerr << "marker " << model.markers[i].name << " is off\n";
        continue;
      }
      if (columns[i] < 0) {
        std::cerr << "warning: " << in << " lacks the model's marker " << model.markers[i].name << "\n";
        ++missing;
      }
    }
    if (set) {
      options.marker_weights.assign(columns.size(), 1.0);
      for (size_t i = 0; i < columns.size(); ++i) {
        const int k = set->MarkerIndex(model.markers[i].name);
        if (k >= 0) options.marker_weights[i] = set->weight[k];
      }
      if (std::all_of(options.marker_weights.begin(), options.marker_weights.end(), [](double w) { return w == 1.0; })) {
        options.marker_weights.clear();
      }
    }
    options.bounds = limits == "db" ? mimic::IkBounds::kDb : mimic::IkBounds::kHuman;
    options.solver = solver == "ceres" ? mimic::IkSolver::kCeres : mimic::IkSolver::kTiny;
    options.max_rms_residual = max_rms_mm * 1e-3;
    options.singularity_damping = singularity_damping;
    options.singularity_conditioning = singularity_conditioning;
    options.singularity_release_time = singularity_release;
    options.continuity_step = continuity_step;
    const mimic::ConvertedTrial c = mimic::ConvertTrial(model, trial, columns, options, Progress);
    mimic::WriteJointsCsv(c, trial, model.kinematics, out);
    const mimic::ConvertSummary s = mimic::Summarise(c, model.kinematics, options.bounds);
    std::printf("%s: %d frames at %.1f Hz, %zu of %zu model markers%s\n", in.c_str(), s.frames, trial.rate_hz,
                columns.size() - missing - off, columns.size(),
                off ? (" (" + std::to_string(off) + " off)").c_str() : "");
    std::printf("  status: %d ok, %d re-initialised, %d held, %d failed\n", s.ok, s.reinitialised, s.held, s.failed);
    if (s.solved() == 0) {
      std::printf("  every frame failed: no marker residual (the model does not fit this trial: wrong model, marker set "
                  "or up axis?)\n");
    } else {
      std::printf("  marker RMS per frame: median %.2f mm, 95th percentile %.2f mm, max %.2f mm; over all markers "
                  "%.2f mm\n", s.rms_median * 1e3, s.rms_p95 * 1e3, s.rms_max * 1e3, s.rms_pooled * 1e3);
      std::printf("  marker residual (per-frame median): median %.2f mm, 95th percentile %.2f mm\n",
                  s.residual_median * 1e3, s.residual_p95 * 1e3);
      std::printf("  iterations per frame: median %.0f, mean %.1f (the paper: 7 and 10)\n", s.iterations_median,
                  s.iterations_mean);
    }
    std::printf("  solve time per frame: median %.1f us, p99 %.1f us\n", s.solve_median * 1e6, s.solve_p99 * 1e6);
    std::printf("  joints outside the %s limits: %d\n", limits.c_str(), s.joints_outside_limits);
    if (s.solved() > 0) {
      // per marker, worst first (unweighted residuals over the solved frames)
      std::vector<mimic::MarkerResidualStats> markers = mimic::MarkerResiduals(model, trial, columns, c, options.absurd_coordinate);
      std::stable_sort(markers.begin(), markers.end(), [](const auto& a, const auto& b) {
        return (a.frames_solved ? a.rms : -1.0) > (b.frames_solved ? b.rms : -1.0);
      });
      std::printf("  %-16s %9s %9s %8s\n", "marker", "RMS (mm)", "max (mm)", "visible");
      for (const mimic::MarkerResidualStats& m : markers) {
        if (m.frames_solved == 0) {
          std::printf("  %-16s %9s %9s %7.0f%%\n", m.name.c_str(), "-", "-", 100.0 * m.visible);
        } else {
          std::printf("  %-16s %9.1f %9.1f %7.0f%%\n", m.name.c_str(), m.rms * 1e3, m.max * 1e3, 100.0 * m.visible);
        }
      }
    }
    // flips (flip_detector.h): a jump of an angle that the markers of the parts it moves do not show
    std::printf("  steps above %.2f rad between frames: %d frames; flips (markers within %.0f mm): %d, %d of them "
                "at a re-initialisation\n",
                options.flips.angle_jump, s.jumps, options.flips.marker_travel * 1e3, s.flips, s.flips_reinitialised);
    for (int j = 0; j < model.kinematics.num_joints(); ++j) {
      if (s.jumps_per_joint[j] == 0) continue;
      std::printf("    %-16s %4d steps, %4d flips\n", model.kinematics.joint(j).name.c_str(), s.jumps_per_joint[j],
                  s.flips_per_joint[j]);
    }
    if (!s.flip_frames.empty()) {
      std::printf("  flip frames:");
      for (size_t k = 0; k < s.flip_frames.size() && k < 20; ++k) {
        std::printf(" %d", trial.first_frame + s.flip_frames[k]);
      }
      std::printf(s.flip_frames.size() > 20 ? " ...\n" : "\n");
    }
    // each flip's joints, its largest step and the root's turn (the torso's estimate turning while
    // the joints turn back against it shows as a turn of the root)
    for (size_t k = 0; k < s.flip_frames.size() && k < 20; ++k) {
      const mimic::IkResult& r = c.frames[s.flip_frames[k]];
      std::printf("    frame %d (%s): %s; largest step %.1f deg, the root turned %.1f deg\n",
                  trial.first_frame + s.flip_frames[k], r.status == mimic::IkStatus::kReinitialised ? "re-initialised" : "warm",
                  mimic::FlippedJointNames(model.kinematics, r.flipped).c_str(), s.flip_largest_steps[k] * 180.0 / M_PI,
                  s.flip_root_turns[k] * 180.0 / M_PI);
    }
    std::printf("wrote %s\n", out.c_str());
    if (!report.empty()) {
      std::filesystem::create_directories(report);
      const std::string series = report + "/ik_series.csv";
      mimic::WriteSeriesCsv(c, trial, series);
      std::printf("wrote %s\n", series.c_str());
      const std::string script = mimic::ResourcePath("tools/plot_ik_series.py");
      // Debian's python3 carries python3-matplotlib; another python3 first on PATH may not
      const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
      const std::string cmd = python + " '" + script + "' '" + series + "' '" + report + "'";
      std::fflush(stdout);
      if (std::system(cmd.c_str()) != 0) std::cerr << "mimic-convert: no plots (python3 with matplotlib needed)\n";
    }
    return s.failed > 0 ? 3 : 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-convert: " << e.what() << "\n";
    return 1;
  }
}
