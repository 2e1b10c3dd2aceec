#include "core/calibration/plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Geometry>

#include "core/calibration/anthropometry.h"
#include "core/calibration/calibrate.h"

namespace mimic {
namespace {

std::string Format(const char* format, auto... args) {
  char text[512];
  std::snprintf(text, sizeof(text), format, args...);
  return text;
}

// The model's markers at zero configuration as a reference trial would give them (legs, pelvis
// and trunk are at 0 in every reference pose, so their markers are where the reference had them).
void ModelAsReference(const PerformerModel& model, ZeroConfiguration& zero, LabelledMarkers& markers) {
  for (const ModelMarker& m : model.markers) {
    markers.names.push_back(m.name);
    markers.parts.push_back(m.part);
    markers.columns.push_back(-1);
    zero.p_ref_B.push_back(model.kinematics.G(m.part) * m.y_part);
    zero.seen.push_back(true);
  }
}

double RelativeDifference(double a, double b) { return std::abs(a - b) / std::max(1e-9, 0.5 * (a + b)); }

}  // namespace

double RigidBodyNoise(const MarkerTrial& trial, int first, int last, const LabelledMarkers& markers,
                      const ZeroConfiguration& zero) {
  std::vector<double> part_rms;
  for (BodyPart part : AllBodyParts()) {
    std::vector<int> members;
    for (int i = 0; i < markers.size(); ++i) {
      if (markers.parts[i] == part && zero.seen[i] && markers.columns[i] >= 0) members.push_back(i);
    }
    if (members.size() < 3) continue;
    double sum = 0.0;
    long n = 0;
    std::vector<int> seen;
    for (int f = std::max(0, first); f <= std::min(last, trial.num_frames() - 1); ++f) {
      seen.clear();
      for (int i : members) {
        if (markers.Position(trial, f, i).allFinite()) seen.push_back(i);
      }
      if (seen.size() < 3) continue;
      Eigen::Matrix3Xd src(3, seen.size()), dst(3, seen.size());
      for (size_t k = 0; k < seen.size(); ++k) {
        src.col(k) = zero.p_ref_B[seen[k]];
        dst.col(k) = markers.Position(trial, f, seen[k]);
      }
      const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
      const Eigen::Matrix3Xd fitted = (T.topLeftCorner<3, 3>() * src).colwise() + T.topRightCorner<3, 1>();
      sum += (fitted - dst).colwise().squaredNorm().sum();
      n += static_cast<long>(seen.size());
    }
    if (n > 0) part_rms.push_back(std::sqrt(sum / n));
  }
  if (part_rms.empty()) return 0.0;
  std::sort(part_rms.begin(), part_rms.end());
  return part_rms[part_rms.size() / 2];
}

ModelAssessment AssessModel(const PerformerModel& model, double noise, const PlausibilityOptions& o) {
  if (!(o.far_above_noise > 1.0)) throw std::invalid_argument("plausibility: far_above_noise must be > 1");
  if (!(o.far_above_chains > 1.0)) throw std::invalid_argument("plausibility: far_above_chains must be > 1");
  for (const auto& [name, value] : {std::pair{"side_difference", o.side_difference},
                                    {"segment_tolerance", o.segment_tolerance},
                                    {"hip_tolerance", o.hip_tolerance},
                                    {"shoulder_tolerance", o.shoulder_tolerance},
                                    {"spine_midline_tolerance", o.spine_midline_tolerance}}) {
    if (!(value > 0.0)) throw std::invalid_argument(std::string("plausibility: ") + name + " must be > 0");
  }
  if (!(o.noise_floor >= 0.0)) throw std::invalid_argument("plausibility: noise_floor must be >= 0");
  ModelAssessment a;
  if (noise > 0.0) noise = std::max(noise, o.noise_floor);
  a.noise = noise;

  // each chain's fit against the noise and against the other chains
  std::vector<double> chain_rms;
  for (const auto& [chain, report] : model.chains) chain_rms.push_back(report.rms_residual);
  std::sort(chain_rms.begin(), chain_rms.end());
  const double median_chain =
      chain_rms.empty() ? 0.0
                        : 0.5 * (chain_rms[(chain_rms.size() - 1) / 2] + chain_rms[chain_rms.size() / 2]);
  const double far = std::max(o.far_above_noise * noise, o.far_above_chains * median_chain);
  for (const auto& [chain, report] : model.chains) {
    ChainVerdict v;
    v.chain = chain;
    v.rms = report.rms_residual;
    if (report.termination == "NO_CONVERGENCE" || report.termination == "FAILURE") {
      v.ok = false;
      v.text = Format("did not converge (%s after %d iterations), RMS %.1f mm", report.termination.c_str(),
                      report.iterations, report.rms_residual * 1e3);
    } else if (noise > 0.0 && report.rms_residual > far) {
      v.ok = false;
      v.text = Format("RMS %.1f mm, %.0f x the marker noise of %.1f mm and %.1f x the chains' median of %.1f mm "
                      "(limit %.1f mm): the fit failed (a wrong basin, a mislabelled marker, or markers the chain "
                      "cannot follow)", report.rms_residual * 1e3, report.rms_residual / noise, noise * 1e3,
                      report.rms_residual / std::max(median_chain, 1e-12), median_chain * 1e3, far * 1e3);
    } else {
      v.text = noise > 0.0 ? Format("converged: RMS %.1f mm, %.1f x the marker noise of %.1f mm",
                                    report.rms_residual * 1e3, report.rms_residual / noise, noise * 1e3)
                           : Format("converged: RMS %.1f mm", report.rms_residual * 1e3);
    }
    if (!v.ok) a.problems.push_back("chain " + chain + ": " + v.text);
    a.chains.push_back(v);
  }
  if (noise <= 0.0 && !model.chains.empty()) {
    a.notes.push_back("no body part has 3 markers: the chains' residuals are not judged against the marker noise");
  }

  // segments: left against right, and against Winter's fractions of the stature
  const SegmentLengths s = MeasureSegments(model.kinematics);
  ZeroConfiguration zero;
  LabelledMarkers markers;
  ModelAsReference(model, zero, markers);
  a.stature = EstimateStature(zero, markers);
  struct Segment {
    const char* name;
    std::array<double, 2> length;
    double per_stature;
  };
  const Segment segments[] = {{"upper arm", s.upper_arm, kUpperArmPerStature},
                              {"forearm", s.forearm, kForearmPerStature},
                              {"thigh", s.thigh, kThighPerStature},
                              {"shank", s.shank, kShankPerStature}};
  for (const Segment& g : segments) {
    if (RelativeDifference(g.length[0], g.length[1]) > o.side_difference) {
      a.problems.push_back(Format("the left %s is %.3f m, the right %.3f m: %.0f %% apart (more than %.0f %%)", g.name,
                                  g.length[0], g.length[1], 100.0 * RelativeDifference(g.length[0], g.length[1]),
                                  100.0 * o.side_difference));
    }
    if (!a.stature) continue;
    const double expected = g.per_stature * *a.stature;
    const double lo = (1.0 - o.segment_tolerance) * expected, hi = (1.0 + o.segment_tolerance) * expected;
    for (int side = 0; side < 2; ++side) {
      if (g.length[side] < lo || g.length[side] > hi) {
        a.problems.push_back(Format("the %s %s is %.3f m, outside %.3f-%.3f m (%.3f x the stature of %.2f m, Winter 2009, "
                                    "+-%.0f %%)", side == 0 ? "left" : "right", g.name, g.length[side], lo, hi,
                                    g.per_stature, *a.stature, 100.0 * o.segment_tolerance));
      }
    }
  }
  if (!a.stature) a.notes.push_back("no foot markers: the stature, and the segment lengths against it, are not checked");

  // the hips against the pelvis markers (Harrington 2007), each side against the pelvis's midline
  const int l_hip = model.kinematics.JointIndex("l_hip_abd"), r_hip = model.kinematics.JointIndex("r_hip_abd");
  const std::optional<PelvisLandmarks> pelvis = FindPelvisLandmarks(zero, markers);
  if (pelvis && l_hip >= 0 && r_hip >= 0) {
    const double expected = HarringtonHipWidth(pelvis->width());
    if (RelativeDifference(s.hip_width, expected) > o.hip_tolerance || s.hip_width <= 0.0) {
      a.problems.push_back(Format("the hip width is %.3f m; the pelvis markers (%.3f m between the anterior pair) "
                                  "predict %.3f m (Harrington 2007), +-%.0f %% allowed",
                                  s.hip_width, pelvis->width(), expected, 100.0 * o.hip_tolerance));
    }
    // each hip centre (x from the flexion axis, y and z from the abduction axis) along the pelvis's
    // lateral axis from the mid-ASIS point
    const Eigen::Vector3d mid = 0.5 * (pelvis->left_asis + pelvis->right_asis);
    const Eigen::Vector3d lateral = (pelvis->left_asis - pelvis->right_asis).normalized();
    auto centre = [&](const char* flex, int abd) {
      Eigen::Vector3d c = model.kinematics.joint(abd).q_B;
      const int j = model.kinematics.JointIndex(flex);
      if (j >= 0) c.x() = model.kinematics.joint(j).q_B.x();
      return c;
    };
    const double left = (centre("l_hip_flex", l_hip) - mid).dot(lateral);
    const double right = -(centre("r_hip_flex", r_hip) - mid).dot(lateral);
    if (RelativeDifference(left, right) > o.side_difference) {
      a.problems.push_back(Format("the left hip centre is %.3f m and the right %.3f m from the pelvis's midline: "
                                  "%.0f %% apart (more than %.0f %%)", left, right,
                                  100.0 * RelativeDifference(left, right), 100.0 * o.side_difference));
    }
  } else {
    a.notes.push_back("the pelvis markers give no anterior pair: the hip width is not checked");
  }

  // the shoulder centres against the shoulder markers (B's origin is midway between them)
  // (the torso markers farthest apart laterally are the shoulder markers of Eq. 4-6)
  double lo = 0.0, hi = 0.0;
  for (size_t i = 0; i < markers.names.size(); ++i) {
    if (markers.parts[i] != BodyPart::kTorso) continue;
    lo = std::min(lo, zero.p_ref_B[i].y());
    hi = std::max(hi, zero.p_ref_B[i].y());
  }
  const double marker_width = hi - lo;
  if (marker_width > 0.0) {
    if (RelativeDifference(s.shoulder_width, marker_width) > o.shoulder_tolerance || s.shoulder_width <= 0.0) {
      a.problems.push_back(Format("the shoulder width is %.3f m between the joint centres and %.3f m between the "
                                  "shoulder markers: more than %.0f %% apart", s.shoulder_width, marker_width,
                                  100.0 * o.shoulder_tolerance));
    }
    const int l_sh = model.kinematics.JointIndex("l_shoulder_abd"), r_sh = model.kinematics.JointIndex("r_shoulder_abd");
    if (l_sh >= 0 && r_sh >= 0) {
      const double left = model.kinematics.joint(l_sh).q_B.y(), right = -model.kinematics.joint(r_sh).q_B.y();
      if (RelativeDifference(left, right) > o.side_difference) {
        a.problems.push_back(Format("the left shoulder centre is %.3f m and the right %.3f m from the body's midline "
                                    "(midway between the shoulder markers): %.0f %% apart (more than %.0f %%)", left,
                                    right, 100.0 * RelativeDifference(left, right), 100.0 * o.side_difference));
      }
    }
  }

  // the spine's axes against the body's mid-sagittal plane: the waist's and the neck's roll (x) and
  // yaw (z) axes run parallel to it and through the spine, which lies in it; each is measured from
  // B's x-z plane (midway between the shoulder markers: the thorax's midline) and the waist's also
  // from the pelvis's mid-plane (the lumbar spine stands on the sacrum; a trunk shifted sideways
  // moves the two planes apart), the nearer counting, at the axis's point nearest the joint's
  // centre (each of the group's axes fixes two of its coordinates)
  const MidPlane pelvis_plane = PelvisMidPlane(zero, markers);
  for (const char* group : {"waist", "neck"}) {
    std::vector<int> joints;
    for (const char* axis : {"_pitch", "_roll", "_yaw"}) {
      const int j = model.kinematics.JointIndex(std::string(group) + axis);
      if (j >= 0) joints.push_back(j);
    }
    Eigen::Vector3d centre = Eigen::Vector3d::Zero(), count = Eigen::Vector3d::Zero();
    for (int j : joints) {
      for (int c : model.kinematics.joint(j).free_axes()) {
        centre[c] += model.kinematics.joint(j).q_B[c];
        count[c] += 1.0;
      }
    }
    for (int c = 0; c < 3; ++c) centre[c] = count[c] > 0.0 ? centre[c] / count[c] : 0.0;
    const bool waist = std::string(group) == "waist";
    for (int j : joints) {
      const Joint& joint = model.kinematics.joint(j);
      if (joint.body_axis == 1) continue;  // the pitch axis crosses the plane
      Eigen::Vector3d p = joint.q_B;
      p[joint.body_axis] = centre[joint.body_axis];
      const double from_B = std::abs(p.y());
      const double from_pelvis = std::abs(pelvis_plane.normal.dot(p - pelvis_plane.point));
      const double distance = waist ? std::min(from_B, from_pelvis) : from_B;
      if (distance > o.spine_midline_tolerance) {
        const std::string pelvis = waist ? Format(" and %.0f mm from the pelvis's mid-plane", from_pelvis * 1e3) : "";
        a.problems.push_back(Format("the %s axis passes %.0f mm %s of the body's midline (B's x-z plane, midway between "
                                    "the shoulder markers)%s: the spine's axes lie within %.0f mm of it (half a lumbar "
                                    "vertebral body, Panjabi 1992, and a neutral coronal balance, SRS)",
                                    joint.name.c_str(), from_B * 1e3, p.y() >= 0.0 ? "left" : "right", pelvis.c_str(),
                                    o.spine_midline_tolerance * 1e3));
      }
    }
  }
  return a;
}

std::optional<MarkerResidualStats> DominantMarker(const std::vector<MarkerResidualStats>& markers, double share) {
  double total = 0.0;
  const MarkerResidualStats* worst = nullptr;
  const MarkerResidualStats* second = nullptr;
  for (const MarkerResidualStats& m : markers) {
    if (m.frames_solved == 0) continue;
    total += m.rms * m.rms * m.frames_solved;
    if (!worst || m.rms > worst->rms) {
      second = worst;
      worst = &m;
    } else if (!second || m.rms > second->rms) {
      second = &m;
    }
  }
  if (!worst || total <= 0.0) return std::nullopt;
  const double worst_share = worst->rms * worst->rms * worst->frames_solved / total;
  if (worst_share < share || (second && worst->rms < 3.0 * second->rms)) return std::nullopt;
  return *worst;
}

}  // namespace mimic
