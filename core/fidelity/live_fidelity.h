#pragma once
/// Fidelity live (DESIGN section 10): the figures of fidelity.h over a sliding window of the newest
/// samples, for a dashboard or a node's status line. Samples go in as they arrive; View() gives, for
/// the window, the RMS and max at lag 0 and at the best lag of the grid (refined by a parabola
/// through its neighbours), the lag, and the worst joint.
///
/// How: the newest performer samples are kept in a ring. A robot sample waits (in a second ring)
/// until the performer has a sample at or after its time, then its error at every grid lag,
/// e(L) = q_robot(t) - q_performer(t - L), goes into the sums of the window's time bucket (squares
/// and max per lag and joint). The window is the current bucket and the `window / bucket` before it.
/// A robot sample is compared only when the performer covers [t - lag_max, t] without a gap, as in
/// fidelity.h; robot samples the performer never reaches within `robot_wait` are dropped (counted).
///
/// Cost per robot sample: lags x joints multiply-adds (301 x 22 with the defaults); View(): that
/// times the buckets. Nothing allocates after construction. Not thread-safe: one caller at a time.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/fidelity/joint_series.h"

namespace mimic {

struct LiveFidelityConfig {
  double window = 10.0;    ///< s, the window of the figures (a whole number of buckets, >= bucket)
  double bucket = 1.0;     ///< s, the time resolution of the window (> 0)
  double lag_max = 0.3;    ///< s, the largest lag searched (>= 0)
  double lag_step = 0.001; ///< s, the grid step (> 0)
  double max_gap = 0.1;    ///< s: performer samples further apart are a gap (> 0)
  int performer_capacity = 2048;  ///< performer samples kept: more than lag_max + robot_wait at its rate
  int robot_capacity = 1024;      ///< robot samples waiting for the performer: robot_wait at the robot's rate
  double robot_wait = 0.5;  ///< s (robot clock) a robot sample may wait for the performer to reach it

  /// Throws FidelityError naming the field of a bad value.
  void Validate() const;
};

/// The figures of the window.
struct LiveFidelityView {
  static constexpr int kMaxJoints = 32;
  bool valid = false;            ///< some robot sample compared in the window
  int64_t compared = 0;          ///< robot samples in the window
  double window = 0.0;           ///< s covered by the window's buckets
  double rms_zero = 0.0, max_zero = 0.0;  ///< rad, lag 0
  double lag = 0.0;              ///< s, the best lag
  double rms_best = 0.0, max_best = 0.0;  ///< rad, at the best lag (max at the nearest grid lag)
  bool best_at_limit = false;    ///< the best lag is lag_max: the delay may be longer
  int worst_joint = -1;          ///< model joint index with the largest RMS at the best lag
  double worst_rms = 0.0;        ///< rad
  int num_joints = 0;            ///< joints compared
  std::array<int, kMaxJoints> joints{};          ///< their model indices
  std::array<double, kMaxJoints> joint_rms_best{};  ///< rad, at the grid lag nearest the best
  // since construction
  int64_t total_compared = 0;
  int64_t dropped_unreached = 0;   ///< robot samples the performer did not reach in time
  int64_t dropped_uncovered = 0;   ///< robot samples without performer data over [t - lag_max, t] or across a gap
  int64_t performer_rejected = 0;  ///< performer samples out of order (not after the newest) or non-finite
  int64_t robot_rejected = 0;      ///< robot samples out of order or non-finite
};

class LiveFidelity {
 public:
  /// `joints`: model indices of the joints compared (each < num_joints, at most
  /// LiveFidelityView::kMaxJoints); `num_joints`: angles per sample. Throws FidelityError.
  LiveFidelity(std::span<const int> joints, int num_joints, const LiveFidelityConfig& config = {});

  /// A performer sample: capture time, num_joints angles (rad).
  void AddPerformer(int64_t t_ns, std::span<const double> q);
  /// A robot sample: tick time (the performer's clock), num_joints angles (rad).
  void AddRobot(int64_t t_ns, std::span<const double> q);
  /// The window's figures.
  LiveFidelityView View() const;
  /// Forgets every sample (a new run).
  void Reset();

  const LiveFidelityConfig& config() const { return config_; }
  int num_lags() const { return num_lags_; }

 private:
  struct Bucket {
    int64_t id = INT64_MIN;  // floor(t / bucket)
    int64_t count = 0;
    std::vector<double> sum_sq;   // (num_lags x joints) lag-major
    std::vector<double> max_abs;  // (num_lags x joints)
  };
  // compares the waiting robot samples the performer has reached; drops those it never will
  void Drain();
  // one robot sample (time, num_joints angles) into the window; false if the performer does not cover it
  bool Compare(int64_t t_ns, const double* q);
  const double* PerformerAt(uint64_t index) const { return &performer_q_[(index % performer_cap_) * num_joints_]; }
  int64_t PerformerT(uint64_t index) const { return performer_t_[index % performer_cap_]; }

  LiveFidelityConfig config_;
  std::vector<int> joints_;
  int num_joints_;
  int num_lags_;
  std::vector<int64_t> lag_ns_;  // (num_lags)
  int64_t lag_max_ns_, max_gap_ns_, bucket_ns_, robot_wait_ns_;

  // performer ring: samples [performer_begin_, performer_end_) by absolute index
  uint64_t performer_cap_;
  std::vector<int64_t> performer_t_;
  std::vector<double> performer_q_;
  uint64_t performer_begin_ = 0, performer_end_ = 0;
  // robot samples waiting: [robot_begin_, robot_end_)
  uint64_t robot_cap_;
  std::vector<int64_t> robot_t_;
  std::vector<double> robot_q_;
  uint64_t robot_begin_ = 0, robot_end_ = 0;
  int64_t newest_robot_ns_ = INT64_MIN;

  std::vector<Bucket> buckets_;
  int64_t newest_bucket_ = INT64_MIN;

  int64_t total_compared_ = 0, dropped_unreached_ = 0, dropped_uncovered_ = 0;
  int64_t performer_rejected_ = 0, robot_rejected_ = 0;
};

}  // namespace mimic
