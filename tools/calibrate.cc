// mimic-calibrate: builds a performer model from a zero-configuration (reference) trial and a
// range-of-motion trial (paper Sections 3-5), or re-uses an earlier model's axes.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "core/calibration/calibrate.h"
#include "core/capture/capture_file.h"
#include "core/model/performer_model.h"
#include "core/resources/resource_path.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-calibrate --markerset NAME|PATH --zero FILE[:FIRST-LAST] [--pose NAME|FILE]
                       (--rom FILE[:FIRST-LAST] | --reuse MODEL) --out MODEL.yaml [options]

Builds a model of the performer with DB's structure at the performer's dimensions (paper
Sections 3-5) and writes it as YAML (atomically), with a scaled URDF beside it.

  --markerset NAME|PATH  marker set (shipped: cmu, plug_in_gait, synthetic; or a YAML file)
  --zero FILE[:A-B]      reference trial, C3D or TRC; frames A-B in the file's numbering
                         (default: the stillest 0.5 s window in the reference pose, reported)
  --pose NAME|FILE       reference pose: zero (DB's zero, arms down), tpose, apose, or a YAML
                         file of joint angles in degrees (default zero)
  --rom FILE[:A-B]       range-of-motion trial (may be the zero trial's file; default all frames)
  --reuse MODEL          keep the axis locations of an earlier model (Section 5); no --rom
  --symmetric            left and right axis locations mirror each other
  --robust MM            Huber loss of this scale (mm) on marker residuals (outliers)
  --step N               use every N-th ROM frame (default 1)
  --limit-margin DEG     widen the human limits by this much during calibration (default 5)
  --threads N            chain problems solved at once (default 2)
  --out MODEL.yaml       the model file to write
  --urdf FILE            the scaled URDF (default: MODEL.urdf beside the model)
  --trc-y-up             TRC input is Y up (OpenSim): rotate into mimic's z-up world
  -h, --help             this text
)";

struct FileRange {
  std::string path;
  int first = -1, last = -1;  // file numbering; -1: not given
};

FileRange ParseRange(const std::string& flag, const std::string& arg) {
  FileRange r{arg, -1, -1};
  const size_t colon = arg.rfind(':');
  if (colon == std::string::npos || colon == arg.size() - 1) return r;
  const std::string range = arg.substr(colon + 1);
  const size_t dash = range.find('-');
  char* end = nullptr;
  if (dash == std::string::npos) throw std::invalid_argument(flag + ": expected FILE:FIRST-LAST, got '" + arg + "'");
  const long a = std::strtol(range.c_str(), &end, 10);
  if (end != range.c_str() + dash) throw std::invalid_argument(flag + ": FIRST is not a frame number in '" + arg + "'");
  const long b = std::strtol(range.c_str() + dash + 1, &end, 10);
  if (*end != '\0' || b < a) throw std::invalid_argument(flag + ": LAST is not a frame number >= FIRST in '" + arg + "'");
  r.path = arg.substr(0, colon);
  r.first = static_cast<int>(a);
  r.last = static_cast<int>(b);
  return r;
}

// 0-based frame index of file frame number `n`, or throws naming the flag.
int Index(const mimic::MarkerTrial& t, int n, const std::string& flag) {
  const int i = n - t.first_frame;
  if (i < 0 || i >= t.num_frames()) {
    throw std::invalid_argument(flag + ": frame " + std::to_string(n) + " is outside " + t.source + " (frames " +
                                std::to_string(t.first_frame) + "-" + std::to_string(t.first_frame + t.num_frames() - 1) + ")");
  }
  return i;
}

mimic::LabelledMarkers Match(const mimic::MarkerSet& set, const mimic::MarkerTrial& trial) {
  const mimic::MarkerMapping mapping = mimic::MatchLabels(set, trial.labels);
  for (const std::string& w : mapping.warnings) std::cerr << "warning: " << w << "\n";
  if (mapping.num_matched() == 0) {
    throw std::invalid_argument(trial.source + ": no label matches a marker of the set " + set.name + " (" + set.source + ")");
  }
  if (!mapping.has_shoulders(set)) {
    throw std::invalid_argument(trial.source + ": the shoulder markers " + set.markers[set.left_shoulder] + " and " +
                                set.markers[set.right_shoulder] + " of the set " + set.name + " are not both in the trial");
  }
  return mimic::LabelsFromMarkerSet(set, mapping);
}

void PrintTable(const mimic::PerformerModel& m) {
  // the paper's Table 1: per joint, the location of each of its axes (mm, in B)
  std::printf("\nEstimated joint-axis locations (mm, body frame B; the coordinate along an axis is 0)\n");
  std::printf("%-18s %5s %10s %10s %10s\n", "joint", "axis", "x", "y", "z");
  for (const mimic::Joint& j : m.kinematics.joints()) {
    if (!j.mocap) continue;
    const char axis[] = {j.n_B[j.body_axis] > 0 ? '+' : '-', "xyz"[j.body_axis], '\0'};
    std::printf("%-18s %5s", j.name.c_str(), axis);
    for (int a = 0; a < 3; ++a) {
      if (a == j.body_axis) std::printf(" %10s", "-");
      else std::printf(" %10.2f", j.q_B[a] * 1000.0);
    }
    std::printf("\n");
  }
  if (!m.chains.empty()) {
    std::printf("\n%-10s %8s %8s %12s %6s  %s\n", "chain", "frames", "skipped", "RMS (mm)", "iter", "termination");
    for (const auto& [name, c] : m.chains) {
      std::printf("%-10s %8d %8d %12.3f %6d  %s\n", name.c_str(), c.frames_used, c.frames_skipped,
                  c.rms_residual * 1000.0, c.iterations, c.termination.c_str());
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string markerset, pose = "zero", out, urdf, reuse;
  FileRange zero, rom;
  mimic::CalibrationOptions opt;
  mimic::TrcOptions trc;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + ": needs a value");
        return argv[++i];
      };
      auto number = [&](double lo) {
        const std::string v = value();
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (*end != '\0' || !(x >= lo)) throw std::invalid_argument(a + ": '" + v + "' is not a number >= " + std::to_string(lo));
        return x;
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--markerset") markerset = value();
      else if (a == "--zero") zero = ParseRange(a, value());
      else if (a == "--rom") rom = ParseRange(a, value());
      else if (a == "--pose") pose = value();
      else if (a == "--reuse") reuse = value();
      else if (a == "--symmetric") opt.axes.symmetric = true;
      else if (a == "--robust") opt.axes.robust_loss = number(0.0) / 1000.0;
      else if (a == "--limit-margin") opt.axes.limit_margin_deg = number(0.0);
      else if (a == "--step") opt.axes.frame_step = static_cast<int>(number(1.0));
      else if (a == "--threads") opt.axes.num_threads = static_cast<int>(number(1.0));
      else if (a == "--out") out = value();
      else if (a == "--urdf") urdf = value();
      else if (a == "--trc-y-up") trc.y_up_to_z_up = true;
      else throw std::invalid_argument("unknown option '" + a + "'");
    }
    if (markerset.empty()) throw std::invalid_argument("--markerset is required");
    if (zero.path.empty()) throw std::invalid_argument("--zero is required");
    if (out.empty()) throw std::invalid_argument("--out is required");
    if (rom.path.empty() == reuse.empty()) throw std::invalid_argument("give exactly one of --rom and --reuse");
  } catch (const std::invalid_argument& e) {
    std::cerr << "mimic-calibrate: " << e.what() << "\n(see mimic-calibrate --help)\n";
    return 2;
  }

  try {
    const mimic::MarkerSet set = mimic::LoadMarkerSet(markerset);
    for (const std::string& w : set.warnings) std::cerr << "warning: " << w << "\n";
    opt.markerset = set.name;
    opt.reference_pose = pose;
    opt.log = [](const std::string& line) { std::cerr << line << "\n" << std::flush; };
    const mimic::MarkerTrial zero_trial = mimic::ReadCaptureFile(zero.path, trc);
    for (const std::string& w : zero_trial.warnings) std::cerr << "warning: " << w << "\n";
    const mimic::LabelledMarkers zero_labels = Match(set, zero_trial);
    if (zero.first >= 0) {
      opt.zero_first = Index(zero_trial, zero.first, "--zero");
      opt.zero_last = Index(zero_trial, zero.last, "--zero");
    }
    mimic::PerformerModel model;
    if (!reuse.empty()) {
      const mimic::PerformerModel previous = mimic::LoadPerformerModel(reuse);
      model = mimic::ReuseModel(previous, zero_trial, zero_labels, opt);
      model.source.reused_model = reuse;
    } else {
      const mimic::MarkerTrial rom_trial =
          rom.path == zero.path ? zero_trial : mimic::ReadCaptureFile(rom.path, trc);
      if (rom.path != zero.path) {
        for (const std::string& w : rom_trial.warnings) std::cerr << "warning: " << w << "\n";
      }
      const mimic::LabelledMarkers rom_labels = rom.path == zero.path ? zero_labels : Match(set, rom_trial);
      if (rom.first >= 0) {
        opt.rom_first = Index(rom_trial, rom.first, "--rom");
        opt.rom_last = Index(rom_trial, rom.last, "--rom");
      }
      std::cerr << "solving axis locations from " << rom_trial.source << " ...\n";
      model = mimic::Calibrate(mimic::KinematicModel::Db(), zero_trial, zero_labels, rom_trial, rom_labels, opt);
    }
    model.name = std::filesystem::path(out).stem().string();
    PrintTable(model);
    const mimic::SegmentLengths seg = mimic::MeasureSegments(model.kinematics);
    std::printf("\nSegments (m, between joint centres)    left    right\n");
    std::printf("  upper arm (shoulder-elbow)         %6.3f  %6.3f\n", seg.upper_arm[0], seg.upper_arm[1]);
    std::printf("  forearm (elbow-wrist markers)      %6.3f  %6.3f\n", seg.forearm[0], seg.forearm[1]);
    std::printf("  thigh (hip-knee)                   %6.3f  %6.3f\n", seg.thigh[0], seg.thigh[1]);
    std::printf("  shank (knee-ankle)                 %6.3f  %6.3f\n", seg.shank[0], seg.shank[1]);
    std::printf("  shoulder width %.3f, hip width %.3f\n", seg.shoulder_width, seg.hip_width);
    mimic::SavePerformerModel(model, out);
    if (urdf.empty()) urdf = (std::filesystem::path(out).replace_extension(".urdf")).string();
    mimic::WritePerformerUrdf(model, mimic::ResourcePath("sim/db/db.urdf"), urdf);
    std::printf("\nwrote %s and %s\n", out.c_str(), urdf.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-calibrate: " << e.what() << "\n";
    return 1;
  }
}
