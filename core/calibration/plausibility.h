#pragma once
/// Whether a calibrated performer model is a human body: each chain's fit against the marker noise,
/// left against right, segment lengths against anthropometric tables, the hip and shoulder widths
/// against what the markers show, the waist's and neck's axes against the body's midline (sources
/// and ranges in anthropometry.h and PlausibilityOptions), and the markers that dominate the
/// residual.

#include <optional>
#include <string>
#include <vector>

#include "core/calibration/zero_configuration.h"
#include "core/convert/convert.h"
#include "core/model/performer_model.h"

namespace mimic {

/// The limits of plausibility, each validated by AssessModel.
struct PlausibilityOptions {
  /// A chain whose RMS marker residual exceeds both this multiple of the marker noise
  /// (RigidBodyNoise) and far_above_chains times the median RMS of the model's chains has not
  /// fitted (a wrong basin, a mislabelled marker, markers the chain cannot follow). The second
  /// term stands for the soft tissue, which moves a part's marker cluster against the bone without
  /// deforming it, so the rigid-body residual does not see it: on real recordings every chain sits
  /// 10-30 times above that residual (HDM05, OpenSim's examples), on clean synthetic data at it. > 1.
  double far_above_noise = 12.0;
  double far_above_chains = 2.5;  ///< see far_above_noise; > 1
  /// (m) the noise is taken as at least this (when there is one): optical systems resolve markers to a few tenths of a
  /// millimetre, and a noise-free (synthetic) trial must not make every chain "far above" it. >= 0.
  double noise_floor = 0.0002;
  /// Left and right segments (and the two hips' distances from the pelvis's midline, the two
  /// shoulders' from B's x-z plane) may differ by this fraction of their mean. > 0.
  double side_difference = 0.10;
  /// Segment lengths may differ from Winter's fraction of the stature by this fraction. > 0.
  double segment_tolerance = 0.25;
  /// The hip width may differ from Harrington's prediction by this fraction. > 0.
  double hip_tolerance = 0.25;
  /// The width between the shoulder centres may differ from that between the shoulder markers by
  /// this fraction (the glenohumeral centres lie beneath the acromia). > 0.
  double shoulder_tolerance = 0.20;
  /// (m) how far the waist's and the neck's roll and yaw axes may pass from the body's midline
  /// (the nearer of B's x-z plane, midway between the shoulder markers, and for the waist the
  /// pelvis's mid-plane). The spine lies in the mid-sagittal plane and these axes run through its
  /// vertebrae: half the width of a lumbar vertebral body, 25 mm (upper endplates 40-50 mm wide
  /// from L1 to L5: Panjabi et al., "Human lumbar vertebrae: quantitative three-dimensional
  /// anatomy", Spine 17 (1992) 299-306), plus 20 mm by which a normal standing spine may lean off
  /// the midline (neutral coronal balance: the C7 plumb line within 2 cm of the central sacral
  /// vertical line, the Scoliosis Research Society's criterion). The cervical vertebral bodies are
  /// narrower (15-20 mm wide from C3 to C7: Panjabi et al., "Cervical human vertebrae", Spine 16
  /// (1991) 861-869), so the neck is held to the lumbar figure with room to spare. > 0.
  double spine_midline_tolerance = 0.045;
};

/// One chain's verdict.
struct ChainVerdict {
  std::string chain;
  bool ok = true;
  double rms = 0.0;   ///< (m) the chain fit's RMS marker residual
  std::string text;   ///< "converged: RMS 4.3 mm, 2.1 x the noise" or why not
};

/// What AssessModel found.
struct ModelAssessment {
  double noise = 0.0;               ///< (m) the marker noise the chains are judged against
  std::optional<double> stature;    ///< (m) estimated from the model's markers (anthropometry.h)
  std::vector<ChainVerdict> chains; ///< by chain name
  std::vector<std::string> problems;  ///< each makes the model implausible
  std::vector<std::string> notes;     ///< checks that could not be made, and why
  bool plausible() const { return problems.empty(); }
};

/// The marker noise of a trial (m): for every body part with at least 3 markers seen in the
/// reference, the RMS residual of Arun's rigid fit of their reference positions to each of frames
/// [first, last] (marker noise plus the soft tissue that deforms the part's marker cluster); the
/// median over the parts. 0 when no part qualifies.
double RigidBodyNoise(const MarkerTrial& trial, int first, int last, const LabelledMarkers& markers,
                      const ZeroConfiguration& zero);

/// Judges `model` (its chains' reports, axes and markers) against `noise` (m, RigidBodyNoise).
/// Throws std::invalid_argument naming the field for invalid options.
ModelAssessment AssessModel(const PerformerModel& model, double noise, const PlausibilityOptions& options = {});

/// The marker that dominates a residual table: the one whose share of the summed squared residual
/// is at least `share` (0-1) and that is at least 3 times the RMS of the next worst; nothing when no
/// marker does.
std::optional<MarkerResidualStats> DominantMarker(const std::vector<MarkerResidualStats>& markers,
                                                   double share = 0.3);

}  // namespace mimic
