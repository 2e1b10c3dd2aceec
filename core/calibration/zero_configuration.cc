#include "core/calibration/zero_configuration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "core/kinematics/forward_kinematics.h"

namespace mimic {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kTrunkTiltMax = 25.0;     // deg from vertical, shoulders over pelvis
constexpr double kLegTiltMax = 25.0;       // deg from vertical, pelvis over the shanks
constexpr double kLegToTrunkMin = 1.4;     // (pelvis - feet) height over (shoulders - pelvis) height
constexpr double kArmTolerance = 25.0;     // deg, arm direction against the pose's
constexpr double kShoulderLevelMax = 20.0; // deg, shoulder line from horizontal
constexpr double kMinSeenFraction = 0.5;   // a marker must be seen in half the window to be used
constexpr int kMaxAveragedFrames = 60;     // frames averaged in a window (evenly spread)
constexpr double kMaxWindowSeconds = 3.0;  // a still window is grown up to this

std::string Fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

// Mean position of each marker over frames [first, last] (sampled), NaN when never seen.
std::vector<Eigen::Vector3d> MeanPositions(const MarkerTrial& trial, const LabelledMarkers& m, int first, int last) {
  const int step = std::max(1, (last - first + 1) / kMaxAveragedFrames);
  std::vector<Eigen::Vector3d> sum(m.size(), Eigen::Vector3d::Zero());
  std::vector<int> n(m.size(), 0);
  for (int f = first; f <= last; f += step) {
    for (int i = 0; i < m.size(); ++i) {
      const Eigen::Vector3d p = m.Position(trial, f, i);
      if (p.allFinite()) {
        sum[i] += p;
        ++n[i];
      }
    }
  }
  std::vector<Eigen::Vector3d> out(m.size());
  for (int i = 0; i < m.size(); ++i) out[i] = n[i] ? Eigen::Vector3d(sum[i] / n[i]) : Eigen::Vector3d::Constant(kMissing);
  return out;
}

// Centroid of the seen markers of `part`, or NaN.
Eigen::Vector3d Centroid(const std::vector<Eigen::Vector3d>& p, const LabelledMarkers& m, BodyPart part) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < m.size(); ++i) {
    if (m.parts[i] == part && p[i].allFinite()) {
      c += p[i];
      ++n;
    }
  }
  return n ? Eigen::Vector3d(c / n) : Eigen::Vector3d::Constant(kMissing);
}

double AngleFromDown(const Eigen::Vector3d& v) {
  return std::acos(std::clamp(-v.normalized().z(), -1.0, 1.0)) * kRadToDeg;
}

// Per-frame mean marker speed (m/s) from frame f to f + 1 over markers seen in both.
std::vector<double> FrameSpeeds(const MarkerTrial& trial, const LabelledMarkers& m) {
  std::vector<double> speed(std::max(0, trial.num_frames() - 1), 0.0);
  for (int f = 0; f + 1 < trial.num_frames(); ++f) {
    double s = 0.0;
    int n = 0;
    for (int i = 0; i < m.size(); ++i) {
      const Eigen::Vector3d a = m.Position(trial, f, i), b = m.Position(trial, f + 1, i);
      if (a.allFinite() && b.allFinite()) {
        s += (b - a).norm();
        ++n;
      }
    }
    speed[f] = n ? s / n * trial.rate_hz : 1e9;
  }
  return speed;
}

}  // namespace

std::string ReferencePoseProblem(const MarkerTrial& trial, const LabelledMarkers& m, int first, int last,
                                 const std::string& pose) {
  const std::vector<Eigen::Vector3d> p = MeanPositions(trial, m, first, last);
  if (m.left_shoulder < 0 || m.right_shoulder < 0 || !p[m.left_shoulder].allFinite() ||
      !p[m.right_shoulder].allFinite()) {
    return "the shoulder markers are not seen";
  }
  const Eigen::Vector3d S = 0.5 * (p[m.left_shoulder] + p[m.right_shoulder]);
  const Eigen::Vector3d P = Centroid(p, m, BodyPart::kPelvis);
  // upright trunk
  if (P.allFinite()) {
    const double tilt = 180.0 - AngleFromDown(S - P);
    if (tilt > kTrunkTiltMax) return "the trunk leans " + Fmt(tilt) + " deg from vertical (not upright)";
  }
  // legs extended: the shanks under the pelvis and the legs long against the trunk
  Eigen::Vector3d feet = Eigen::Vector3d::Zero();
  int nfeet = 0;
  for (BodyPart lower : {BodyPart::kLeftLowerLeg, BodyPart::kRightLowerLeg}) {
    const Eigen::Vector3d L = Centroid(p, m, lower);
    if (P.allFinite() && L.allFinite()) {
      const double tilt = AngleFromDown(L - P);
      if (tilt > kLegTiltMax) {
        return std::string(BodyPartName(lower)) + " is " + Fmt(tilt) + " deg from under the pelvis (legs not extended)";
      }
    }
  }
  for (BodyPart foot : {BodyPart::kLeftFoot, BodyPart::kRightFoot}) {
    const Eigen::Vector3d F = Centroid(p, m, foot);
    if (F.allFinite()) {
      feet += F;
      ++nfeet;
    }
  }
  if (P.allFinite() && nfeet) {
    feet /= nfeet;
    const double legs = P.z() - feet.z(), trunk = S.z() - P.z();
    if (legs < kLegToTrunkMin * trunk) {
      return "the pelvis is only " + Fmt(legs) + " m above the feet for a trunk of " + Fmt(trunk) +
             " m (crouching, not standing upright)";
    }
  }
  // arms as the named pose has them
  double want = -1.0;
  if (pose == "zero") want = 0.0;
  if (pose == "tpose") want = 90.0;
  if (pose == "apose") want = 45.0;
  if (want >= 0.0) {
    const std::pair<int, std::array<BodyPart, 2>> arms[] = {
        {m.left_shoulder, {BodyPart::kLeftHand, BodyPart::kLeftLowerArm}},
        {m.right_shoulder, {BodyPart::kRightHand, BodyPart::kRightLowerArm}}};
    for (const auto& [shoulder, distal] : arms) {
      Eigen::Vector3d D = Centroid(p, m, distal[0]);
      if (!D.allFinite()) D = Centroid(p, m, distal[1]);
      if (!D.allFinite()) continue;
      const double a = AngleFromDown(D - p[shoulder]);
      if (std::abs(a - want) > kArmTolerance) {
        return "an arm is " + Fmt(a) + " deg from hanging down, the " + pose + " pose has " + Fmt(want) + " deg";
      }
    }
  }
  return "";
}

FrameWindow FindReferenceWindow(const MarkerTrial& trial, const LabelledMarkers& m, const std::string& pose,
                                double min_seconds) {
  const int w = std::max(2, static_cast<int>(std::ceil(min_seconds * trial.rate_hz)));
  if (trial.num_frames() < w) {
    throw CalibrationError(trial.source + ": " + std::to_string(trial.num_frames()) +
                           " frames, fewer than the " + std::to_string(w) + " of a " + Fmt(min_seconds) +
                           " s reference window");
  }
  const std::vector<double> speed = FrameSpeeds(trial, m);
  std::vector<double> prefix(speed.size() + 1, 0.0);
  for (size_t i = 0; i < speed.size(); ++i) prefix[i + 1] = prefix[i] + speed[i];
  auto mean = [&](int a, int b) { return (prefix[b] - prefix[a]) / std::max(1, b - a); };  // frames a..b

  // the stillest window of w frames that holds the pose
  FrameWindow best;
  best.first = -1;
  best.mean_speed = 1e18;
  std::string last_problem;
  const int step = std::max(1, w / 4);
  std::vector<std::pair<double, int>> candidates;
  for (int a = 0; a + w <= trial.num_frames(); a += step) candidates.emplace_back(mean(a, a + w - 1), a);
  std::sort(candidates.begin(), candidates.end());
  for (const auto& [s, a] : candidates) {
    const std::string problem = ReferencePoseProblem(trial, m, a, a + w - 1, pose);
    if (problem.empty()) {
      best.first = a;
      best.last = a + w - 1;
      best.mean_speed = s;
      break;
    }
    if (last_problem.empty()) last_problem = problem;
  }
  if (best.first < 0) {
    throw CalibrationError(trial.source + ": no window of " + Fmt(min_seconds) + " s in which the performer holds the '" +
                           pose + "' pose; the stillest window: " + last_problem);
  }
  // grow the window while it stays still, up to kMaxWindowSeconds
  const double still = std::max(2.0 * best.mean_speed, 0.02);
  const int max_len = static_cast<int>(kMaxWindowSeconds * trial.rate_hz);
  while (best.last - best.first + 1 < max_len) {
    const bool left = best.first > 0 && speed[best.first - 1] < still;
    const bool right = best.last + 1 < trial.num_frames() && speed[best.last] < still;
    if (!left && !right) break;
    if (left) --best.first;
    if (right && best.last - best.first + 1 < max_len) ++best.last;
  }
  best.mean_speed = mean(best.first, best.last);
  best.automatic = true;
  return best;
}

ZeroConfiguration MeasureZeroConfiguration(const MarkerTrial& trial, const LabelledMarkers& m,
                                           const FrameWindow& window) {
  const std::string where = trial.source + " frames " + std::to_string(trial.first_frame + window.first) + "-" +
                            std::to_string(trial.first_frame + window.last);
  if (window.first < 0 || window.last >= trial.num_frames() || window.first > window.last) {
    throw CalibrationError(where + ": outside the trial's " + std::to_string(trial.num_frames()) + " frames");
  }
  ZeroConfiguration zero;
  zero.window = window;

  // Generalised Procrustes over the used frames: each frame rigidly aligned (Arun) to a template,
  // the aligned positions averaged into the shape; the template is the middle frame, then the
  // shape of the first pass
  const int mid = (window.first + window.last) / 2;
  const int step = std::max(1, (window.last - window.first + 1) / kMaxAveragedFrames);
  std::vector<Eigen::Vector3d> shape(m.size());
  for (int i = 0; i < m.size(); ++i) shape[i] = m.Position(trial, mid, i);
  std::vector<Eigen::Vector3d> sum(m.size());
  std::vector<int> n(m.size());
  Eigen::Matrix3d R_sum = Eigen::Matrix3d::Zero();  // of the frames' poses relative to the shape
  Eigen::Vector3d p_sum = Eigen::Vector3d::Zero();
  int used = 0;
  for (int pass = 0; pass < 2; ++pass) {
    std::fill(sum.begin(), sum.end(), Eigen::Vector3d::Zero());
    std::fill(n.begin(), n.end(), 0);
    R_sum.setZero();
    p_sum.setZero();
    used = 0;
    for (int f = window.first; f <= window.last; f += step) {
      std::vector<int> common;
      for (int i = 0; i < m.size(); ++i) {
        if (m.Position(trial, f, i).allFinite() && shape[i].allFinite()) common.push_back(i);
      }
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();  // frame f -> template
      if (common.size() >= 3) {
        Eigen::Matrix3Xd src(3, common.size()), dst(3, common.size());
        for (size_t k = 0; k < common.size(); ++k) {
          src.col(k) = m.Position(trial, f, common[k]);
          dst.col(k) = shape[common[k]];
        }
        T = Eigen::umeyama(src, dst, false);
      }
      ++used;
      // the frame's pose relative to the template: T^-1
      R_sum += T.topLeftCorner<3, 3>().transpose();
      p_sum += -T.topLeftCorner<3, 3>().transpose() * T.topRightCorner<3, 1>();
      for (int i = 0; i < m.size(); ++i) {
        const Eigen::Vector3d p = m.Position(trial, f, i);
        if (!p.allFinite()) continue;
        sum[i] += T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
        ++n[i];
      }
    }
    if (pass == 0) {
      for (int i = 0; i < m.size(); ++i) shape[i] = n[i] ? Eigen::Vector3d(sum[i] / n[i]) : Eigen::Vector3d::Constant(kMissing);
    }
  }
  // the window's mean posture: the mean of the frames' poses relative to the shape (rotation: the
  // nearest rotation to the mean matrix), so the sway of no single frame is inherited
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R_sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d X_world_shape = Eigen::Isometry3d::Identity();
  X_world_shape.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  X_world_shape.translation() = p_sum / std::max(1, used);
  std::vector<Eigen::Vector3d> mean(m.size());
  zero.seen.assign(m.size(), false);
  for (int i = 0; i < m.size(); ++i) {
    zero.seen[i] = n[i] >= kMinSeenFraction * used && n[i] > 0;
    mean[i] = n[i] ? Eigen::Vector3d(X_world_shape * Eigen::Vector3d(sum[i] / n[i])) : Eigen::Vector3d::Constant(kMissing);
    if (!zero.seen[i]) {
      zero.warnings.push_back(where + ": marker " + m.names[i] + " seen in " + std::to_string(n[i]) + " of " +
                              std::to_string(used) + " frames; not used");
    }
  }

  // Eq. 4-6: y from the shoulders, z from the vertical made orthogonal, x = y x z
  if (m.left_shoulder < 0 || m.right_shoulder < 0) throw CalibrationError(where + ": no shoulder markers in the marker set");
  for (int s : {m.left_shoulder, m.right_shoulder}) {
    if (!zero.seen[s]) throw CalibrationError(where + ": shoulder marker " + m.names[s] + " is not seen");
  }
  const Eigen::Vector3d L = mean[m.left_shoulder], R = mean[m.right_shoulder];
  const Eigen::Vector3d y = (L - R).normalized();
  const double level = std::asin(std::clamp(std::abs(y.z()), 0.0, 1.0)) * kRadToDeg;
  if (level > kShoulderLevelMax) {
    throw CalibrationError(where + ": the shoulder markers are " + Fmt(level) +
                           " deg from level: the reference pose is not upright");
  }
  const Eigen::Vector3d x = y.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d z = x.cross(y);
  zero.X_world_B.linear() << x, y, z;
  zero.X_world_B.translation() = 0.5 * (L + R);
  const Eigen::Isometry3d X_B_world = zero.X_world_B.inverse();
  zero.p_ref_B.resize(m.size());
  for (int i = 0; i < m.size(); ++i) zero.p_ref_B[i] = zero.seen[i] ? Eigen::Vector3d(X_B_world * mean[i]) : mean[i];
  return zero;
}

std::vector<Eigen::Vector3d> ZeroPositions(const KinematicModel& model, const ZeroConfiguration& zero,
                                           const LabelledMarkers& m, const Eigen::VectorXd& theta_ref) {
  KinematicsWorkspace ws(model);
  UpdateKinematics(model, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), theta_ref, ws);
  std::vector<Eigen::Vector3d> p0(m.size());
  for (int i = 0; i < m.size(); ++i) p0[i] = ws.E[model.PartLink(m.parts[i])].inverse() * zero.p_ref_B[i];
  return p0;
}

std::vector<Eigen::Vector3d> SetPartFramesAndLocalCoordinates(KinematicModel& model, const ZeroConfiguration& zero,
                                                              const LabelledMarkers& m,
                                                              const Eigen::VectorXd& theta_ref) {
  const std::vector<Eigen::Vector3d> p0 = ZeroPositions(model, zero, m, theta_ref);
  std::vector<Eigen::Vector3d> y(m.size(), Eigen::Vector3d::Constant(kMissing));
  for (BodyPart part : AllBodyParts()) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int n = 0;
    for (int i = 0; i < m.size(); ++i) {
      if (m.parts[i] == part && zero.seen[i]) {
        c += p0[i];
        ++n;
      }
    }
    if (n == 0) continue;  // no marker on this part: its frame stays as the model has it
    Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
    G.translation() = c / n;
    model.SetPartFrame(part, G);
  }
  for (int i = 0; i < m.size(); ++i) {
    if (zero.seen[i]) y[i] = model.G(m.parts[i]).inverse() * p0[i];
  }
  return y;
}

}  // namespace mimic
