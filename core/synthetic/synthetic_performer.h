#pragma once
/// A synthetic performer with known truth: DB's structure scaled to a person, markers at plausible
/// skin positions, and trials (zero-configuration stand, range of motion, an expressive dance)
/// computed by forward kinematics (Eq. 3). Used by the tests and as mimic's bundled default clip.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/capture/marker_trial.h"
#include "core/model/performer_model.h"
#include "core/timing/burst_occlusion.h"

namespace mimic {

/// The performer's size: overall height and per-segment factors relative to DB scaled to that
/// height. Segment names: trunk, pelvis, neck, head, shoulder_width, upper_arm, lower_arm, hand,
/// hip_width, upper_leg, lower_leg, foot. A sided segment (shoulder_width, the arm and leg segments,
/// hip_width) may also be named with a side prefix ("l_upper_arm", "r_foot"), which overrides the
/// unsided factor on that side: an asymmetric performer.
struct PerformerShape {
  double height = 1.74;  ///< standing height (m); DB is 1.85 m
  std::map<std::string, double> segment = {{"upper_arm", 1.03}, {"lower_arm", 0.97}, {"upper_leg", 1.02},
                                           {"lower_leg", 0.98}, {"shoulder_width", 0.95}, {"trunk", 1.02}};
  /// (m, B at zero configuration) per joint name: moves the joint's axis off the link origin, so
  /// that the axes of a shoulder, hip or neck no longer meet in one point (the component along the
  /// axis is irrelevant and dropped).
  std::map<std::string, Eigen::Vector3d> axis_offset;
  /// "synthetic" (46 markers, core/markersets/synthetic.yaml) or "cmu" (the CMU 41-marker set,
  /// core/markersets/cmu.yaml: 2 markers on the upper arms, thighs and shanks)
  std::string marker_set = "synthetic";
  /// (m, B at zero configuration) per marker name: the marker's position from the origin of its
  /// part's link, replacing the set's place scaled with the segment.
  std::map<std::string, Eigen::Vector3d> marker_position;
  /// (m, B at zero configuration) the pelvis, its markers and the legs moved this far against the
  /// trunk: a performer whose pelvis is not centred under the shoulder markers (a trunk shifted
  /// sideways, the weight on one leg), so that B's x-z plane is not the pelvis's mid-plane.
  Eigen::Vector3d pelvis_offset = Eigen::Vector3d::Zero();
  /// (rad, a rotation vector in B at zero configuration) the pelvis's markers and hip joint
  /// centres turned this much about the pelvis link's origin, each leg moved with its hip and still
  /// hanging along B's -z: a pelvis tilted sideways (about x, one hip higher) or turned (about z)
  /// against the trunk, so that its mid-plane is neither B's x-z plane nor parallel to it. The
  /// joint axes keep DB's directions.
  Eigen::Vector3d pelvis_rotation = Eigen::Vector3d::Zero();
};

/// Limits of a random performer (RandomPerformerShape).
struct PerformerVariation {
  double min_height = 1.55, max_height = 1.95;  ///< (m) standing height
  double segment_scale = 0.10;   ///< every segment factor, each side on its own, in 1 +- this
  bool symmetric = false;        ///< the right side mirrors the left (segments, axis offsets, markers)
  double axis_offset = 0.015;    ///< (m) every mocap axis moved up to this in its two free coordinates
  /// (m) limb markers (arms, legs) stand this far off the bone (the link's long axis), in a random
  /// direction around the side they face in the set, and up to `marker_slide` along the bone
  double min_marker_depth = 0.03, max_marker_depth = 0.06;
  double marker_slide = 0.02;    ///< (m)
  double trunk_marker_jitter = 0.01;  ///< (m) torso, pelvis, head and foot markers move up to this
  std::string marker_set = "synthetic";  ///< PerformerShape::marker_set
  double pelvis_shift = 0.0;     ///< (m) PerformerShape::pelvis_offset along B's y (to the left), not random
};

/// A random, asymmetric performer for seed `seed` within `variation`: DB's structure (`db` gives
/// the joints and markers' parts), independent left and right segment scales, axis offsets and
/// marker placements. Deterministic for a seed.
PerformerShape RandomPerformerShape(const KinematicModel& db, uint64_t seed, const PerformerVariation& variation = {});

/// The marker names of the synthetic set (core/markersets/synthetic.yaml), in C3D label order.
const std::vector<std::string>& SyntheticMarkerNames();

/// The true performer model: DB's joints at the scaled axis locations, G_x at the marker centroids
/// (Eq. 7) and B midway between the shoulder markers (Eq. 4-6), all as calibration defines them.
/// Throws std::invalid_argument for a non-positive height or factor, an unknown segment, joint or
/// marker name, or an offset that is not finite.
PerformerModel MakeSyntheticPerformer(const KinematicModel& db, const PerformerShape& shape = {});

/// A trial with its truth: the root pose and all 30 joint angles per frame.
struct SyntheticTrial {
  MarkerTrial markers;  ///< noise-free marker positions (m), labelled with the model's marker names
  std::vector<Eigen::Vector3d> r;       ///< root rotation vector per frame (B in the world)
  std::vector<Eigen::Vector3d> d;       ///< root position per frame (m)
  std::vector<Eigen::VectorXd> theta;   ///< joint angles per frame (rad), DB order
};

/// Kinds of synthetic trial.
enum class SyntheticMotion {
  /// standing in the reference pose with the sway of a person standing still: the whole body tilts
  /// about the ankles (inverted pendulum, about 0.3 deg) and turns a little; the sway is periodic
  /// over the trial, so its mean over the whole trial is the upright pose
  kZero,
  /// range of motion: each region (head, torso, arms, legs) in turn through the full human range
  /// (shoulders to 180 deg flexion and abduction, through the singularity at 90 deg abduction),
  /// then all together
  kRom,
  kDance,  ///< an expressive dance-like sequence within human limits
};

/// Options of a synthetic trial.
struct SyntheticTrialOptions {
  SyntheticMotion motion = SyntheticMotion::kDance;
  double seconds = 64.0;            ///< duration
  double rate_hz = 120.0;           ///< frame rate
  Eigen::VectorXd reference_pose;   ///< kZero: the joint angles held (empty: all zero)
  uint64_t seed = 1;                ///< for the phases of the motion
  /// kRom: false caps shoulder abduction at 75 deg and flexion at 120 deg (away from the singularity)
  bool full_range = true;
  /// joints (by name) held at their reference-pose angle (0 unless kZero's reference_pose), as a
  /// trial that never moves them; unknown names throw std::invalid_argument
  std::vector<std::string> held_joints;
};

/// Computes a trial of `model` by forward kinematics.
SyntheticTrial MakeSyntheticTrial(const PerformerModel& model, const SyntheticTrialOptions& options);

/// Measurement errors of an optical system, added to every marker sample of `trial` in place:
/// Gaussian noise of `noise_sigma` (m) per coordinate and burst occlusions (`occlusion`; its own
/// seed is replaced by `seed`). Deterministic for a seed. Throws std::invalid_argument for a
/// negative sigma or an occlusion configuration BurstOcclusion refuses.
void AddMeasurementErrors(MarkerTrial& trial, double noise_sigma, const OcclusionConfig& occlusion, uint64_t seed);

/// A calibration session of a synthetic performer: its truth, a zero-configuration stand, a
/// range-of-motion trial and a free motion (the dance), with measurement errors.
struct SyntheticSession {
  PerformerModel truth;
  SyntheticTrial zero, rom, free;
};

/// Options of a synthetic session.
struct SyntheticSessionOptions {
  uint64_t seed = 1;                 ///< 0: the default performer (PerformerShape{}); else RandomPerformerShape(seed)
  /// the performer itself, instead of the one `seed` and `variation` give (seed still seeds the trials)
  std::optional<PerformerShape> shape;
  PerformerVariation variation;      ///< for a random performer
  std::string reference_pose = "zero";  ///< of the zero trial (ReferencePose names)
  double zero_seconds = 3.0;
  double rom_seconds = 20.0;
  double free_seconds = 10.0;        ///< 0: no free motion
  double rate_hz = 120.0;
  bool full_range = true;            ///< of the range-of-motion trial
  double noise_sigma = 0.0002;       ///< (m) per coordinate
  double occlusion = 0.05;           ///< fraction of samples occluded (bursts of 12 frames on average)
  /// fraction occluded in the free motion; 0 by default, so that the free motion measures the
  /// model rather than the IK's recovery from occlusions
  double free_occlusion = 0.0;
};

/// Builds a session for `db`. Deterministic for the options. Throws std::invalid_argument as
/// MakeSyntheticPerformer, ReferencePose and AddMeasurementErrors do.
SyntheticSession MakeSyntheticSession(const KinematicModel& db, const SyntheticSessionOptions& options);

/// Writes the truth of a trial as CSV: frame, time, r (rad), d (m), then every joint (rad) in
/// model order, with a header. Atomic (temporary file + rename).
void WriteTruthCsv(const SyntheticTrial& trial, const KinematicModel& model, const std::string& path);

}  // namespace mimic
