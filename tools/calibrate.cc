// mimic-calibrate: builds a performer model from a zero-configuration (reference) trial and a
// range-of-motion trial (paper Sections 3-5), or re-uses an earlier model's axes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/calibration/plausibility.h"
#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
#include "core/model/performer_model.h"
#include "core/resources/resource_path.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-calibrate --markerset NAME|PATH --zero FILE[:FIRST-LAST] [--pose NAME|FILE]
                       (--rom FILE[:FIRST-LAST] | --reuse MODEL) --out MODEL.yaml [options]

Builds a model of the performer with DB's structure at the performer's dimensions (paper
Sections 3-5) and writes it as YAML (atomically), with a scaled URDF beside it.

  --markerset NAME|PATH  marker set (shipped: cmu, opensim, plug_in_gait, synthetic; or a YAML file)
  --marker NAME=off|on|W this trial: leave a marker out, put it back, or weigh its residual by W
                         (repeatable; overrides the marker set's weights and off list)
  --zero FILE[:A-B]      reference trial, C3D or TRC; frames A-B in the file's numbering
                         (default: the stillest 0.5 s window in the reference pose, reported)
  --pose NAME|FILE       reference pose: zero (DB's zero, arms down), tpose, apose, a YAML file
                         of joint angles in degrees, or auto (default): the named pose held in
                         the stillest window, reported
  --rom FILE[:A-B]       range-of-motion trial (may be the zero trial's file; default all frames)
  --reuse MODEL          keep the axis locations of an earlier model (Section 5); no --rom
  --symmetric            left and right axis locations mirror each other
  --robust MM            Huber loss of this scale (mm) on marker residuals (outliers)
  --step N               use every N-th ROM frame (default 1)
  --limit-margin DEG     widen the human limits by this much during calibration (default 5)
  --threads N            chain problems solved at once (default 2)
  --out MODEL.yaml       the model file to write
  --urdf FILE            the scaled URDF (default: MODEL.urdf beside the model)
  --up auto|+x|-x|+y|-y|+z|-z
                         which axis of the files points up (default auto: detected from the head
                         and shoulder markers above the feet, and reported)
  --trc-y-up             the files are Y up (OpenSim): the same as --up +y
  --allow-implausible    write the model even when it is implausible (see below)
  -h, --help             this text

The model is judged before it is written: each chain's fit against the marker noise (12 x the
rigid-body residual of the parts with 3 markers) and the other chains (2.5 x their median), left
against right (10 %), segment lengths against
Winter's fractions of the stature (25 %), the hip width against Harrington's prediction from the
pelvis markers (25 %), the shoulder centres against the shoulder markers (20 %). The per-marker
residuals of the model over the ROM trial name the worst markers. A marker more than 0.25 m
farther from all its neighbours than in the reference is mislabelled: it is left out of those
frames, or of the model when that is most of its frames.

Exit status: 0 the model was written and is plausible; 1 bad input or the calibration failed;
2 bad usage; 4 the model is implausible (not written, unless --allow-implausible: then written,
still 4).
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

mimic::LabelledMarkers Match(const mimic::MarkerSet& set, mimic::MarkerTrial& trial, const std::string& up) {
  const mimic::MarkerMapping mapping = mimic::MatchLabels(set, trial.labels);
  using BP = mimic::BodyPart;
  std::vector<int> lower = mimic::PartColumns(set, mapping, {BP::kLeftFoot, BP::kRightFoot});
  if (lower.empty()) lower = mimic::PartColumns(set, mapping, {BP::kLeftLowerLeg, BP::kRightLowerLeg});
  std::cerr << mimic::OrientTrial(trial, up, mimic::PartColumns(set, mapping, {BP::kHead, BP::kTorso}), lower) << "\n";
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

void PrintTable(const mimic::PerformerModel& m, const mimic::ModelAssessment& a) {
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
    std::printf("\nChain fits (Section 4); marker noise %.2f mm (rigid-body residual of the parts with 3 markers)\n",
                a.noise * 1e3);
    std::printf("%-10s %8s %8s %12s %6s  %-15s %s\n", "chain", "frames", "skipped", "RMS (mm)", "iter", "termination",
                "verdict");
    for (const auto& [name, c] : m.chains) {
      std::string verdict;
      for (const mimic::ChainVerdict& v : a.chains) {
        if (v.chain == name) verdict = v.ok ? "ok" : "FAILED";
      }
      std::printf("%-10s %8d %8d %12.3f %6d  %-15s %s\n", name.c_str(), c.frames_used, c.frames_skipped,
                  c.rms_residual * 1000.0, c.iterations, c.termination.c_str(), verdict.c_str());
    }
    for (const mimic::ChainVerdict& v : a.chains) std::printf("  %s: %s\n", v.chain.c_str(), v.text.c_str());
  }
}

// The model's residual at every marker over the ROM trial (the IK of mimic-convert), worst first;
// the dominant marker named, with the way to switch it off.
void PrintMarkerResiduals(const mimic::PerformerModel& model, const mimic::MarkerTrial& trial, const mimic::MarkerSet& set) {
  const std::vector<int> columns = mimic::ModelColumns(model, trial, &set);
  mimic::IkOptions ik;
  ik.max_rms_residual = 1.0;  // report every frame's fit, however bad
  const mimic::ConvertedTrial converted = mimic::ConvertTrial(model, trial, columns, ik);
  std::vector<mimic::MarkerResidualStats> stats = mimic::MarkerResiduals(model, trial, columns, converted);
  const mimic::ConvertSummary summary = mimic::Summarise(converted, model.kinematics, ik.bounds);
  std::printf("\nMarker residuals of the model over %s (per-frame IK, unit weights)\n", trial.source.c_str());
  if (summary.solved() == 0) {
    std::printf("  every one of the %d frames failed: no residuals\n", summary.frames);
    return;
  }
  std::printf("  %d of %d frames solved; RMS per frame: median %.1f mm, 95th percentile %.1f mm, max %.1f mm; "
              "all markers %.1f mm\n", summary.solved(), summary.frames, summary.rms_median * 1e3,
              summary.rms_p95 * 1e3, summary.rms_max * 1e3, summary.rms_pooled * 1e3);
  std::stable_sort(stats.begin(), stats.end(), [](const auto& a, const auto& b) {
    const double ra = a.frames_solved ? a.rms : -1.0, rb = b.frames_solved ? b.rms : -1.0;
    return ra > rb;
  });
  std::printf("  %-16s %9s %9s %9s\n", "marker", "RMS (mm)", "max (mm)", "visible");
  for (const mimic::MarkerResidualStats& m : stats) {
    if (m.frames_solved == 0) {
      std::printf("  %-16s %9s %9s %8.0f%%\n", m.name.c_str(), "-", "-", 100.0 * m.visible);
    } else {
      std::printf("  %-16s %9.1f %9.1f %8.0f%%\n", m.name.c_str(), m.rms * 1e3, m.max * 1e3, 100.0 * m.visible);
    }
  }
  if (const auto dominant = mimic::DominantMarker(stats)) {
    std::printf("  %s dominates the residual (RMS %.1f mm): mislabelled or loose? --marker %s=off leaves it out\n",
                dominant->name.c_str(), dominant->rms * 1e3, dominant->name.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string markerset, pose = "auto", out, urdf, reuse, up = "auto";
  std::vector<std::string> overrides;
  bool allow_implausible = false;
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
      else if (a == "--trc-y-up") up = "+y";
      else if (a == "--up") {
        up = value();
        if (up != "auto") mimic::RotationToZUp(up);  // throws std::invalid_argument naming the axis
      }
      else if (a == "--marker") overrides.push_back(value());
      else if (a == "--allow-implausible") allow_implausible = true;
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
    mimic::MarkerSet set = mimic::LoadMarkerSet(markerset);
    for (const std::string& w : set.warnings) std::cerr << "warning: " << w << "\n";
    for (const std::string& spec : overrides) mimic::ApplyMarkerOverride(set, spec);
    if (const std::vector<std::string> off = mimic::OffMarkers(set); !off.empty()) {
      std::string list;
      for (const std::string& m : off) list += (list.empty() ? "" : ", ") + m;
      std::cerr << "markers off: " << list << "\n";
    }
    opt.markerset = set.name;
    opt.reference_pose = pose;
    opt.log = [](const std::string& line) { std::cerr << line << "\n" << std::flush; };
    mimic::MarkerTrial zero_trial = mimic::ReadCaptureFile(zero.path, trc);
    for (const std::string& w : zero_trial.warnings) std::cerr << "warning: " << w << "\n";
    const mimic::LabelledMarkers zero_labels = Match(set, zero_trial, up);
    if (zero.first >= 0) {
      opt.zero_first = Index(zero_trial, zero.first, "--zero");
      opt.zero_last = Index(zero_trial, zero.last, "--zero");
    }
    mimic::PerformerModel model;
    mimic::CalibrationNotes notes;
    mimic::MarkerTrial rom_trial;
    if (!reuse.empty()) {
      const mimic::PerformerModel previous = mimic::LoadPerformerModel(reuse);
      model = mimic::ReuseModel(previous, zero_trial, zero_labels, opt);
      model.source.reused_model = reuse;
    } else {
      rom_trial = rom.path == zero.path ? zero_trial : mimic::ReadCaptureFile(rom.path, trc);
      if (rom.path != zero.path) {
        for (const std::string& w : rom_trial.warnings) std::cerr << "warning: " << w << "\n";
      }
      const mimic::LabelledMarkers rom_labels = rom.path == zero.path ? zero_labels : Match(set, rom_trial, up);
      if (rom.first >= 0) {
        opt.rom_first = Index(rom_trial, rom.first, "--rom");
        opt.rom_last = Index(rom_trial, rom.last, "--rom");
      }
      std::cerr << "solving axis locations from " << rom_trial.source << " ...\n";
      model = mimic::Calibrate(mimic::KinematicModel::Db(), zero_trial, zero_labels, rom_trial, rom_labels, opt, &notes);
    }
    model.name = std::filesystem::path(out).stem().string();
    const mimic::ModelAssessment assessment = mimic::AssessModel(model, notes.noise);
    PrintTable(model, assessment);
    for (const std::string& held : notes.held_joints) {
      std::printf("  %s: located from the pelvis markers (Harrington 2007), not from the ROM trial\n", held.c_str());
    }
    for (const std::string& left_out : notes.left_out) std::printf("  left out: %s\n", left_out.c_str());
    if (!rom_trial.frames.empty()) PrintMarkerResiduals(model, rom_trial, set);
    const mimic::SegmentLengths seg = mimic::MeasureSegments(model.kinematics);
    std::printf("\nSegments (m, between joint centres)    left    right\n");
    std::printf("  upper arm (shoulder-elbow)         %6.3f  %6.3f\n", seg.upper_arm[0], seg.upper_arm[1]);
    std::printf("  forearm (elbow-wrist markers)      %6.3f  %6.3f\n", seg.forearm[0], seg.forearm[1]);
    std::printf("  thigh (hip-knee)                   %6.3f  %6.3f\n", seg.thigh[0], seg.thigh[1]);
    std::printf("  shank (knee-ankle)                 %6.3f  %6.3f\n", seg.shank[0], seg.shank[1]);
    std::printf("  shoulder width %.3f, hip width %.3f\n", seg.shoulder_width, seg.hip_width);
    if (assessment.stature) std::printf("  stature about %.2f m (shoulder height / 0.818, Winter 2009)\n", *assessment.stature);
    for (const std::string& n : assessment.notes) std::printf("  note: %s\n", n.c_str());
    if (!assessment.plausible()) {
      std::fflush(stdout);
      std::cerr << "\nmimic-calibrate: the model is implausible:\n";
      for (const std::string& p : assessment.problems) std::cerr << "  - " << p << "\n";
      if (!allow_implausible) {
        std::cerr << "not written (--allow-implausible writes it anyway)\n";
        return 4;
      }
    }
    mimic::SavePerformerModel(model, out);
    if (urdf.empty()) urdf = (std::filesystem::path(out).replace_extension(".urdf")).string();
    mimic::WritePerformerUrdf(model, mimic::ResourcePath("sim/db/db.urdf"), urdf);
    std::printf("\nwrote %s and %s%s\n", out.c_str(), urdf.c_str(), assessment.plausible() ? "" : " (implausible)");
    return assessment.plausible() ? 0 : 4;
  } catch (const std::exception& e) {
    std::cerr << "mimic-calibrate: " << e.what() << "\n";
    return 1;
  }
}
