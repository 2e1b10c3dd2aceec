#pragma once
/// Joint trajectories as CSV files: the format mimic-convert writes and mimic-synth's *_truth.csv
/// files have, read and written by mimic-concat.
///
/// Format: one header line, then one line per frame, comma-separated, no quoting:
///   frame,time,rx,ry,rz,dx,dy,dz,<DB's 30 joint names in DB's order>[,more columns]
///   frame    integer frame number
///   time     s, strictly increasing
///   rx ry rz the root (the paper's body frame B) orientation in the world as a rotation vector (rad)
///   dx dy dz the root position in the world (m)
///   joints   DB joint angles (rad), in the order of KinematicModel::Db() (sim/db/README.md)
/// The first 38 columns must be exactly these, in this order; further columns (e.g. the residual
/// and status columns a converter adds) are ignored on reading. Empty lines are ignored.
///
/// The root pose is the performer's, not DB's (DB is mounted at the pelvis): it is carried along
/// for viewers and reports.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// A joint trajectory, one entry per frame in every vector.
struct JointClip {
  std::vector<std::int64_t> frame;       ///< frame numbers as read (messages name them)
  std::vector<double> time;              ///< s, strictly increasing
  std::vector<Eigen::Vector3d> r;        ///< root orientation, rotation vector (rad)
  std::vector<Eigen::Vector3d> d;        ///< root position (m)
  std::vector<Eigen::VectorXd> theta;    ///< joint angles (rad), DB order

  int num_frames() const { return static_cast<int>(time.size()); }
  /// last time - first time (s); 0 for fewer than two frames.
  double duration() const { return time.size() < 2 ? 0.0 : time.back() - time.front(); }
  /// The frame rate (Hz): (frames - 1) / duration when every frame interval is within 1 % of the
  /// median, else 1 / median; a whole number of Hz when that is within the precision of the
  /// time column (1 us over the span). 0 for fewer than two frames.
  double rate_hz() const;
};

/// Thrown for a file that is not such a CSV; the message names the file, the line and the column.
class JointClipError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads a CSV of `model`'s joints (file comment). Throws JointClipError naming the file and, for
/// content, the line and column: unreadable file, a header that differs, a missing or
/// non-numeric or non-finite value, a time that does not increase, no frames.
JointClip ReadJointClipCsv(const std::string& path, const KinematicModel& model);

/// Writes `clip` as such a CSV (38 columns) atomically: to a temporary file beside `path`, renamed
/// over it when complete; nothing is left behind on failure. Frames are numbered from 1. Throws
/// JointClipError naming the file (cannot write) or std::invalid_argument for a malformed clip.
void WriteJointClipCsv(const JointClip& clip, const KinematicModel& model, const std::string& path);

}  // namespace mimic
