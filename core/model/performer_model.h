#pragma once
/// The performer model (paper Sections 3-5): DB's kinematic structure at the performer's
/// dimensions, with the performer's markers. Calibration writes it; the IK, the nodes and the
/// synthetic performer's ground truth read it. Stored as a human-readable YAML file (mm and degrees
/// at that boundary, metres and radians inside).

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// A marker of the model: the body part it is attached to and its local coordinates y_j in that
/// part's frame (Eq. 3, Eq. 7).
struct ModelMarker {
  std::string name;
  BodyPart part = BodyPart::kTorso;
  Eigen::Vector3d y_part = Eigen::Vector3d::Zero();  ///< in the part frame (m)
};

/// How a chain's axis fit (Section 4) ended; see EstimateAxisLocations (axis_estimation.h) for the
/// test of a wrong basin.
enum class ChainConvergence {
  kConverged,     ///< the first fit's RMS is near the marker noise
  kRestarted,     ///< the first fit landed in a wrong basin; an automatic restart converged
  kNotConverged,  ///< no fit came near the marker noise: the axes are not trustworthy
};
/// "converged", "restarted", "not converged".
const char* ChainConvergenceName(ChainConvergence c);

/// Per-chain fit statistics of the joint-axis estimation (Section 4).
struct ChainReport {
  int frames_used = 0;
  int frames_skipped = 0;    ///< frames where the chain had too few markers
  double rms_residual = 0.0; ///< RMS marker residual over the frames used (m)
  int iterations = 0;        ///< solver iterations, all fits together
  std::string termination;   ///< the solver's word on how the last fit stopped
  ChainConvergence convergence = ChainConvergence::kConverged;  ///< the verdict
  /// (m) the RMS the chain's markers would have at the marker noise alone, estimated from the
  /// residuals of the parent part's rigid fits; the verdict compares rms_residual with it
  double noise_rms = 0.0;
  int restarts = 0;          ///< automatic restarts (frames re-solved or whole fits)
};

/// Where a model's data came from.
struct ModelSource {
  std::string zero_file;        ///< the zero-configuration (reference) trial
  int zero_first = 0, zero_last = 0;  ///< frames used (file numbering, inclusive)
  std::string reference_pose;   ///< "zero", "tpose", "apose" or a file
  std::string rom_file;         ///< the range-of-motion trial ("" when re-used)
  int rom_first = 0, rom_last = 0;
  std::string reused_model;     ///< the earlier model whose axes were kept (Section 5), if any
  std::string markerset;        ///< the marker set used
};

/// The performer model.
struct PerformerModel {
  std::string name;             ///< a label for the performer
  KinematicModel kinematics;    ///< G_x, axis locations and human limits set for the performer
  std::vector<ModelMarker> markers;
  ModelSource source;
  std::map<std::string, ChainReport> chains;  ///< by ChainName
  Eigen::Isometry3d X_world_B_zero = Eigen::Isometry3d::Identity();  ///< B in the zero trial's world
  std::string solver_report;    ///< free text: the solver's summary

  /// The markers as body points for forward kinematics (p0_B = G_part * y_part), in marker order.
  std::vector<BodyPoint> BodyPoints() const;
  /// Index of the marker named `name`, or -1.
  int MarkerIndex(const std::string& name) const;
};

/// Thrown for a model file that cannot be read or fails validation; names the file and the field.
class PerformerModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `model` to `path` as YAML, atomically (a temporary file renamed over `path`). Throws
/// PerformerModelError naming the file if it cannot be written.
void SavePerformerModel(const PerformerModel& model, const std::string& path);

/// Reads a model written by SavePerformerModel. The structure comes from `db` (DB's URDF and limits;
/// by default KinematicModel::Db()); every joint, part and marker in the file is validated: unknown
/// names, missing entries, non-finite numbers, limits out of order. Throws PerformerModelError
/// naming the file and the field.
PerformerModel LoadPerformerModel(const std::string& path);
PerformerModel LoadPerformerModel(const std::string& path, const KinematicModel& db);

/// Writes a URDF of DB's structure at the performer's dimensions (for any URDF viewer): DB's joint
/// limits and masses, link frames at the performer's axis locations.
void WritePerformerUrdf(const PerformerModel& model, const std::string& db_urdf_path, const std::string& path);

}  // namespace mimic
