#include "core/calibration/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "core/calibration/anthropometry.h"
#include "core/calibration/marker_check.h"
#include "core/calibration/plausibility.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/model/reference_pose.h"

namespace mimic {
namespace {

constexpr double kDbShoulderToFloor = 1.51;  // m: DB's B above the floor at zero configuration
constexpr double kMarkerAboveFloor = 0.05;   // m: foot markers stand about this high

Eigen::VectorXd LoadPose(const KinematicModel& model, const std::string& pose) {
  try {
    return ReferencePose(model, pose);
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(e.what());
  }
}

FrameWindow ReferenceWindow(const MarkerTrial& trial, const LabelledMarkers& markers, const CalibrationOptions& o) {
  if (o.zero_first < 0 && o.zero_last < 0) {
    return FindReferenceWindow(trial, markers, o.reference_pose, o.min_reference_seconds);
  }
  FrameWindow w;
  w.first = o.zero_first;
  w.last = o.zero_last < 0 ? trial.num_frames() - 1 : o.zero_last;
  if (w.first < 0 || w.last >= trial.num_frames() || w.first > w.last) {
    throw CalibrationError(trial.source + ": reference frames " + std::to_string(trial.first_frame + w.first) + "-" +
                           std::to_string(trial.first_frame + w.last) + " are outside the trial (" +
                           std::to_string(trial.first_frame) + "-" +
                           std::to_string(trial.first_frame + trial.num_frames() - 1) + ")");
  }
  const std::string problem = ReferencePoseProblem(trial, markers, w.first, w.last, o.reference_pose);
  if (!problem.empty()) {
    throw CalibrationError(trial.source + ": reference frames " + std::to_string(trial.first_frame + w.first) + "-" +
                           std::to_string(trial.first_frame + w.last) + " are not the '" + o.reference_pose +
                           "' pose: " + problem);
  }
  return w;
}

void Log(const CalibrationOptions& o, const std::string& line) {
  if (o.log) o.log(line);
}

// Options with reference_pose "auto" resolved: of the named poses the performer holds in a still
// window of the reference trial (or of its frames given), the one with the stillest window (zero,
// tpose, apose on a tie). Throws CalibrationError with each pose's problem when none is held.
CalibrationOptions ResolvePose(const MarkerTrial& trial, const LabelledMarkers& markers, const CalibrationOptions& o) {
  if (o.reference_pose != "auto") return o;
  CalibrationOptions out = o;
  std::string best, problems;
  double best_speed = 0.0;
  for (const char* pose : {"zero", "tpose", "apose"}) {
    out.reference_pose = pose;
    try {
      const FrameWindow w = ReferenceWindow(trial, markers, out);
      if (best.empty() || w.mean_speed < best_speed) {
        best = pose;
        best_speed = w.mean_speed;
      }
    } catch (const CalibrationError& e) {
      problems += std::string(problems.empty() ? "" : "; ") + pose + ": " + e.what();
    }
  }
  if (best.empty()) throw CalibrationError("the reference trial holds none of the poses zero, tpose, apose: " + problems);
  out.reference_pose = best;
  Log(o, "reference pose: " + best + " (detected: the stillest window that holds a named pose)");
  return out;
}

// Harrington's hip joint centres (anthropometry.h) where the ROM trial cannot locate the hips:
// gait trials abduct the hips too little for the lateral coordinate of the hip-abduction axis
// (Piazza et al. 2004), so that axis is held at the prediction instead of estimated. The hip
// flexion axis, which walking and running move through 40 deg and more, is estimated from it.
void SeedHipAxes(KinematicModel& model, const ZeroConfiguration& zero, const LabelledMarkers& markers,
                 const MarkerTrial& rom, int first, int last, const CalibrationOptions& o,
                 AxisEstimationOptions& axes, CalibrationNotes& note) {
  const std::optional<PelvisLandmarks> pelvis = FindPelvisLandmarks(zero, markers);
  if (!pelvis) return;
  // mirrored legs (axes.symmetric) are mirrored about the plane of these same centres
  // (PelvisMidPlane), so the pair held is consistent with the mirror as it is
  const std::array<Eigen::Vector3d, 2> hjc = HarringtonHipCentres(*pelvis);
  const std::array<double, 2> range = HipAbductionRange(rom, first, last, zero, markers, hjc);
  note.hip_abduction_range_deg = range;
  char line[320];
  for (int side = 0; side < 2; ++side) {
    const std::string p = side == 0 ? "l_" : "r_";
    if (range[side] >= o.min_hip_abduction_range_deg) continue;
    for (const std::string& joint : {p + "hip_flex", p + "hip_abd"}) {
      const int j = model.JointIndex(joint);
      if (j >= 0) model.SetAxisPoint(j, hjc[side]);
    }
    axes.held_joints.push_back(p + "hip_abd");
    note.held_joints.push_back(p + "hip_abd");
    std::snprintf(line, sizeof(line), "%s hip: abducted through only %.1f deg in the ROM trial (%.0f needed to locate it): "
                  "hip_abd axis held at the hip centre predicted from the pelvis markers (Harrington 2007; "
                  "pelvis width %.3f m, hip width %.3f m)", side == 0 ? "left" : "right", range[side],
                  o.min_hip_abduction_range_deg, pelvis->width(), (hjc[0] - hjc[1]).norm());
    Log(o, line);
  }
}

}  // namespace

void ScaleDbAxesToPerformer(KinematicModel& model, const ZeroConfiguration& zero, const LabelledMarkers& markers) {
  // the performer's shoulder height above the foot markers against DB's
  double feet = 0.0;
  int n = 0;
  for (int i = 0; i < markers.size(); ++i) {
    if (zero.seen[i] && (markers.parts[i] == BodyPart::kLeftFoot || markers.parts[i] == BodyPart::kRightFoot)) {
      feet += zero.p_ref_B[i].z();
      ++n;
    }
  }
  const double scale = n ? (-feet / n) / (kDbShoulderToFloor - kMarkerAboveFloor) : 1.0;
  for (int j = 0; j < model.num_joints(); ++j) model.SetAxisPoint(j, scale * model.joint(j).q_B);
}

PerformerModel Calibrate(const KinematicModel& db, const MarkerTrial& zero_trial, const LabelledMarkers& markers_in,
                         const MarkerTrial& rom_trial_in, const LabelledMarkers& rom_markers_in,
                         const CalibrationOptions& options, CalibrationNotes* notes) {
  if (rom_markers_in.names != markers_in.names || rom_markers_in.parts != markers_in.parts) {
    throw CalibrationError(rom_trial_in.source + ": its markers are not those of the reference trial " + zero_trial.source);
  }
  const CalibrationOptions o = ResolvePose(zero_trial, markers_in, options);
  const Eigen::VectorXd theta_ref = LoadPose(db, o.reference_pose);
  CalibrationNotes local_notes;
  CalibrationNotes& note = notes ? *notes : local_notes;
  note = CalibrationNotes{};

  // Section 3: the reference window, B, and the markers in B
  LabelledMarkers markers = markers_in, rom_markers = rom_markers_in;
  const FrameWindow window = ReferenceWindow(zero_trial, markers, o);
  Log(o, "reference: " + zero_trial.source + " frames " + std::to_string(zero_trial.first_frame + window.first) + "-" +
             std::to_string(zero_trial.first_frame + window.last) + (window.automatic ? " (stillest '" + o.reference_pose + "' window)" : ""));
  ZeroConfiguration zero = MeasureZeroConfiguration(zero_trial, markers, window);
  const int first = o.rom_first < 0 ? 0 : o.rom_first;
  const int last = o.rom_last < 0 ? rom_trial_in.num_frames() - 1 : o.rom_last;

  // markers whose label cannot be right in the ROM trial: out of the frames where they are wrong,
  // out of the model when that is most of their frames
  MarkerTrial rom_masked;
  const MarkerTrial* rom = &rom_trial_in;
  std::vector<int> drop;
  for (const MarkerOutlier& out : FindMarkerOutliers(rom_trial_in, first, last, rom_markers, zero)) {
    const std::string finding = out.Describe(rom_markers);
    if (2 * out.frames_bad > out.frames_seen) {
      if (out.marker == rom_markers.left_shoulder || out.marker == rom_markers.right_shoulder) {
        throw CalibrationError(rom_trial_in.source + ": shoulder marker " + finding +
                               ": mislabelled? The body frame of Eq. 4-6 needs it: fix the labels");
      }
      drop.push_back(out.marker);
      note.left_out.push_back(finding);
      Log(o, "warning: left out marker " + finding + ": mislabelled? (--marker " + rom_markers.names[out.marker] +
                 "=off leaves it out explicitly)");
      continue;
    }
    if (rom == &rom_trial_in) {
      rom_masked = rom_trial_in;
      rom = &rom_masked;
    }
    for (int f : out.bad_frames) rom_masked.frames[f].col(rom_markers.columns[out.marker]).setConstant(kMissing);
    note.masked.push_back(finding);
    Log(o, "warning: marker " + finding + ": left out of those frames");
  }
  if (!drop.empty()) {
    markers = WithoutMarkers(markers, drop);
    rom_markers = WithoutMarkers(rom_markers, drop);
    zero = MeasureZeroConfiguration(zero_trial, markers, window);
  }
  for (const std::string& w : zero.warnings) Log(o, "warning: " + w);
  const MarkerTrial& rom_trial = *rom;
  note.noise = RigidBodyNoise(rom_trial, first, last, rom_markers, zero);

  // Section 4: axis locations, starting from DB scaled to the performer
  PerformerModel model;
  model.name = "performer";
  model.kinematics = db;
  ScaleDbAxesToPerformer(model.kinematics, zero, markers);
  AxisEstimationOptions axes = o.axes;
  SeedHipAxes(model.kinematics, zero, rom_markers, rom_trial, first, last, o, axes, note);
  if (axes.symmetric) {
    // the pelvis's plane against B's x-z plane: the hips' midpoint off it, tilt (about x), turn (about z)
    const MidPlane plane = PelvisMidPlane(zero, rom_markers);
    const double mid = plane.point.y();
    const double tilt = std::atan2(plane.normal.z(), plane.normal.y()) * 180.0 / M_PI;
    const double turn = std::atan2(-plane.normal.x(), plane.normal.y()) * 180.0 / M_PI;
    char line[260];
    std::snprintf(line, sizeof(line), "symmetric: arms mirrored about B's x-z plane, legs about the pelvis's mid-plane: "
                  "the hips' midpoint %.1f mm %s of B's, the pelvis tilted %.1f deg (%s side up), turned %.1f deg "
                  "(%s side forward)", std::abs(mid) * 1e3, mid >= 0.0 ? "left" : "right", std::abs(tilt),
                  tilt >= 0.0 ? "left" : "right", std::abs(turn), turn >= 0.0 ? "right" : "left");
    Log(o, line);
  }
  if (!axes.progress) axes.progress = o.log;
  const AxisEstimationResult r = EstimateAxisLocations(model.kinematics, zero, rom_markers, theta_ref, rom_trial, first, last, axes);
  for (const std::string& w : r.warnings) Log(o, "warning: " + w);

  // Eq. 7 with the estimated axes
  const std::vector<Eigen::Vector3d> y = SetPartFramesAndLocalCoordinates(model.kinematics, zero, markers, theta_ref);
  for (int i = 0; i < markers.size(); ++i) {
    if (zero.seen[i]) model.markers.push_back({markers.names[i], markers.parts[i], y[i]});
  }
  PlaceWristAxes(model);
  model.chains = r.chains;
  model.solver_report = r.summary;
  model.X_world_B_zero = zero.X_world_B;
  model.source.zero_file = zero_trial.source;
  model.source.zero_first = zero_trial.first_frame + window.first;
  model.source.zero_last = zero_trial.first_frame + window.last;
  model.source.reference_pose = o.reference_pose;
  model.source.rom_file = rom_trial.source;
  model.source.rom_first = rom_trial.first_frame + first;
  model.source.rom_last = rom_trial.first_frame + last;
  model.source.markerset = o.markerset;
  return model;
}

PerformerModel ReuseModel(const PerformerModel& previous, const MarkerTrial& zero_trial, const LabelledMarkers& markers,
                          const CalibrationOptions& options) {
  const CalibrationOptions o = ResolvePose(zero_trial, markers, options);
  const Eigen::VectorXd theta_ref = LoadPose(previous.kinematics, o.reference_pose);
  const FrameWindow window = ReferenceWindow(zero_trial, markers, o);
  const ZeroConfiguration zero = MeasureZeroConfiguration(zero_trial, markers, window);
  for (const std::string& w : zero.warnings) Log(o, "warning: " + w);
  PerformerModel model = previous;
  model.markers.clear();
  const std::vector<Eigen::Vector3d> y = SetPartFramesAndLocalCoordinates(model.kinematics, zero, markers, theta_ref);
  for (int i = 0; i < markers.size(); ++i) {
    if (zero.seen[i]) model.markers.push_back({markers.names[i], markers.parts[i], y[i]});
  }
  model.X_world_B_zero = zero.X_world_B;
  model.source.reused_model = previous.source.zero_file.empty() ? previous.name : previous.source.zero_file;
  model.source.zero_file = zero_trial.source;
  model.source.zero_first = zero_trial.first_frame + window.first;
  model.source.zero_last = zero_trial.first_frame + window.last;
  model.source.reference_pose = o.reference_pose;
  if (!o.markerset.empty()) model.source.markerset = o.markerset;
  return model;
}

LabelledMarkers LabelsFromModel(const PerformerModel& model, const MarkerTrial& trial, const std::string& left,
                                const std::string& right) {
  LabelledMarkers out;
  for (const ModelMarker& m : model.markers) {
    out.names.push_back(m.name);
    out.parts.push_back(m.part);
    out.columns.push_back(trial.MarkerIndexByName(m.name));
    if (m.name == left) out.left_shoulder = out.size() - 1;
    if (m.name == right) out.right_shoulder = out.size() - 1;
  }
  return out;
}

namespace {

// The centre of a multi-axis joint: each axis gives two coordinates; coordinates given twice are
// averaged.
Eigen::Vector3d JointCentre(const KinematicModel& m, std::initializer_list<const char*> joints) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  for (const char* name : joints) {
    const int j = m.JointIndex(name);
    if (j < 0) continue;
    for (int a : m.joint(j).free_axes()) {
      sum[a] += m.joint(j).q_B[a];
      n[a] += 1.0;
    }
  }
  for (int a = 0; a < 3; ++a) sum[a] = n[a] > 0 ? sum[a] / n[a] : 0.0;
  return sum;
}

double Sagittal(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::hypot(a.x() - b.x(), a.z() - b.z()); }

}  // namespace

SegmentLengths MeasureSegments(const KinematicModel& m) {
  SegmentLengths s;
  for (int side = 0; side < 2; ++side) {
    const std::string p = side == 0 ? "l_" : "r_";
    const Eigen::Vector3d sh = JointCentre(m, {(p + "shoulder_flex").c_str(), (p + "shoulder_abd").c_str(), (p + "shoulder_rot").c_str()});
    const Eigen::Vector3d el = JointCentre(m, {(p + "elbow").c_str()});
    const Eigen::Vector3d wr = JointCentre(m, {(p + "wrist_flex").c_str(), (p + "wrist_dev").c_str()});
    const Eigen::Vector3d hp = JointCentre(m, {(p + "hip_flex").c_str(), (p + "hip_abd").c_str()});
    const Eigen::Vector3d kn = JointCentre(m, {(p + "knee").c_str()});
    const Eigen::Vector3d an = JointCentre(m, {(p + "ankle").c_str()});
    s.upper_arm[side] = Sagittal(sh, el);
    s.forearm[side] = Sagittal(el, wr);
    s.thigh[side] = Sagittal(hp, kn);
    s.shank[side] = Sagittal(kn, an);
  }
  s.shoulder_width = JointCentre(m, {"l_shoulder_abd", "l_shoulder_rot"}).y() - JointCentre(m, {"r_shoulder_abd", "r_shoulder_rot"}).y();
  s.hip_width = JointCentre(m, {"l_hip_abd"}).y() - JointCentre(m, {"r_hip_abd"}).y();
  return s;
}

void PlaceWristAxes(PerformerModel& model) {
  KinematicModel& k = model.kinematics;
  for (const char* side : {"l_", "r_"}) {
    const std::string p = side;
    const int elbow = k.JointIndex(p + "elbow");
    if (elbow < 0) continue;
    const BodyPart lower = p == "l_" ? BodyPart::kLeftLowerArm : BodyPart::kRightLowerArm;
    const Eigen::Vector3d e = k.joint(elbow).q_B;
    std::vector<std::pair<double, Eigen::Vector3d>> pts;  // distance from the elbow axis, position
    for (const ModelMarker& mk : model.markers) {
      if (mk.part != lower) continue;
      const Eigen::Vector3d p0 = k.G(lower) * mk.y_part;
      pts.emplace_back(Sagittal(p0, e), p0);
    }
    if (pts.size() < 2) continue;
    std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    const Eigen::Vector3d wrist = 0.5 * (pts[0].second + pts[1].second);
    for (const std::string& name : {p + "wrist_flex", p + "wrist_dev"}) {
      const int j = k.JointIndex(name);
      if (j >= 0) k.SetAxisPoint(j, wrist);
    }
  }
}

LabelledMarkers LabelsFromMarkerSet(const MarkerSet& set, const MarkerMapping& mapping) {
  LabelledMarkers out;
  for (int m = 0; m < set.num_markers(); ++m) {
    if (m < static_cast<int>(set.off.size()) && set.off[m]) continue;  // switched off: as if absent
    if (m == set.left_shoulder) out.left_shoulder = out.size();
    if (m == set.right_shoulder) out.right_shoulder = out.size();
    out.names.push_back(set.markers[m]);
    out.parts.push_back(set.marker_parts[m]);
    out.columns.push_back(mapping.marker_column[m]);
    out.weights.push_back(m < static_cast<int>(set.weight.size()) ? set.weight[m] : 1.0);
  }
  return out;
}

}  // namespace mimic
