// mimic-fidelity: how closely DB followed the performer in a recording (mimic-record): the plant's
// measured joint angles against the ik's body poses on the capture clock, RMS and max per mocap joint
// and overall at lag 0 and at the best constant lag, the lag, and the marker error of the robot's
// posture (DESIGN section 10). --joints-out writes the performer's stream as a joint trajectory CSV
// (mimic-convert's format) for the offline bound (mimic-feasible). For a `--joints` playback of a
// trajectory made from a performer's (mimic-feasible's optimum), --performer and --played compare
// the robot with the performer's own trajectory instead, and give the played one's distance from it
// over the same frames (tools/record_fidelity.h, PlaybackPerformer).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "core/fidelity/fidelity.h"
#include "core/kinematics/kinematic_model.h"
#include "nodes/flags.h"
#include "nodes/joint_playback.h"
#include "sim/planning/joint_clip.h"
#include "tools/record_fidelity.h"

namespace mn = mimic::nodes;
namespace mt = mimic::tools;

namespace {

/// The tool's configuration; the flags check the ranges, FidelityOptions::Validate the rest.
struct FidelityConfig {
  std::string in;          ///< recording
  std::string model;       ///< performer model file; empty: the recording's mimic/model
  std::string joints_out;  ///< joint trajectory CSV of the performer's stream; empty: none
  std::string table;       ///< per-joint CSV (deg); empty: none
  bool per_joint = false;  ///< print every joint
  std::string performer;   ///< a --joints playback: the performer's trajectory CSV; empty: none
  std::string played;      ///< and the trajectory CSV that was played
  double lead_in = mimic::nodes::JointPlaybackConfig{}.lead_in;  ///< the playback's lead-in, s
  mimic::FidelityOptions options;

  void Validate() const {
    if (in.empty()) throw std::invalid_argument("--in: the recording is required");
    if (performer.empty() != played.empty()) {
      throw std::invalid_argument("--performer and --played go together (a --joints playback of --played, made from --performer)");
    }
    options.Validate();
  }
};

constexpr double kDeg = 180.0 / M_PI;

void WriteTable(const mimic::FidelityReport& r, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << "joint,rms_lag0_deg,max_lag0_deg,rms_best_deg,max_best_deg\n";
  char buf[256];
  for (size_t i = 0; i < r.joints.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%s,%.4f,%.4f,%.4f,%.4f\n", r.joint_names[i].c_str(),
                  r.at_zero.joints[i].rms * kDeg, r.at_zero.joints[i].max * kDeg, r.at_best.joints[i].rms * kDeg,
                  r.at_best.joints[i].max * kDeg);
    out << buf;
  }
  std::snprintf(buf, sizeof(buf), "overall,%.4f,%.4f,%.4f,%.4f\n", r.at_zero.overall.rms * kDeg,
                r.at_zero.overall.max * kDeg, r.at_best.overall.rms * kDeg, r.at_best.overall.max * kDeg);
  out << buf;
}

int Run(const FidelityConfig& config) {
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  // a --joints playback: the performer's frames stand in for the played ones (same frames, same times)
  std::optional<mn::JointPlaybackCore> playback;
  mimic::JointClip performer;
  if (!config.played.empty()) {
    mn::JointPlaybackConfig pc;
    pc.joints = config.played;
    pc.lead_in = config.lead_in;
    playback.emplace(db, pc);
    performer = mimic::ReadJointClipCsv(config.performer, db);
    const mimic::JointClip& clip = playback->clip();
    if (performer.num_frames() != clip.num_frames()) {
      throw std::runtime_error(config.performer + ": " + std::to_string(performer.num_frames()) + " frames, " +
                               config.played + " " + std::to_string(clip.num_frames()) +
                               ": --played must be made from --performer, frame for frame");
    }
    for (int i = 0; i < clip.num_frames(); ++i) {
      if (std::abs(performer.time[i] - clip.time[i]) > 1e-6) {
        throw std::runtime_error(config.performer + " frame " + std::to_string(performer.frame[i]) + ": time " +
                                 std::to_string(performer.time[i]) + " s, " + config.played + " " +
                                 std::to_string(clip.time[i]) + " s: not the same frames");
      }
    }
  }
  const mt::RecordedFidelityInput in =
      mt::ReadFidelityInput(config.in, db.num_joints(), {playback ? &*playback : nullptr, &performer});
  const std::optional<mimic::PerformerModel> model = mt::FidelityModel(in, config.model);
  const mt::RecordedFidelity f = mt::AnalyseFidelity(db, in, model, config.options);

  std::printf("mimic-fidelity: %s\n", config.in.c_str());
  std::printf("  performer: %lld body poses (%lld failed, %lld non-finite, %lld of another size); robot: %lld plant "
              "states (%lld in the lead-in before the first tracking command)\n",
              static_cast<long long>(in.poses), static_cast<long long>(in.poses_failed),
              static_cast<long long>(in.poses_non_finite), static_cast<long long>(in.poses_wrong_size),
              static_cast<long long>(in.plant_states), static_cast<long long>(in.plant_lead_in));
  if (playback) {
    std::printf("  a --joints playback of %s (lead-in %.2f s, %lld poses left out): the robot against the "
                "performer's %s\n",
                config.played.c_str(), config.lead_in, static_cast<long long>(in.poses_lead_in),
                config.performer.c_str());
  }
  for (const std::string& line : mt::RecordedFidelityText(f)) std::printf("  %s\n", line.c_str());
  if (playback) {
    // the played trajectory against the performer over the robot's compared span: the offline
    // bound over the same frames, when the played one is mimic-feasible's optimum
    mimic::FidelityOptions same = config.options;
    same.lag_max = 0.0;
    const mimic::FidelityReport bound = mimic::CompareJointSeries(db, in.performer, in.played, mimic::MocapJoints(db), same);
    std::printf("  the played trajectory against the performer over the recorded poses: RMS %.3f deg, max %.2f deg "
                "(%lld poses)\n",
                bound.at_zero.overall.rms * kDeg, bound.at_zero.overall.max * kDeg,
                static_cast<long long>(bound.compared));
    std::printf("  robot / played: %.2f at lag 0, %.2f at the best lag\n",
                f.joints.at_zero.overall.rms / bound.at_zero.overall.rms,
                f.joints.at_best.overall.rms / bound.at_zero.overall.rms);
  }
  if (config.per_joint) {
    std::printf("  %-18s %9s %9s %9s %9s   (deg)\n", "joint", "RMS lag0", "max lag0", "RMS best", "max best");
    for (size_t i = 0; i < f.joints.joints.size(); ++i) {
      std::printf("  %-18s %9.2f %9.1f %9.2f %9.1f\n", f.joints.joint_names[i].c_str(),
                  f.joints.at_zero.joints[i].rms * kDeg, f.joints.at_zero.joints[i].max * kDeg,
                  f.joints.at_best.joints[i].rms * kDeg, f.joints.at_best.joints[i].max * kDeg);
    }
  }
  if (!config.table.empty()) {
    WriteTable(f.joints, config.table);
    std::printf("  per-joint table: %s\n", config.table.c_str());
  }
  if (!config.joints_out.empty()) {
    // the performer over the span the robot was compared on (and the lags before it)
    mt::WritePerformerJointsCsv(db, in, f.joints.first_ns - static_cast<int64_t>(config.options.lag_max * 1e9),
                                f.joints.last_ns, config.joints_out);
    std::printf("  performer's joint trajectory: %s\n", config.joints_out.c_str());
  }
  std::printf("%s\n", mt::FidelityMachineLine(f).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  FidelityConfig config;
  mn::Flags flags("mimic-fidelity",
                  "How closely DB followed the performer in a mimic-record recording: the plant's joint angles "
                  "against the ik's body poses on the capture clock (RMS, max per mocap joint and overall, at lag 0 "
                  "and at the best constant lag), and the marker error of the robot's posture.");
  flags.String("in", &config.in, "recording written by mimic-record (body_pose and plant_state; markers and model "
                                 "for the marker error)");
  flags.String("model", &config.model, "performer model file (default: the one the recording carries on mimic/model)");
  flags.Double("lag-max", &config.options.lag_max, "largest lag searched, s", 0, 10);
  flags.Double("lag-step", &config.options.lag_step, "step of the lag grid, s (the minimum is refined between steps)",
               1e-6, 1);
  flags.Double("max-gap", &config.options.max_gap, "body poses further apart are a gap, never interpolated across, s",
               1e-3, 10);
  flags.String("joints-out", &config.joints_out,
               "write the performer's stream as a joint trajectory CSV (mimic-convert's format), uniform in time");
  flags.String("table", &config.table, "write the per-joint figures as CSV (deg)");
  flags.Bool("per-joint", &config.per_joint, "print every joint's figures");
  flags.String("performer", &config.performer,
               "a --joints playback: the performer's joint trajectory CSV to compare the robot with, in place of "
               "the poses played (with --played)");
  flags.String("played", &config.played,
               "the joint trajectory CSV that mimic-replayer --joints played, made from --performer frame for "
               "frame (e.g. mimic-feasible's optimum)");
  flags.Double("lead-in", &config.lead_in, "the playback's lead-in, s (mimic-replayer --lead-in)", 0, 60);
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
    config.Validate();
  } catch (const std::exception& e) {
    std::cerr << "mimic-fidelity: " << e.what() << "\n";
    return 2;
  }
  try {
    return Run(config);
  } catch (const std::exception& e) {
    std::cerr << "mimic-fidelity: " << e.what() << "\n";
    return 1;
  }
}
