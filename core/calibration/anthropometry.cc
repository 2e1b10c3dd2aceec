#include "core/calibration/anthropometry.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace mimic {

std::optional<PelvisLandmarks> FindPelvisLandmarks(const ZeroConfiguration& zero, const LabelledMarkers& markers) {
  std::vector<int> pelvis;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < markers.size(); ++i) {
    if (markers.parts[i] == BodyPart::kPelvis && zero.seen[i]) {
      pelvis.push_back(i);
      centroid += zero.p_ref_B[i];
    }
  }
  if (pelvis.size() < 3) return std::nullopt;
  centroid /= static_cast<double>(pelvis.size());

  // anterior markers: the leftmost and rightmost are the ASIS; posterior ones average to mid-PSIS
  int left = -1, right = -1;
  Eigen::Vector3d posterior = Eigen::Vector3d::Zero();
  int n_posterior = 0;
  for (int i : pelvis) {
    const Eigen::Vector3d& p = zero.p_ref_B[i];
    if (p.x() > centroid.x()) {
      if (p.y() > centroid.y() && (left < 0 || p.y() > zero.p_ref_B[left].y())) left = i;
      if (p.y() < centroid.y() && (right < 0 || p.y() < zero.p_ref_B[right].y())) right = i;
    } else {
      posterior += p;
      ++n_posterior;
    }
  }
  if (left < 0 || right < 0 || n_posterior == 0) return std::nullopt;
  PelvisLandmarks out;
  out.left_asis = zero.p_ref_B[left];
  out.right_asis = zero.p_ref_B[right];
  out.mid_psis = posterior / n_posterior;
  return out;
}

std::array<Eigen::Vector3d, 2> HarringtonHipCentres(const PelvisLandmarks& pelvis) {
  // the pelvis frame: y lateral (to the left), x anterior, z up
  const Eigen::Vector3d mid_asis = 0.5 * (pelvis.left_asis + pelvis.right_asis);
  const Eigen::Vector3d y = (pelvis.left_asis - pelvis.right_asis).normalized();
  Eigen::Vector3d x = mid_asis - pelvis.mid_psis;
  x = (x - x.dot(y) * y).normalized();
  const Eigen::Vector3d z = x.cross(y);
  const double pw = pelvis.width(), pd = pelvis.depth();
  const double posterior = 0.24 * pd + 0.0099, inferior = 0.30 * pw + 0.0109, lateral = 0.33 * pw + 0.0073;
  std::array<Eigen::Vector3d, 2> centres;
  centres[0] = mid_asis - posterior * x - inferior * z + lateral * y;
  centres[1] = mid_asis - posterior * x - inferior * z - lateral * y;
  return centres;
}

MidPlane PelvisMidPlane(const ZeroConfiguration& zero, const LabelledMarkers& markers) {
  MidPlane plane;
  if (const std::optional<PelvisLandmarks> pelvis = FindPelvisLandmarks(zero, markers)) {
    // Harrington's centres lie symmetric about the plane through mid-ASIS normal to the ASIS line
    const std::array<Eigen::Vector3d, 2> hjc = HarringtonHipCentres(*pelvis);
    plane.normal = (hjc[0] - hjc[1]).normalized();
    plane.point = 0.5 * (hjc[0] + hjc[1]);
    return plane;
  }
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < markers.size(); ++i) {
    if (markers.parts[i] == BodyPart::kPelvis && zero.seen[i]) {
      sum += zero.p_ref_B[i].y();
      ++n;
    }
  }
  if (n >= 3) plane.point.y() = sum / n;
  return plane;
}

double HarringtonHipWidth(double pelvis_width) { return 2.0 * (0.33 * pelvis_width + 0.0073); }

std::array<double, 2> HipAbductionRange(const MarkerTrial& rom, int first, int last, const ZeroConfiguration& zero,
                                        const LabelledMarkers& markers, const std::array<Eigen::Vector3d, 2>& hip_B) {
  constexpr double kRadToDeg = 180.0 / M_PI;
  std::vector<int> pelvis;
  std::array<std::vector<int>, 2> thigh;
  for (int i = 0; i < markers.size(); ++i) {
    if (!zero.seen[i]) continue;
    if (markers.parts[i] == BodyPart::kPelvis) pelvis.push_back(i);
    if (markers.parts[i] == BodyPart::kLeftUpperLeg) thigh[0].push_back(i);
    if (markers.parts[i] == BodyPart::kRightUpperLeg) thigh[1].push_back(i);
  }
  // the frontal-plane angle of a thigh marker about the hip, in the pelvis frame (B's at the reference)
  auto frontal = [](const Eigen::Vector3d& v) { return std::atan2(v.y(), -v.z()); };
  std::array<double, 2> range{0.0, 0.0};
  if (pelvis.size() < 3) return range;
  std::array<std::vector<double>, 2> angles;
  std::vector<int> seen;
  for (int f = std::max(0, first); f <= std::min(last, rom.num_frames() - 1); ++f) {
    seen.clear();
    for (int i : pelvis) {
      if (markers.Position(rom, f, i).allFinite()) seen.push_back(i);
    }
    if (seen.size() < 3) continue;
    Eigen::Matrix3Xd src(3, seen.size()), dst(3, seen.size());
    for (size_t k = 0; k < seen.size(); ++k) {
      src.col(k) = zero.p_ref_B[seen[k]];
      dst.col(k) = markers.Position(rom, f, seen[k]);
    }
    Eigen::Isometry3d X_world_pelvis;
    X_world_pelvis.matrix() = Eigen::umeyama(src, dst, false);
    const Eigen::Isometry3d X_pelvis_world = X_world_pelvis.inverse();
    for (int side = 0; side < 2; ++side) {
      double sum = 0.0;
      int n = 0;
      for (int i : thigh[side]) {
        const Eigen::Vector3d y = markers.Position(rom, f, i);
        if (!y.allFinite()) continue;
        sum += frontal(X_pelvis_world * y - hip_B[side]) - frontal(zero.p_ref_B[i] - hip_B[side]);
        ++n;
      }
      if (n > 0) angles[side].push_back(sum / n * kRadToDeg);
    }
  }
  for (int side = 0; side < 2; ++side) {
    std::vector<double>& a = angles[side];
    if (a.empty()) continue;
    std::sort(a.begin(), a.end());
    const auto at = [&](double p) { return a[static_cast<size_t>(p * (a.size() - 1) + 0.5)]; };
    range[side] = at(0.95) - at(0.05);
  }
  return range;
}

std::optional<double> EstimateStature(const ZeroConfiguration& zero, const LabelledMarkers& markers,
                                      double marker_above_floor) {
  // B's origin is midway between the shoulder markers and its z is vertical
  double feet = 0.0;
  int n = 0;
  for (int i = 0; i < markers.size(); ++i) {
    if (zero.seen[i] && (markers.parts[i] == BodyPart::kLeftFoot || markers.parts[i] == BodyPart::kRightFoot)) {
      feet += zero.p_ref_B[i].z();
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  return (-feet / n + marker_above_floor) / kShoulderHeightPerStature;
}

}  // namespace mimic
