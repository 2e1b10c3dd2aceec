#include "core/synthetic/synthetic_performer.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <stdexcept>

#include "core/kinematics/forward_kinematics.h"

namespace mimic {
namespace {

constexpr double kDbHeight = 1.85;    // m, DB's standing height
constexpr double kDbBHeight = 1.51;   // m, DB's body frame B above the floor at zero configuration
constexpr double kDeg = M_PI / 180.0;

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

const std::set<std::string> kSegments = {"trunk", "pelvis", "neck", "head", "shoulder_width", "upper_arm",
                                         "lower_arm", "hand", "hip_width", "upper_leg", "lower_leg", "foot"};

// A marker: name, part, offset from the part's link origin in DB's B at zero configuration (m).
struct MarkerSpec {
  std::string name;
  BodyPart part;
  Eigen::Vector3d offset;
};

// Left-side and central markers; right-side ones mirror the left in y.
std::vector<MarkerSpec> MarkerSpecs() {
  using BP = BodyPart;
  std::vector<MarkerSpec> left = {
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
  std::vector<MarkerSpec> out = {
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

// The range a joint is moved through in the synthetic motions: within human limits with a margin,
// and for the shoulder abduction below 75 deg, away from the gimbal lock of the flex-abd-rot chain.
void MotionRange(const Joint& j, double& lo, double& hi) {
  const double margin = 0.12 * (j.human_upper - j.human_lower);
  lo = j.human_lower + margin;
  hi = j.human_upper - margin;
  if (j.name.find("shoulder_abd") != std::string::npos) hi = std::min(hi, 75.0 * kDeg);
  if (j.name.find("shoulder_flex") != std::string::npos) hi = std::min(hi, 120.0 * kDeg);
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

PerformerModel MakeSyntheticPerformer(const KinematicModel& db, const PerformerShape& shape) {
  if (!(shape.height > 0.5 && shape.height < 3.0)) {
    throw std::invalid_argument("synthetic performer: height " + std::to_string(shape.height) + " m is not plausible");
  }
  for (const auto& [name, f] : shape.segment) {
    if (!kSegments.count(name)) throw std::invalid_argument("synthetic performer: unknown segment '" + name + "'");
    if (!(f > 0.3 && f < 3.0)) throw std::invalid_argument("synthetic performer: segment '" + name + "' factor out of range");
  }
  const double s = shape.height / kDbHeight;
  auto factor = [&](const std::string& seg) {
    const auto it = shape.segment.find(seg);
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
    const Eigen::Vector3d offset = link.X_B_link0.translation() - db.link(link.parent).X_B_link0.translation();
    origin[l] = origin[link.parent] + factor(SegmentOfLink(link.name)) * offset;
  }

  // markers at zero configuration in DB's B
  const std::vector<MarkerSpec> specs = MarkerSpecs();
  std::vector<Eigen::Vector3d> p0(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    const int l = db.PartLink(specs[i].part);
    p0[i] = origin[l] + factor(SegmentOfPart(specs[i].part)) * specs[i].offset;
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
    k.SetAxisPoint(link.joint, origin[on_axis] - o);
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
  model.source.markerset = "synthetic";
  model.source.reference_pose = "zero";
  return model;
}

SyntheticTrial MakeSyntheticTrial(const PerformerModel& model, const SyntheticTrialOptions& opt) {
  const KinematicModel& k = model.kinematics;
  const int nj = k.num_joints();
  const int frames = static_cast<int>(std::lround(opt.seconds * opt.rate_hz));
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);

  // per-joint motion centre and amplitude, and a few random phases
  std::vector<double> centre(nj), amp(nj);
  std::vector<std::array<double, 3>> ph(nj);
  for (int j = 0; j < nj; ++j) {
    double lo, hi;
    MotionRange(k.joint(j), lo, hi);
    centre[j] = 0.5 * (lo + hi);
    amp[j] = 0.5 * (hi - lo);
    ph[j] = {phase(rng), phase(rng), phase(rng)};
  }
  const double root_phase = phase(rng);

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
  trial.markers.labels = SyntheticMarkerNames();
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
    switch (opt.motion) {
      case SyntheticMotion::kZero: {
        if (opt.reference_pose.size() == nj) theta = opt.reference_pose;
        // a person standing still sways a few millimetres and turns a fraction of a degree
        d += Eigen::Vector3d(0.003 * std::sin(2 * M_PI * 0.31 * t + root_phase),
                             0.002 * std::sin(2 * M_PI * 0.23 * t), 0.001 * std::sin(2 * M_PI * 0.4 * t));
        yaw = 25.0 * kDeg + 0.3 * kDeg * std::sin(2 * M_PI * 0.2 * t);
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
            theta[j] += w * (centre[j] + 0.9 * amp[j] * std::sin(2 * M_PI * fq * (t - t0) + ph[j][0]));
          }
        }
        const double w_all = Window(t, 0.7 * opt.seconds, opt.seconds, 0.5);
        for (int j = 0; j < nj; ++j) {
          if (!k.joint(j).mocap) continue;
          theta[j] += w_all * (centre[j] + 0.8 * amp[j] * std::sin(2 * M_PI * (0.3 + 0.037 * j) * t + ph[j][1]));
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
    // keep within human limits whatever the blend above gave
    for (int j = 0; j < nj; ++j) theta[j] = std::clamp(theta[j], k.joint(j).human_lower, k.joint(j).human_upper);
    r = Eigen::Vector3d(0.0, 0.0, yaw);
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
