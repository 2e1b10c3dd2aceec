#pragma once
/// Building a performer model (paper Sections 3-5): zero configuration from a reference trial,
/// joint-axis locations from a range-of-motion trial, or re-use of an earlier model's axes.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/calibration/axis_estimation.h"
#include "core/calibration/zero_configuration.h"
#include "core/markerset/marker_set.h"
#include "core/model/performer_model.h"

namespace mimic {

/// Options of a calibration, validated by Calibrate.
struct CalibrationOptions {
  /// "zero", "tpose", "apose", a YAML file of joint angles, or "auto": the named pose the performer
  /// holds in the stillest window (reported through `log`)
  std::string reference_pose = "zero";
  int zero_first = -1, zero_last = -1;  ///< reference frames (0-based, inclusive); -1: found automatically
  int rom_first = -1, rom_last = -1;    ///< ROM frames (0-based, inclusive); -1: the whole trial
  double min_reference_seconds = 0.5;   ///< the automatic reference window is at least this long
  AxisEstimationOptions axes;           ///< Section 4 options
  /// (deg) a hip abducted through less than this in the ROM trial keeps its abduction axis at the
  /// hip centre predicted from the pelvis markers (anthropometry.h) instead of estimating it
  double min_hip_abduction_range_deg = 30.0;
  std::string markerset;                ///< recorded in the model
  std::function<void(const std::string&)> log;  ///< progress and warnings, a line at a time
};

/// Initial axis locations for a performer: DB's, scaled to the performer's size as the reference
/// trial shows it (shoulder markers above the feet) and moved into the performer's B.
void ScaleDbAxesToPerformer(KinematicModel& model, const ZeroConfiguration& zero, const LabelledMarkers& markers);

/// What a calibration decided on its own, for its report.
struct CalibrationNotes {
  /// Markers left out because their label cannot be right in most ROM frames (marker_check.h), each
  /// with the finding.
  std::vector<std::string> left_out;
  /// Markers kept, but left out of the ROM frames in which they are grossly displaced.
  std::vector<std::string> masked;
  std::vector<std::string> held_joints;  ///< joints whose location was predicted, not estimated
  std::array<double, 2> hip_abduction_range_deg{};  ///< left, right (0 when not measured)
  double noise = 0.0;  ///< (m) the ROM trial's marker noise (plausibility.h, RigidBodyNoise)
};

/// Builds a performer model from a reference (zero) trial and a range-of-motion trial (they may be
/// the same trial), each with its columns for the same markers (names and parts must agree). `db`
/// gives the structure and limits. Markers grossly displaced from their neighbours in the ROM
/// trial (marker_check.h) are left out of the frames where they are, and out of the model when that
/// is most of their frames. `notes`, when given, receives what was decided. Throws CalibrationError
/// naming the trial, frames, chain, joint or marker and the problem (a shoulder marker whose label
/// cannot be right is one).
PerformerModel Calibrate(const KinematicModel& db, const MarkerTrial& zero_trial, const LabelledMarkers& zero_markers,
                         const MarkerTrial& rom_trial, const LabelledMarkers& rom_markers,
                         const CalibrationOptions& options, CalibrationNotes* notes = nullptr);

/// Section 5: a new reference trial only; the axis locations of `previous` are kept, the part
/// frames and marker coordinates are measured anew.
PerformerModel ReuseModel(const PerformerModel& previous, const MarkerTrial& zero_trial,
                          const LabelledMarkers& markers, const CalibrationOptions& options);

/// The labelled markers of `model` for a trial whose columns carry the model's marker names
/// (exactly or after a subject prefix "name:"); shoulders named `left` and `right`.
LabelledMarkers LabelsFromModel(const PerformerModel& model, const MarkerTrial& trial,
                                const std::string& left_shoulder, const std::string& right_shoulder);

/// Lengths of the performer's segments (m) between joint centres. A joint centre combines the
/// locations of the joint's axes (each axis fixes two coordinates); the elbow and knee axes fix no
/// lateral coordinate, so lengths are measured in the sagittal (x-z) plane and laterally from the
/// shoulder and hip centres. Index 0 left, 1 right.
struct SegmentLengths {
  std::array<double, 2> upper_arm{}, forearm{}, thigh{}, shank{};
  double shoulder_width = 0.0;  ///< between the shoulder centres
  double hip_width = 0.0;       ///< between the hip centres
};
SegmentLengths MeasureSegments(const KinematicModel& model);

/// Places the wrist axes (not estimated from motion: wrists are not mocap-driven) at the wrist
/// centre the markers show: the midpoint of the two lower-arm markers farthest from the elbow axis
/// (the wrist markers of most sets). Leaves an arm with fewer than 2 lower-arm markers as it is.
void PlaceWristAxes(PerformerModel& model);

/// The labelled markers of a marker set matched to a trial (markers the trial lacks get column -1),
/// with the set's weights; markers that are off are left out.
LabelledMarkers LabelsFromMarkerSet(const MarkerSet& set, const MarkerMapping& mapping);

}  // namespace mimic
