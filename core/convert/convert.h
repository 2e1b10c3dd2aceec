#pragma once
/// Offline conversion: a marker trial in, a joint trajectory out, through the same per-frame motion
/// estimator the ik node runs (paper Section 6), with no DDS.

#include <functional>
#include <string>
#include <vector>

#include "core/capture/marker_trial.h"
#include "core/ik/motion_estimator.h"
#include "core/markerset/marker_set.h"
#include "core/model/performer_model.h"

namespace mimic {

/// For each model marker, the trial column that carries it (-1: the trial lacks it). With a marker
/// set, labels are matched through it (aliases, subject prefixes, ignore patterns); without one, by
/// the model's marker names (exactly, or after a subject prefix "name:"). Throws std::runtime_error
/// naming the trial when no model marker is found.
std::vector<int> ModelColumns(const PerformerModel& model, const MarkerTrial& trial, const MarkerSet* set = nullptr);

/// The estimate of every frame of a trial.
struct ConvertedTrial {
  std::vector<IkResult> frames;  ///< one per trial frame, in order
  IkStats stats;
};

/// Runs the estimator over every frame of `trial`. `progress(done, total)` is called now and then.
ConvertedTrial ConvertTrial(const PerformerModel& model, const MarkerTrial& trial, const std::vector<int>& columns,
                            const IkOptions& options, const std::function<void(int, int)>& progress = {});

/// Summary figures of a conversion (the paper's Fig. 4 and 5 as numbers).
struct ConvertSummary {
  int frames = 0, ok = 0, reinitialised = 0, held = 0, failed = 0;
  double residual_median = 0.0, residual_p95 = 0.0;  ///< of the per-frame median marker residual (m)
  /// Of the per-frame RMS marker residual over the solved frames (m); NaN when no frame was solved.
  double rms_median = 0.0, rms_p95 = 0.0, rms_max = 0.0;
  /// RMS over every marker residual of the solved frames (m); NaN when no frame was solved.
  double rms_pooled = 0.0;
  int solved() const { return ok + reinitialised; }  ///< frames with an estimate (ok or re-initialised)
  double iterations_median = 0.0, iterations_mean = 0.0;
  double solve_median = 0.0, solve_p99 = 0.0;         ///< per-frame solve time (s)
  int joints_outside_limits = 0;  ///< frame-joints outside the bounds in force (expected 0)
  /// Steps between consecutive solved frames (flip_detector.h, IkOptions::flips): frames in which
  /// some joint angle jumped, frames in which some joint flipped (jumped while its markers stayed),
  /// and of those the frames that were re-initialised (a flip there is reported with its cause).
  int jumps = 0, flips = 0, flips_reinitialised = 0;
  std::vector<int> jumps_per_joint, flips_per_joint;  ///< (num_joints) frames per joint
  std::vector<int> flip_frames;                       ///< trial frame indices (0-based) of the flips
  /// Per flip (parallel to flip_frames): the largest step of a flipped joint (rad), and how far the
  /// root (body frame B, the torso) turned in the world between the two frames (rad). A flip with a
  /// turn of the root is the torso's estimate turning while its joints turn back against it.
  std::vector<double> flip_largest_steps, flip_root_turns;
};
ConvertSummary Summarise(const ConvertedTrial& converted, const KinematicModel& model, IkBounds bounds);

/// One model marker's residuals |h_i - y_i| (Eq. 9, unweighted) at each frame's estimate.
struct MarkerResidualStats {
  std::string name;
  int frames_seen = 0;    ///< trial frames in which the marker is seen (finite)
  int frames_solved = 0;  ///< of those, frames the estimator solved (ok or re-initialised)
  double visible = 0.0;   ///< frames_seen over the trial's frames (0-1)
  double rms = 0.0;       ///< (m) over frames_solved; NaN when 0
  double max = 0.0;       ///< (m) over frames_solved; NaN when 0
};

/// Per-marker residuals of a conversion, in model marker order (size: model.markers). Markers with a
/// coordinate beyond `absurd_coordinate` (m) count as not seen, as in the estimator.
std::vector<MarkerResidualStats> MarkerResiduals(const PerformerModel& model, const MarkerTrial& trial,
                                                 const std::vector<int>& columns, const ConvertedTrial& converted,
                                                 double absurd_coordinate = IkOptions{}.absurd_coordinate);

/// RMS (m) over the residuals of the markers named in `names` (all markers when empty), each
/// marker's solved frames pooled; NaN when none.
double PooledRms(const std::vector<MarkerResidualStats>& markers, const std::vector<std::string>& names = {});

/// Writes the joint trajectory as CSV, atomically: header `frame,time,rx,ry,rz,dx,dy,dz,<joints>`;
/// frame in the file's numbering, time (s), root rotation vector (rad) and position (m) of B,
/// then every joint of the model in its order (rad). Throws std::runtime_error naming the file.
void WriteJointsCsv(const ConvertedTrial& converted, const MarkerTrial& trial, const KinematicModel& model,
                    const std::string& path);

/// Writes the per-frame series (frame, time, status, median/RMS/max residual in mm, iterations,
/// solve time in us, markers used, and the jumped and flipped joints as bit masks: bit j for model
/// joint j) as CSV, atomically.
void WriteSeriesCsv(const ConvertedTrial& converted, const MarkerTrial& trial, const std::string& path);

}  // namespace mimic
