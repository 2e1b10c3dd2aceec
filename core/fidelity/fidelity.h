#pragma once
/// Fidelity (DESIGN section 10): how far DB's measured joint angles are from the performer's, on the
/// capture clock, per joint and overall, RMS and max, at lag 0 and at the best constant lag.
///
/// The error of robot sample k at lag L is e_k(L) = q_robot(t_k) - q_performer(t_k - L), the
/// performer interpolated linearly between its samples: L > 0 means the robot follows late. The
/// best lag minimises the overall RMS; it is the delay a viewer sees. The lags searched are a grid
/// 0, step, ..., lag_max, then the minimum is refined between its grid neighbours (golden-section
/// search on the exact RMS), so the lag is found to well below the grid step.
///
/// Every lag is judged on the same robot samples: those at which the performer is known at every
/// lag searched, t_k - lag_max >= the performer's first sample, t_k <= its last, with no gap (two
/// consecutive performer samples more than max_gap apart) in [t_k - lag_max, t_k].
///
/// See live_fidelity.h for the windowed, allocation-free variant used live.

#include <string>
#include <vector>

#include "core/fidelity/joint_series.h"
#include "core/kinematics/kinematic_model.h"

namespace mimic {

/// The lag search and the comparison set.
struct FidelityOptions {
  double lag_max = 0.3;     ///< s, the largest lag searched (>= 0)
  double lag_step = 0.001;  ///< s, step of the lag grid (> 0)
  double max_gap = 0.1;     ///< s: performer samples further apart are a gap, never interpolated across (> 0)

  /// Throws FidelityError naming the field of a bad value.
  void Validate() const;
};

/// RMS and max |error| (rad).
struct ErrorFigures {
  double rms = 0.0;
  double max = 0.0;
};

/// The figures at one lag.
struct LagFigures {
  double lag = 0.0;                  ///< s
  ErrorFigures overall;              ///< over every compared joint and sample (rad)
  std::vector<ErrorFigures> joints;  ///< per compared joint, in FidelityReport::joints order (rad)
  int worst = -1;                    ///< index into `joints` of the largest RMS
};

/// The fidelity of a robot series against a performer series.
struct FidelityReport {
  std::vector<int> joints;               ///< model joint indices compared
  std::vector<std::string> joint_names;  ///< their names
  LagFigures at_zero;                    ///< lag 0
  LagFigures at_best;                    ///< the best lag
  bool best_at_limit = false;  ///< the best lag is lag_max: the true delay may be longer (search further)
  std::vector<double> lags;        ///< s, the lag grid
  std::vector<double> rms_by_lag;  ///< rad, the overall RMS at each grid lag
  int64_t robot_samples = 0;       ///< in the robot series
  int64_t compared = 0;            ///< robot samples compared (the set above)
  int64_t performer_samples = 0;
  int64_t first_ns = 0, last_ns = 0;  ///< time of the first and last robot sample compared
  FidelityOptions options;
};

/// The mocap joints of `model` (Joint::mocap), in model order: the joints fidelity compares.
std::vector<int> MocapJoints(const KinematicModel& model);

/// Compares `robot` with `performer` over `joints` (indices < num_joints of both series; names from
/// `model`). Throws FidelityError when the series have different joint counts, a joint index is out
/// of range, or no robot sample can be compared (the message gives both series' spans).
FidelityReport CompareJointSeries(const KinematicModel& model, const JointSeries& performer, const JointSeries& robot,
                                  const std::vector<int>& joints, const FidelityOptions& options = {});

/// For each compared robot sample (in time order, as CompareJointSeries chooses them): its time and
/// the RMS over `joints` of its error at `lag` (rad). For distributions (a CDF of the error).
struct SampleErrors {
  std::vector<int64_t> t_ns;
  std::vector<double> rms;
};
SampleErrors SampleErrorsAtLag(const JointSeries& performer, const JointSeries& robot, const std::vector<int>& joints,
                               const FidelityOptions& options, double lag);

/// Human-readable lines of a report: both lags, the lag found, and the `worst` joints with the
/// largest RMS at the best lag (degrees, ms).
std::vector<std::string> FidelityText(const FidelityReport& report, int worst = 4);

}  // namespace mimic
