#include "core/synthetic/synthetic_performer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <stdexcept>

#include "core/kinematics/forward_kinematics.h"
#include "core/model/reference_pose.h"

namespace mimic {
namespace {

constexpr double kDbHeight = 1.85;    // m, DB's standing height
constexpr double kDbBHeight = 1.51;   // m, DB's body frame B above the floor at zero configuration
constexpr double kDeg = M_PI / 180.0;
constexpr double kAnkleHeight = 0.08;  // m, DB's ankle axes above the floor

// The side prefix ("l_", "r_") of a link or marker-bearing part, or "".
std::string SideOfLink(const std::string& link) {
  if (link.rfind("l_", 0) == 0) return "l_";
  if (link.rfind("r_", 0) == 0) return "r_";
  return "";
}

// The segment whose length the offset from a link's tree parent to the link spans.
std::string SegmentOfLink(const std::string& link) {
  auto ends = [&](const char* s) { return link.size() >= std::strlen(s) && link.compare(link.size() - std::strlen(s), std::string::npos, s) == 0; };
  if (ends("shoulder_link1")) return "shoulder_width";
  if (ends("lower_arm")) return "upper_arm";
  if (ends("wrist_link")) return "lower_arm";
  if (ends("hip_link")) return "hip_width";
  if (ends("lower_leg")) return "upper_leg";
  if (ends("foot")) return "lower_leg";
  if (ends("eye_link")) return "head";
  if (link == "neck_link1") return "neck";
  if (link == "pelvis") return "pelvis";
  return "trunk";  // waist links and zero offsets
}

// The segment that scales a part's own markers (skin positions on it).
std::string SegmentOfPart(BodyPart p) {
  switch (p) {
    case BodyPart::kTorso: return "trunk";
    case BodyPart::kPelvis: return "pelvis";
    case BodyPart::kHead: return "head";
    case BodyPart::kLeftUpperArm: case BodyPart::kRightUpperArm: return "upper_arm";
    case BodyPart::kLeftLowerArm: case BodyPart::kRightLowerArm: return "lower_arm";
    case BodyPart::kLeftHand: case BodyPart::kRightHand: return "hand";
    case BodyPart::kLeftUpperLeg: case BodyPart::kRightUpperLeg: return "upper_leg";
    case BodyPart::kLeftLowerLeg: case BodyPart::kRightLowerLeg: return "lower_leg";
    case BodyPart::kLeftFoot: case BodyPart::kRightFoot: return "foot";
  }
  return "trunk";
}

// Whether a part is a limb segment whose bone runs along its link's z axis (markers stand off it).
bool IsLimbPart(BodyPart p) {
  switch (p) {
    case BodyPart::kLeftUpperArm: case BodyPart::kRightUpperArm: case BodyPart::kLeftLowerArm:
    case BodyPart::kRightLowerArm: case BodyPart::kLeftUpperLeg: case BodyPart::kRightUpperLeg:
    case BodyPart::kLeftLowerLeg: case BodyPart::kRightLowerLeg: return true;
    default: return false;
  }
}

const std::set<std::string> kSegments = {"trunk", "pelvis", "neck", "head", "shoulder_width", "upper_arm",
                                         "lower_arm", "hand", "hip_width", "upper_leg", "lower_leg", "foot"};
const std::set<std::string> kSidedSegments = {"shoulder_width", "upper_arm", "lower_arm", "hand",
                                              "hip_width", "upper_leg", "lower_leg", "foot"};

// A marker: name, part, offset from the part's link origin in DB's B at zero configuration (m).
struct MarkerSpec {
  std::string name;
  BodyPart part;
  Eigen::Vector3d offset;
};

// The markers of a set: left-side and central ones; right-side ones mirror the left in y.
// "synthetic": 46 markers, at least 3 on every segment; "cmu": the CMU / HDM05 41-marker Vicon set
// (core/markersets/cmu.yaml), 2 on the upper arms, thighs and shanks.
std::vector<MarkerSpec> MarkerSpecs(const std::string& set = "synthetic") {
  using BP = BodyPart;
  if (set != "synthetic" && set != "cmu") {
    throw std::invalid_argument("synthetic performer: unknown marker set '" + set + "' (synthetic or cmu)");
  }
  const bool cmu = set == "cmu";
  std::vector<MarkerSpec> left = cmu ? std::vector<MarkerSpec>{
      {"LUPA", BP::kLeftUpperArm, {0.0, 0.048, -0.14}},   {"LELB", BP::kLeftUpperArm, {-0.01, 0.04, -0.29}},
      {"LFRM", BP::kLeftLowerArm, {0.035, 0.02, -0.11}},  {"LWRA", BP::kLeftLowerArm, {0.03, 0.022, -0.25}},
      {"LWRB", BP::kLeftLowerArm, {-0.025, 0.022, -0.25}}, {"LFIN", BP::kLeftHand, {0.01, 0.02, -0.16}},
      {"LTHI", BP::kLeftUpperLeg, {0.0, 0.07, -0.22}},    {"LKNE", BP::kLeftUpperLeg, {0.0, 0.055, -0.43}},
      {"LSHN", BP::kLeftLowerLeg, {0.01, 0.052, -0.20}},  {"LANK", BP::kLeftLowerLeg, {0.0, 0.045, -0.42}},
      {"LHEE", BP::kLeftFoot, {-0.07, 0.0, -0.05}},       {"LTOE", BP::kLeftFoot, {0.19, 0.0, -0.05}},
      {"LMT5", BP::kLeftFoot, {0.13, 0.04, -0.06}},
  } : std::vector<MarkerSpec>{
      {"LUPA", BP::kLeftUpperArm, {0.0, 0.048, -0.14}},   {"LUPP", BP::kLeftUpperArm, {-0.045, 0.02, -0.21}},
      {"LELB", BP::kLeftUpperArm, {-0.01, 0.04, -0.29}},  {"LFRM", BP::kLeftLowerArm, {0.035, 0.02, -0.11}},
      {"LWRA", BP::kLeftLowerArm, {0.03, 0.022, -0.25}},  {"LWRB", BP::kLeftLowerArm, {-0.025, 0.022, -0.25}},
      {"LFIN", BP::kLeftHand, {0.01, 0.02, -0.16}},       {"LHND", BP::kLeftHand, {-0.03, 0.02, -0.07}},
      {"LTHM", BP::kLeftHand, {0.05, -0.005, -0.06}},     {"LTHI", BP::kLeftUpperLeg, {0.0, 0.07, -0.22}},
      {"LTHF", BP::kLeftUpperLeg, {0.07, 0.0, -0.28}},    {"LKNE", BP::kLeftUpperLeg, {0.0, 0.055, -0.43}},
      {"LSHN", BP::kLeftLowerLeg, {0.01, 0.052, -0.20}},  {"LTIB", BP::kLeftLowerLeg, {0.05, 0.0, -0.12}},
      {"LANK", BP::kLeftLowerLeg, {0.0, 0.045, -0.42}},   {"LHEE", BP::kLeftFoot, {-0.07, 0.0, -0.05}},
      {"LTOE", BP::kLeftFoot, {0.19, 0.0, -0.05}},        {"LMT5", BP::kLeftFoot, {0.13, 0.04, -0.06}},
  };
  std::vector<MarkerSpec> out = cmu ? std::vector<MarkerSpec>{
      {"LFHD", BP::kHead, {0.10, 0.05, 0.16}},    {"RFHD", BP::kHead, {0.10, -0.05, 0.16}},
      {"LBHD", BP::kHead, {-0.08, 0.05, 0.15}},   {"RBHD", BP::kHead, {-0.08, -0.05, 0.15}},
      {"C7", BP::kTorso, {-0.09, 0.0, 0.07}},     {"T10", BP::kTorso, {-0.12, 0.0, -0.25}},
      {"CLAV", BP::kTorso, {0.08, 0.0, 0.02}},    {"STRN", BP::kTorso, {0.12, 0.0, -0.17}},
      {"RBAC", BP::kTorso, {-0.11, -0.10, -0.10}}, {"LSHO", BP::kTorso, {-0.01, 0.19, 0.05}},
      {"RSHO", BP::kTorso, {-0.01, -0.19, 0.05}}, {"LFWT", BP::kPelvis, {0.10, 0.12, 0.10}},
      {"RFWT", BP::kPelvis, {0.10, -0.12, 0.10}}, {"LBWT", BP::kPelvis, {-0.10, 0.07, 0.12}},
      {"RBWT", BP::kPelvis, {-0.10, -0.07, 0.12}},
  } : std::vector<MarkerSpec>{
      {"LFHD", BP::kHead, {0.10, 0.05, 0.16}},   {"RFHD", BP::kHead, {0.10, -0.05, 0.16}},
      {"BHD", BP::kHead, {-0.085, 0.0, 0.17}},   {"C7", BP::kTorso, {-0.09, 0.0, 0.07}},
      {"STRN", BP::kTorso, {0.12, 0.0, -0.17}},  {"LSHO", BP::kTorso, {-0.01, 0.19, 0.05}},
      {"RSHO", BP::kTorso, {-0.01, -0.19, 0.05}}, {"LASI", BP::kPelvis, {0.10, 0.12, 0.10}},
      {"RASI", BP::kPelvis, {0.10, -0.12, 0.10}}, {"SACR", BP::kPelvis, {-0.11, 0.0, 0.11}},
  };
  auto mirror = [](BP p) {
    switch (p) {
      case BP::kLeftUpperArm: return BP::kRightUpperArm;
      case BP::kLeftLowerArm: return BP::kRightLowerArm;
      case BP::kLeftHand: return BP::kRightHand;
      case BP::kLeftUpperLeg: return BP::kRightUpperLeg;
      case BP::kLeftLowerLeg: return BP::kRightLowerLeg;
      case BP::kLeftFoot: return BP::kRightFoot;
      default: return p;
    }
  };
  for (const MarkerSpec& m : left) out.push_back(m);
  for (size_t i = 0; i < left.size(); ++i) {
    std::string name = left[i].name;
    name[0] = 'R';  // LUPA -> RUPA
    out.push_back({name, mirror(left[i].part),
                   Eigen::Vector3d(left[i].offset.x(), -left[i].offset.y(), left[i].offset.z())});
  }
  return out;
}

// Smooth 0 -> 1 -> 0 window over [t0, t1] with ramps of length `ramp`.
double Window(double t, double t0, double t1, double ramp) {
  if (t <= t0 || t >= t1) return 0.0;
  const double a = std::min(1.0, (t - t0) / ramp), b = std::min(1.0, (t1 - t) / ramp);
  const double w = std::min(a, b);
  return w * w * (3.0 - 2.0 * w);
}

// The range a joint is moved through in the synthetic motions: within human limits with a margin.
// `full`: the shoulders go to their upper human limits (180 deg flexion and abduction), as a lab's
// range-of-motion trial takes them; else abduction stays below 75 deg and flexion below 120 deg,
// away from the singularity of the flex-abd-rot chain at 90 deg abduction.
void MotionRange(const Joint& j, bool full, double& lo, double& hi) {
  const double margin = 0.12 * (j.human_upper - j.human_lower);
  lo = j.human_lower + margin;
  hi = j.human_upper - margin;
  const bool flex = j.name.find("shoulder_flex") != std::string::npos;
  const bool abd = j.name.find("shoulder_abd") != std::string::npos;
  if (full && (flex || abd)) hi = j.human_upper;
  if (!full && abd) hi = std::min(hi, 75.0 * kDeg);
  if (!full && flex) hi = std::min(hi, 120.0 * kDeg);
  if (j.name.find("waist_pitch") != std::string::npos) hi = std::min(hi, 50.0 * kDeg);
  // the motion passes through zero: keep 0 inside the range
  lo = std::min(lo, 0.0);
  hi = std::max(hi, 0.0);
}

}  // namespace

const std::vector<std::string>& SyntheticMarkerNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const MarkerSpec& m : MarkerSpecs()) n.emplace_back(m.name);
    return n;
  }();
  return names;
}

PerformerShape RandomPerformerShape(const KinematicModel& db, uint64_t seed, const PerformerVariation& v) {
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ULL + 17);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  PerformerShape shape;
  shape.height = uniform(v.min_height, v.max_height);
  shape.segment.clear();
  for (const std::string& seg : kSegments) {
    if (kSidedSegments.count(seg)) {
      for (const char* side : {"l_", "r_"}) shape.segment[side + seg] = 1.0 + uniform(-v.segment_scale, v.segment_scale);
    } else {
      shape.segment[seg] = 1.0 + uniform(-v.segment_scale, v.segment_scale);
    }
  }
  // every mocap axis off its link origin, uniformly in a disc of its two free coordinates
  for (const Joint& j : db.joints()) {
    if (!j.mocap) continue;
    const double radius = v.axis_offset * std::sqrt(uniform(0.0, 1.0)), angle = uniform(0.0, 2.0 * M_PI);
    const std::array<int, 2> free = j.free_axes();
    Eigen::Vector3d off = Eigen::Vector3d::Zero();
    off[free[0]] = radius * std::cos(angle);
    off[free[1]] = radius * std::sin(angle);
    shape.axis_offset[j.name] = off;
  }
  // markers: limb markers at a random depth off the bone, around the side the set places them;
  // the others jittered; the shoulder pair mirrored, so that B stays DB's B (Eq. 4-6)
  const double scale = shape.height / kDbHeight;
  Eigen::Vector3d shoulder_jitter = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) shoulder_jitter[c] = uniform(-v.trunk_marker_jitter, v.trunk_marker_jitter);
  shape.marker_set = v.marker_set;
  for (const MarkerSpec& m : MarkerSpecs(v.marker_set)) {
    const std::string side = SideOfLink(db.link(db.PartLink(m.part)).name);
    const std::string seg = SegmentOfPart(m.part);
    const auto it = shape.segment.find(kSidedSegments.count(seg) ? side + seg : seg);
    const Eigen::Vector3d scaled = scale * (it == shape.segment.end() ? 1.0 : it->second) * m.offset;
    Eigen::Vector3d p = scaled;
    if (m.name == "LSHO" || m.name == "RSHO") {
      p += Eigen::Vector3d(shoulder_jitter.x(), m.name == "LSHO" ? shoulder_jitter.y() : -shoulder_jitter.y(),
                           shoulder_jitter.z());
    } else if (IsLimbPart(m.part)) {
      const double around = std::atan2(scaled.y(), scaled.x()) + uniform(-0.4, 0.4);
      const double depth = uniform(v.min_marker_depth, v.max_marker_depth);
      p = Eigen::Vector3d(depth * std::cos(around), depth * std::sin(around),
                          scaled.z() + uniform(-v.marker_slide, v.marker_slide));
    } else {
      for (int c = 0; c < 3; ++c) p[c] += uniform(-v.trunk_marker_jitter, v.trunk_marker_jitter);
    }
    shape.marker_position[m.name] = p;
  }
  shape.pelvis_offset = Eigen::Vector3d(0.0, v.pelvis_shift, 0.0);
  if (v.symmetric) {
    // the right side mirrors the left in y
    for (const std::string& seg : kSidedSegments) shape.segment["r_" + seg] = shape.segment["l_" + seg];
    for (const Joint& j : db.joints()) {
      if (j.name.rfind("r_", 0) != 0 || !shape.axis_offset.count(j.name)) continue;
      const Eigen::Vector3d l = shape.axis_offset["l_" + j.name.substr(2)];
      shape.axis_offset[j.name] = Eigen::Vector3d(l.x(), -l.y(), l.z());
    }
    for (const MarkerSpec& m : MarkerSpecs(v.marker_set)) {
      if (m.name[0] != 'R' || m.name == "RSHO") continue;  // the shoulder pair is mirrored already
      const auto l = shape.marker_position.find("L" + m.name.substr(1));
      if (l == shape.marker_position.end()) continue;  // no left twin (CMU's RBAC)
      shape.marker_position[m.name] = Eigen::Vector3d(l->second.x(), -l->second.y(), l->second.z());
    }
  }
  return shape;
}

PerformerModel MakeSyntheticPerformer(const KinematicModel& db, const PerformerShape& shape) {
  if (!(shape.height > 0.5 && shape.height < 3.0)) {
    throw std::invalid_argument("synthetic performer: height " + std::to_string(shape.height) + " m is not plausible");
  }
  for (const auto& [name, f] : shape.segment) {
    const std::string side = SideOfLink(name), base = name.substr(side.size());
    if (!kSegments.count(base) || (!side.empty() && !kSidedSegments.count(base))) {
      throw std::invalid_argument("synthetic performer: unknown segment '" + name + "'");
    }
    if (!(f > 0.3 && f < 3.0)) throw std::invalid_argument("synthetic performer: segment '" + name + "' factor out of range");
  }
  for (const auto& [name, offset] : shape.axis_offset) {
    if (db.JointIndex(name) < 0) throw std::invalid_argument("synthetic performer: axis_offset of unknown joint '" + name + "'");
    if (!offset.allFinite()) throw std::invalid_argument("synthetic performer: axis_offset of '" + name + "' is not finite");
  }
  if (!shape.pelvis_offset.allFinite()) throw std::invalid_argument("synthetic performer: pelvis_offset is not finite");
  if (!shape.pelvis_rotation.allFinite()) throw std::invalid_argument("synthetic performer: pelvis_rotation is not finite");
  const Eigen::Matrix3d R_pelvis = RotationFromVector(shape.pelvis_rotation);
  const double s = shape.height / kDbHeight;
  // the factor of a segment on a side ("l_", "r_" or ""): the sided entry, else the unsided one
  auto factor = [&](const std::string& seg, const std::string& side) {
    auto it = side.empty() ? shape.segment.end() : shape.segment.find(side + seg);
    if (it == shape.segment.end()) it = shape.segment.find(seg);
    return s * (it == shape.segment.end() ? 1.0 : it->second);
  };

  // scaled link origins in DB's B, walking the torso-rooted tree
  std::vector<Eigen::Vector3d> origin(db.num_links());
  for (int l = 0; l < db.num_links(); ++l) {
    const Link& link = db.link(l);
    if (link.parent < 0) {
      origin[l] = link.X_B_link0.translation();
      continue;
    }
    Eigen::Vector3d offset = link.X_B_link0.translation() - db.link(link.parent).X_B_link0.translation();
    if (db.link(link.parent).name == "pelvis") offset = R_pelvis * offset;  // the hips turn with the pelvis
    origin[l] = origin[link.parent] + factor(SegmentOfLink(link.name), SideOfLink(link.name)) * offset;
    if (link.name == "pelvis") origin[l] += shape.pelvis_offset;  // and so every link beyond it
  }

  // markers at zero configuration in DB's B
  const std::vector<MarkerSpec> specs = MarkerSpecs(shape.marker_set);
  for (const auto& [name, p] : shape.marker_position) {
    if (std::none_of(specs.begin(), specs.end(), [&](const MarkerSpec& m) { return m.name == name; })) {
      throw std::invalid_argument("synthetic performer: marker_position of unknown marker '" + name + "'");
    }
    if (!p.allFinite()) throw std::invalid_argument("synthetic performer: marker_position of '" + name + "' is not finite");
  }
  std::vector<Eigen::Vector3d> p0(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    const int l = db.PartLink(specs[i].part);
    const auto placed = shape.marker_position.find(specs[i].name);
    p0[i] = placed != shape.marker_position.end()
                ? placed->second
                : Eigen::Vector3d(factor(SegmentOfPart(specs[i].part), SideOfLink(db.link(l).name)) * specs[i].offset);
    if (specs[i].part == BodyPart::kPelvis) p0[i] = R_pelvis * p0[i];
    p0[i] += origin[l];
  }

  // B as calibration defines it: midway between the shoulder markers, axes of DB's B (the shoulder
  // markers are symmetric and the performer stands upright)
  const auto idx = [&](const char* n) {
    for (size_t i = 0; i < specs.size(); ++i) {
      if (specs[i].name == n) return i;
    }
    return size_t{0};
  };
  const Eigen::Vector3d o = 0.5 * (p0[idx("LSHO")] + p0[idx("RSHO")]);

  PerformerModel model;
  model.name = "synthetic";
  model.kinematics = db;
  KinematicModel& k = model.kinematics;
  for (int l = 0; l < k.num_links(); ++l) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = db.link(l).X_B_link0.linear();
    X.translation() = origin[l] - o;
    k.SetLinkFrame(l, X);
  }
  // each axis passes through the origin of the link it leads to in the URDF
  for (int l = 1; l < k.num_links(); ++l) {
    const Link& link = k.link(l);
    if (link.joint < 0) continue;
    const int on_axis = link.joint_sign > 0 ? l : link.parent;
    const auto off = shape.axis_offset.find(k.joint(link.joint).name);
    k.SetAxisPoint(link.joint, origin[on_axis] - o + (off == shape.axis_offset.end() ? Eigen::Vector3d::Zero() : off->second));
  }
  // G_x at the marker centroids, axes parallel to B (Eq. 7); local marker coordinates
  for (BodyPart p : AllBodyParts()) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int n = 0;
    for (size_t i = 0; i < specs.size(); ++i) {
      if (specs[i].part == p) {
        c += p0[i] - o;
        ++n;
      }
    }
    Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
    G.translation() = c / n;
    k.SetPartFrame(p, G);
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    model.markers.push_back({specs[i].name, specs[i].part, k.G(specs[i].part).inverse() * (p0[i] - o)});
  }
  // where B stands above the floor at zero configuration
  model.X_world_B_zero.translation() = Eigen::Vector3d(0.0, 0.0, kDbBHeight * s) + o;
  model.source.markerset = shape.marker_set;
  model.source.reference_pose = "zero";
  return model;
}

SyntheticTrial MakeSyntheticTrial(const PerformerModel& model, const SyntheticTrialOptions& opt) {
  const KinematicModel& k = model.kinematics;
  const int nj = k.num_joints();
  const int frames = static_cast<int>(std::lround(opt.seconds * opt.rate_hz));
  std::vector<int> held;
  for (const std::string& name : opt.held_joints) {
    const int j = k.JointIndex(name);
    if (j < 0) throw std::invalid_argument("synthetic trial: held joint '" + name + "' is not a joint of the model");
    held.push_back(j);
  }
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);

  // per-joint motion centre and amplitude, and a few random phases
  std::vector<double> centre(nj), amp(nj);
  std::vector<std::array<double, 3>> ph(nj);
  for (int j = 0; j < nj; ++j) {
    double lo, hi;
    MotionRange(k.joint(j), opt.motion == SyntheticMotion::kRom && opt.full_range, lo, hi);
    centre[j] = 0.5 * (lo + hi);
    amp[j] = 0.5 * (hi - lo);
    ph[j] = {phase(rng), phase(rng), phase(rng)};
  }
  const double root_phase = phase(rng);
  // the share of the range the range-of-motion trial swings through; full range: the shoulders
  // reach their limits
  std::vector<double> swing(nj, 0.9);
  for (int j = 0; j < nj; ++j) {
    const std::string& name = k.joint(j).name;
    if (opt.full_range && (name.find("shoulder_flex") != std::string::npos || name.find("shoulder_abd") != std::string::npos)) {
      swing[j] = 1.0;
    }
  }

  // regions of the range-of-motion trial: joints moved alone, in this order
  const std::vector<std::vector<std::string>> regions = {
      {"neck_pitch", "neck_roll", "neck_yaw"},
      {"waist_pitch", "waist_roll", "waist_yaw"},
      {"l_shoulder_flex", "l_shoulder_abd", "l_shoulder_rot", "l_elbow"},
      {"r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot", "r_elbow"},
      {"l_hip_flex", "l_hip_abd", "l_knee", "l_ankle"},
      {"r_hip_flex", "r_hip_abd", "r_knee", "r_ankle"}};

  SyntheticTrial trial;
  trial.markers.source = "synthetic";
  for (const ModelMarker& m : model.markers) trial.markers.labels.push_back(m.name);
  trial.markers.rate_hz = opt.rate_hz;
  trial.markers.first_frame = 1;
  trial.markers.units_in_file = "mm";
  trial.markers.manufacturer = "mimic synthetic performer";
  trial.markers.frames.reserve(frames);
  const std::vector<BodyPoint> points = model.BodyPoints();
  KinematicsWorkspace ws(k);
  const Eigen::Vector3d floor_B = model.X_world_B_zero.translation();  // B above the floor at zero

  for (int f = 0; f < frames; ++f) {
    const double t = f / opt.rate_hz;
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(nj);
    Eigen::Vector3d r = Eigen::Vector3d::Zero(), d = floor_B;
    double yaw = 0.0;
    Eigen::Matrix3d tilt = Eigen::Matrix3d::Identity();  // about the ankles (kZero)
    switch (opt.motion) {
      case SyntheticMotion::kZero: {
        if (opt.reference_pose.size() == nj) theta = opt.reference_pose;
        // a person standing still sways as an inverted pendulum about the ankles, a few tenths of
        // a degree, and turns a fraction of a degree; whole periods over the trial, so the mean
        // posture is upright
        const double T = opt.seconds;
        auto periodic = [&](double hz, double phase0) {
          const double cycles = std::max(1.0, std::round(hz * T));
          return std::sin(2 * M_PI * cycles / T * t + phase0);
        };
        const double pitch = 0.3 * kDeg * periodic(0.3, root_phase), roll = 0.2 * kDeg * periodic(0.5, 0.0);
        yaw = 25.0 * kDeg + 0.3 * kDeg * periodic(0.2, 1.0);
        tilt = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY());
        d += Eigen::Vector3d(0.002 * periodic(0.3, 2.0), 0.0015 * periodic(0.25, 0.5), 0.0);
        break;
      }
      case SyntheticMotion::kRom: {
        // each region for an equal share of 70 % of the trial, then everything together
        const double alone = 0.7 * opt.seconds / regions.size();
        for (size_t g = 0; g < regions.size(); ++g) {
          const double t0 = g * alone, w = Window(t, t0, t0 + alone, 0.4);
          if (w == 0.0) continue;
          for (size_t i = 0; i < regions[g].size(); ++i) {
            const int j = k.JointIndex(regions[g][i]);
            // each joint of the region swings on its own frequency so that the axes separate
            const double fq = 0.45 + 0.17 * i;
            theta[j] += w * (centre[j] + swing[j] * amp[j] * std::sin(2 * M_PI * fq * (t - t0) + ph[j][0]));
          }
        }
        const double w_all = Window(t, 0.7 * opt.seconds, opt.seconds, 0.5);
        for (int j = 0; j < nj; ++j) {
          if (!k.joint(j).mocap) continue;
          theta[j] += w_all * (centre[j] + (swing[j] - 0.1) * amp[j] * std::sin(2 * M_PI * (0.3 + 0.037 * j) * t + ph[j][1]));
        }
        d += Eigen::Vector3d(0.15 * std::sin(2 * M_PI * 0.05 * t + root_phase), 0.1 * std::sin(2 * M_PI * 0.07 * t), 0.0);
        yaw = 0.4 * std::sin(2 * M_PI * 0.03 * t + root_phase);
        break;
      }
      case SyntheticMotion::kDance: {
        // beats at 1.6 Hz; each joint moves on a blend of harmonics of a quarter of the beat
        const double beat = 1.6, start = Window(t, 0.0, opt.seconds + 10.0, 2.0);
        for (int j = 0; j < nj; ++j) {
          if (!k.joint(j).mocap) continue;
          const double f1 = beat / 4.0 * (1 + j % 3), f2 = beat / 8.0 * (1 + (j * 7) % 5);
          const double x = 0.55 * std::sin(2 * M_PI * f1 * t + ph[j][0]) + 0.35 * std::sin(2 * M_PI * f2 * t + ph[j][1]) +
                           0.10 * std::sin(2 * M_PI * beat * t + ph[j][2]);
          theta[j] = start * (centre[j] + amp[j] * x);
        }
        // travel on a slow loop, turn around, bob with the beat
        d += Eigen::Vector3d(0.8 * std::sin(2 * M_PI * 0.02 * t + root_phase), 0.6 * std::sin(2 * M_PI * 0.03 * t),
                             -0.03 * start * (1.0 - std::cos(2 * M_PI * beat * t)));
        yaw = 1.2 * std::sin(2 * M_PI * 0.015 * t + root_phase) + 0.3 * std::sin(2 * M_PI * 0.1 * t);
        break;
      }
    }
    // keep within human limits whatever the blend above gave; held joints stay put
    for (int j = 0; j < nj; ++j) theta[j] = std::clamp(theta[j], k.joint(j).human_lower, k.joint(j).human_upper);
    for (int j : held) theta[j] = opt.reference_pose.size() == nj ? opt.reference_pose[j] : 0.0;
    const Eigen::Matrix3d R_world_B = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilt;
    if (!tilt.isIdentity()) {
      // the pendulum's pivot: between the ankles, at B's zero position on the floor's vertical
      const Eigen::Vector3d pivot(floor_B.x(), floor_B.y(), kAnkleHeight * floor_B.z() / kDbBHeight);
      d = pivot + Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * tilt *
                      Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * (d - pivot);
    }
    r = VectorFromRotation(R_world_B);
    UpdateKinematics(k, r, d, theta, ws);
    Eigen::Matrix3Xd frame(3, points.size());
    for (size_t m = 0; m < points.size(); ++m) frame.col(m) = PointInWorld(ws, points[m]);
    trial.markers.frames.push_back(std::move(frame));
    trial.r.push_back(r);
    trial.d.push_back(d);
    trial.theta.push_back(theta);
  }
  return trial;
}

void AddMeasurementErrors(MarkerTrial& trial, double noise_sigma, const OcclusionConfig& occlusion, uint64_t seed) {
  if (!(noise_sigma >= 0.0) || !std::isfinite(noise_sigma)) {
    throw std::invalid_argument("measurement errors: noise_sigma must be a finite non-negative number");
  }
  OcclusionConfig oc = occlusion;
  oc.seed = seed ^ 0x9e3779b97f4a7c15ULL;
  BurstOcclusion occluded(trial.num_markers(), oc);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  for (int f = 0; f < trial.num_frames(); ++f) {
    for (int m = 0; m < trial.num_markers(); ++m) {
      auto col = trial.frames[f].col(m);
      if (occluded.Occluded(m, f)) {
        col.setConstant(kMissing);
      } else if (noise_sigma > 0.0 && col.allFinite()) {
        for (int i = 0; i < 3; ++i) col[i] += noise(rng);
      }
    }
  }
}

SyntheticSession MakeSyntheticSession(const KinematicModel& db, const SyntheticSessionOptions& o) {
  SyntheticSession s;
  s.truth = MakeSyntheticPerformer(db, o.shape ? *o.shape : o.seed == 0 ? PerformerShape{} : RandomPerformerShape(db, o.seed, o.variation));
  SyntheticTrialOptions zo;
  zo.motion = SyntheticMotion::kZero;
  zo.seconds = o.zero_seconds;
  zo.rate_hz = o.rate_hz;
  zo.reference_pose = ReferencePose(db, o.reference_pose);
  zo.seed = 2 * o.seed + 1;
  s.zero = MakeSyntheticTrial(s.truth, zo);
  SyntheticTrialOptions ro;
  ro.motion = SyntheticMotion::kRom;
  ro.seconds = o.rom_seconds;
  ro.rate_hz = o.rate_hz;
  ro.full_range = o.full_range;
  ro.seed = 3 * o.seed + 3;
  s.rom = MakeSyntheticTrial(s.truth, ro);
  OcclusionConfig oc;
  oc.fraction = o.occlusion;
  oc.mean_burst = 12.0;
  AddMeasurementErrors(s.zero.markers, o.noise_sigma, oc, 7 * o.seed + 11);
  AddMeasurementErrors(s.rom.markers, o.noise_sigma, oc, 7 * o.seed + 12);
  if (o.free_seconds > 0) {
    SyntheticTrialOptions fo;
    fo.motion = SyntheticMotion::kDance;
    fo.seconds = o.free_seconds;
    fo.rate_hz = o.rate_hz;
    fo.seed = 5 * o.seed + 4;
    s.free = MakeSyntheticTrial(s.truth, fo);
    OcclusionConfig free_oc = oc;
    free_oc.fraction = o.free_occlusion;
    AddMeasurementErrors(s.free.markers, o.noise_sigma, free_oc, 7 * o.seed + 13);
  }
  return s;
}

void WriteTruthCsv(const SyntheticTrial& trial, const KinematicModel& model, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot create " + tmp);
    out << "frame,time,rx,ry,rz,dx,dy,dz";
    for (const Joint& j : model.joints()) out << ',' << j.name;
    out << '\n';
    char buf[64];
    for (int f = 0; f < trial.markers.num_frames(); ++f) {
      out << trial.markers.first_frame + f;
      std::snprintf(buf, sizeof(buf), ",%.6f", f / trial.markers.rate_hz);
      out << buf;
      for (int i = 0; i < 3; ++i) { std::snprintf(buf, sizeof(buf), ",%.9g", trial.r[f][i]); out << buf; }
      for (int i = 0; i < 3; ++i) { std::snprintf(buf, sizeof(buf), ",%.9g", trial.d[f][i]); out << buf; }
      for (int j = 0; j < model.num_joints(); ++j) { std::snprintf(buf, sizeof(buf), ",%.9g", trial.theta[f][j]); out << buf; }
      out << '\n';
    }
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename " + tmp);
}

}  // namespace mimic
