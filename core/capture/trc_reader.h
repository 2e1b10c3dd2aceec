#pragma once
/// Reading OpenSim / Motion Analysis TRC marker files ("PathFileType 4", tab-separated text) into
/// a MarkerTrial.
///
/// Layout: line 1 "PathFileType <n> (X/Y/Z) <name>"; line 2 header keys (DataRate, CameraRate,
/// NumFrames, NumMarkers, Units, OrigDataRate, OrigDataStartFrame, OrigNumFrames), line 3 their
/// values (separated by tabs or blanks, in any number); line 4 "Frame#", "Time" and one label per
/// marker (tab-separated, blank cells between them); line 5 the X1 Y1 Z1 ... column names; then
/// one row per frame: frame number, time, X Y Z per marker. Blank cells (two tabs in a row, or a
/// row that ends early) are a marker not seen and give NaN; trailing tabs are ignored.
///
/// Coordinates are converted from Units (mm, cm or m; mm assumed, with a warning, when absent)
/// to metres. Problems that leave the data usable are warnings in MarkerTrial::warnings: frame
/// numbers that disagree with NumFrames or are not consecutive, a label count that disagrees with
/// NumMarkers, unparsable cells (read as missing), rows with extra cells.

#include <span>
#include <string>
#include <string_view>

#include "core/capture/marker_trial.h"

namespace mimic {

/// Options of the TRC reader.
struct TrcOptions {
  /// The file is Y-up (OpenSim's convention: x forward, y up, z to the subject's right): rotate it
  /// into mimic's z-up world (x forward, y left, z up) by +90 degrees about x,
  /// p_world = R * p_file with R = [1 0 0; 0 0 -1; 0 1 0], i.e. (x, y, z) -> (x, -z, y), a proper
  /// rotation (det R = +1). False: keep the file's axes.
  bool y_up_to_z_up = false;
};

/// The rotation applied by TrcOptions::y_up_to_z_up: R_world_file for a Y-up file.
Eigen::Matrix3d YUpToZUpRotation();

/// The up axis of a trial, as DetectUpAxis finds it.
struct UpAxis {
  std::string axis = "+z";  ///< the file's axis that points up: "+x", "-x", "+y", "-y", "+z" or "-z"
  Eigen::Matrix3d R_world_file = Eigen::Matrix3d::Identity();  ///< RotationToZUp(axis)
  double height = 0.0;         ///< (m) mean height of the upper markers above the lower ones along it
  double deviation_deg = 0.0;  ///< angle between the measured up direction and that axis
  int frames = 0;              ///< frames that had both upper and lower markers
  /// "+y (the upper markers 1.52 m above the lower ones, 1.3 deg from the axis)"
  std::string Describe() const;
};

/// Detects the up axis of a trial of a performer standing or moving upright (a static trial, gait,
/// running): the mean over frames of the centroid of the `upper` columns (head, shoulders) minus
/// that of the `lower` columns (feet), snapped to the nearest axis of the file (gravity is along an
/// axis of every lab frame). Throws CaptureFileError naming the trial when no frame has both kinds
/// of markers, when the direction is more than 30 deg from every axis (the performer is not upright,
/// or the markers are not where their names say), or when the two are less than 0.3 m apart.
UpAxis DetectUpAxis(const MarkerTrial& trial, std::span<const int> upper, std::span<const int> lower);

/// The proper rotation R_world_file that takes the file axis `axis` ("+x" ... "-z") to mimic's +z
/// (a quarter or half turn about x or y; for "+y" it is YUpToZUpRotation()). Throws
/// std::invalid_argument for another name.
Eigen::Matrix3d RotationToZUp(const std::string& axis);

/// Rotates every position of `trial` by R_world_file (missing markers stay NaN).
void RotateTrial(MarkerTrial& trial, const Eigen::Matrix3d& R_world_file);

/// Brings `trial` into mimic's z-up world and says what was done: `up` is "auto" (DetectUpAxis on
/// the `upper` and `lower` columns) or the file's up axis ("+x" ... "-z"). Returns a line such as
/// "up axis of FILE: +y, detected: ...; rotated into mimic's z-up world". Throws as DetectUpAxis
/// and RotationToZUp do.
std::string OrientTrial(MarkerTrial& trial, const std::string& up, std::span<const int> upper, std::span<const int> lower);

/// Reads the TRC file at `path`. Throws CaptureFileError ("<path>: <line or header>: <problem>")
/// when the file cannot be opened, the first line is not a PathFileType line, the header lines or
/// the label line are missing, there is no usable DataRate (or CameraRate), or Units is not mm,
/// cm or m.
MarkerTrial ReadTrc(const std::string& path, const TrcOptions& options = {});

/// Reads TRC text held in memory; `source` names it in messages. Throws as ReadTrc does.
MarkerTrial ReadTrcText(std::string_view text, std::string source, const TrcOptions& options = {});

}  // namespace mimic
