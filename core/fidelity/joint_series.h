#pragma once
/// Joint-angle series on one clock, the input of the fidelity figures (DESIGN section 10): the
/// performer's (the ik's body poses, stamped with their capture instant) and the robot's (the
/// plant's measured angles, stamped with the PD tick), both CLOCK_MONOTONIC ns of one host.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

namespace mimic {

/// Thrown for series that cannot be compared (too short, no overlap, wrong sizes) and for bad
/// options; the message says which series or field and why.
class FidelityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Sample k was taken at t_ns[k] (CLOCK_MONOTONIC ns, strictly increasing) with joint angles
/// q.col(k) (rad, the model's joint order, num_joints rows).
struct JointSeries {
  std::vector<int64_t> t_ns;  ///< (N)
  Eigen::MatrixXd q;          ///< (num_joints x N)

  int size() const { return static_cast<int>(t_ns.size()); }
  int num_joints() const { return static_cast<int>(q.rows()); }
  bool empty() const { return t_ns.empty(); }
};

/// Collects samples in any order and builds a JointSeries: sorted by time, a sample whose time
/// another already has is dropped (the first one added is kept), and so is a sample with a
/// non-finite angle.
class JointSeriesBuilder {
 public:
  /// Throws FidelityError unless 0 < num_joints.
  explicit JointSeriesBuilder(int num_joints);

  /// One sample: `q` holds num_joints angles (rad).
  void Add(int64_t t_ns, std::span<const double> q);
  /// The series of the samples kept. The builder is left empty.
  JointSeries Build();

  int num_joints() const { return num_joints_; }
  int64_t added() const { return added_; }
  int64_t non_finite() const { return non_finite_; }    ///< samples dropped for a NaN or inf angle
  int64_t duplicates() const { return duplicates_; }    ///< samples dropped for a repeated time (after Build)

 private:
  int num_joints_;
  std::vector<int64_t> t_ns_;
  std::vector<double> q_;  // num_joints per sample, in the order added
  int64_t added_ = 0, non_finite_ = 0, duplicates_ = 0;
};

/// Linear interpolation of a series at increasing times: each At() call must ask for a time not
/// earlier than the previous call's (the cursor only moves forward), so a pass over N query times
/// costs O(N + size).
class SeriesCursor {
 public:
  explicit SeriesCursor(const JointSeries& series) : series_(&series) {}
  /// Sets `out` (num_joints) to the series at `t_ns`, linearly between the samples around it.
  /// False (out untouched) outside [front, back].
  template <class Out>
  bool At(int64_t t_ns, Out& out) {
    const std::vector<int64_t>& t = series_->t_ns;
    if (t.empty() || t_ns < t.front() || t_ns > t.back()) return false;
    while (k_ + 1 < t.size() && t[k_ + 1] <= t_ns) ++k_;
    if (k_ + 1 == t.size()) {
      out = series_->q.col(static_cast<Eigen::Index>(k_));
      return true;
    }
    const double w = static_cast<double>(t_ns - t[k_]) / static_cast<double>(t[k_ + 1] - t[k_]);
    out = (1.0 - w) * series_->q.col(static_cast<Eigen::Index>(k_)) + w * series_->q.col(static_cast<Eigen::Index>(k_ + 1));
    return true;
  }

 private:
  const JointSeries* series_;
  size_t k_ = 0;
};

}  // namespace mimic
