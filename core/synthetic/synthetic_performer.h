#pragma once
/// A synthetic performer with known truth: DB's structure scaled to a person, markers at plausible
/// skin positions, and trials (zero-configuration stand, range of motion, an expressive dance)
/// computed by forward kinematics (Eq. 3). Used by the tests and as mimic's bundled default clip.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/capture/marker_trial.h"
#include "core/model/performer_model.h"
#include "core/timing/burst_occlusion.h"

namespace mimic {

/// The performer's size: overall height and per-segment factors relative to DB scaled to that
/// height. Segment names: trunk, pelvis, neck, head, shoulder_width, upper_arm, lower_arm, hand,
/// hip_width, upper_leg, lower_leg, foot.
struct PerformerShape {
  double height = 1.74;  ///< standing height (m); DB is 1.85 m
  std::map<std::string, double> segment = {{"upper_arm", 1.03}, {"lower_arm", 0.97}, {"upper_leg", 1.02},
                                           {"lower_leg", 0.98}, {"shoulder_width", 0.95}, {"trunk", 1.02}};
};

/// The marker names of the synthetic set (core/markersets/synthetic.yaml), in C3D label order.
const std::vector<std::string>& SyntheticMarkerNames();

/// The true performer model: DB's joints at the scaled axis locations, G_x at the marker centroids
/// (Eq. 7) and B midway between the shoulder markers (Eq. 4-6), all as calibration defines them.
/// Throws std::invalid_argument for a non-positive height or factor, or an unknown segment name.
PerformerModel MakeSyntheticPerformer(const KinematicModel& db, const PerformerShape& shape = {});

/// A trial with its truth: the root pose and all 30 joint angles per frame.
struct SyntheticTrial {
  MarkerTrial markers;  ///< noise-free marker positions (m), labels SyntheticMarkerNames()
  std::vector<Eigen::Vector3d> r;       ///< root rotation vector per frame (B in the world)
  std::vector<Eigen::Vector3d> d;       ///< root position per frame (m)
  std::vector<Eigen::VectorXd> theta;   ///< joint angles per frame (rad), DB order
};

/// Kinds of synthetic trial.
enum class SyntheticMotion {
  kZero,   ///< standing still in the reference pose with a little sway of the whole body
  kRom,    ///< range of motion: each region (head, torso, arms, legs) in turn, then all together
  kDance,  ///< an expressive dance-like sequence within human limits
};

/// Options of a synthetic trial.
struct SyntheticTrialOptions {
  SyntheticMotion motion = SyntheticMotion::kDance;
  double seconds = 64.0;            ///< duration
  double rate_hz = 120.0;           ///< frame rate
  Eigen::VectorXd reference_pose;   ///< kZero: the joint angles held (empty: all zero)
  uint64_t seed = 1;                ///< for the phases of the motion
};

/// Computes a trial of `model` by forward kinematics.
SyntheticTrial MakeSyntheticTrial(const PerformerModel& model, const SyntheticTrialOptions& options);

/// Measurement errors of an optical system, added to every marker sample of `trial` in place:
/// Gaussian noise of `noise_sigma` (m) per coordinate and burst occlusions (`occlusion`; its own
/// seed is replaced by `seed`). Deterministic for a seed. Throws std::invalid_argument for a
/// negative sigma or an occlusion configuration BurstOcclusion refuses.
void AddMeasurementErrors(MarkerTrial& trial, double noise_sigma, const OcclusionConfig& occlusion, uint64_t seed);

/// Writes the truth of a trial as CSV: frame, time, r (rad), d (m), then every joint (rad) in
/// model order, with a header. Atomic (temporary file + rename).
void WriteTruthCsv(const SyntheticTrial& trial, const KinematicModel& model, const std::string& path);

}  // namespace mimic
