#include "core/fidelity/live_fidelity.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mimic {

namespace {

int64_t SecondsToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

void Check(bool ok, const char* field, const std::string& problem) {
  if (!ok) throw FidelityError(std::string("live fidelity: ") + field + " " + problem);
}

int64_t FloorDiv(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

bool Finite(std::span<const double> q, int n) {
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(q[j])) return false;
  }
  return true;
}

}  // namespace

void LiveFidelityConfig::Validate() const {
  Check(std::isfinite(bucket) && bucket > 0, "bucket", "must be > 0 s");
  Check(std::isfinite(window) && window >= bucket && window / bucket <= 10000, "window",
        "must be >= bucket and at most 10000 buckets");
  Check(std::isfinite(lag_max) && lag_max >= 0 && lag_max <= 10, "lag_max", "must be in [0, 10] s");
  Check(std::isfinite(lag_step) && lag_step > 0 && lag_max / lag_step <= 10000, "lag_step",
        "must be > 0 s and give at most 10000 lags");
  Check(std::isfinite(max_gap) && max_gap > 0, "max_gap", "must be > 0 s");
  Check(performer_capacity >= 4, "performer_capacity", "must be >= 4");
  Check(robot_capacity >= 1, "robot_capacity", "must be >= 1");
  Check(std::isfinite(robot_wait) && robot_wait >= 0, "robot_wait", "must be >= 0 s");
}

LiveFidelity::LiveFidelity(std::span<const int> joints, int num_joints, const LiveFidelityConfig& config)
    : config_(config), joints_(joints.begin(), joints.end()), num_joints_(num_joints) {
  config_.Validate();
  Check(num_joints > 0, "num_joints", "must be > 0");
  Check(!joints_.empty() && static_cast<int>(joints_.size()) <= LiveFidelityView::kMaxJoints, "joints",
        "must name 1 to 32 joints");
  for (int j : joints_) Check(j >= 0 && j < num_joints, "joints", "index " + std::to_string(j) + " out of range");
  num_lags_ = static_cast<int>(std::floor(config_.lag_max / config_.lag_step + 1e-9)) + 1;
  for (int l = 0; l < num_lags_; ++l) lag_ns_.push_back(SecondsToNs(l * config_.lag_step));
  lag_max_ns_ = lag_ns_.back();
  max_gap_ns_ = SecondsToNs(config_.max_gap);
  bucket_ns_ = SecondsToNs(config_.bucket);
  robot_wait_ns_ = SecondsToNs(config_.robot_wait);
  performer_cap_ = static_cast<uint64_t>(config_.performer_capacity);
  performer_t_.assign(performer_cap_, 0);
  performer_q_.assign(performer_cap_ * num_joints_, 0.0);
  robot_cap_ = static_cast<uint64_t>(config_.robot_capacity);
  robot_t_.assign(robot_cap_, 0);
  robot_q_.assign(robot_cap_ * num_joints_, 0.0);
  const int num_buckets = static_cast<int>(std::llround(config_.window / config_.bucket)) + 1;
  buckets_.resize(num_buckets);
  for (Bucket& b : buckets_) {
    b.sum_sq.assign(static_cast<size_t>(num_lags_) * joints_.size(), 0.0);
    b.max_abs.assign(static_cast<size_t>(num_lags_) * joints_.size(), 0.0);
  }
}

void LiveFidelity::Reset() {
  performer_begin_ = performer_end_ = 0;
  robot_begin_ = robot_end_ = 0;
  newest_robot_ns_ = INT64_MIN;
  newest_bucket_ = INT64_MIN;
  for (Bucket& b : buckets_) b.id = INT64_MIN;
  total_compared_ = dropped_unreached_ = dropped_uncovered_ = performer_rejected_ = robot_rejected_ = 0;
}

void LiveFidelity::AddPerformer(int64_t t_ns, std::span<const double> q) {
  if (static_cast<int>(q.size()) < num_joints_ || !Finite(q, num_joints_) ||
      (performer_end_ > performer_begin_ && t_ns <= PerformerT(performer_end_ - 1))) {
    ++performer_rejected_;
    return;
  }
  if (performer_end_ - performer_begin_ == performer_cap_) ++performer_begin_;  // the oldest is overwritten
  const uint64_t slot = performer_end_ % performer_cap_;
  performer_t_[slot] = t_ns;
  std::copy_n(q.begin(), num_joints_, performer_q_.begin() + static_cast<std::ptrdiff_t>(slot * num_joints_));
  ++performer_end_;
  Drain();
}

void LiveFidelity::AddRobot(int64_t t_ns, std::span<const double> q) {
  if (static_cast<int>(q.size()) < num_joints_ || !Finite(q, num_joints_) || t_ns <= newest_robot_ns_) {
    ++robot_rejected_;
    return;
  }
  newest_robot_ns_ = t_ns;
  if (robot_end_ - robot_begin_ == robot_cap_) {  // no room: the oldest waiting one goes
    ++robot_begin_;
    ++dropped_unreached_;
  }
  const uint64_t slot = robot_end_ % robot_cap_;
  robot_t_[slot] = t_ns;
  std::copy_n(q.begin(), num_joints_, robot_q_.begin() + static_cast<std::ptrdiff_t>(slot * num_joints_));
  ++robot_end_;
  Drain();
}

void LiveFidelity::Drain() {
  while (robot_begin_ < robot_end_) {
    const uint64_t slot = robot_begin_ % robot_cap_;
    const int64_t t = robot_t_[slot];
    if (performer_end_ > performer_begin_ && PerformerT(performer_end_ - 1) >= t) {
      if (Compare(t, &robot_q_[slot * num_joints_])) {
        ++total_compared_;
      } else {
        ++dropped_uncovered_;
      }
    } else if (newest_robot_ns_ - t > robot_wait_ns_) {
      ++dropped_unreached_;
    } else {
      return;  // the performer may still reach it
    }
    ++robot_begin_;
  }
}

bool LiveFidelity::Compare(int64_t t, const double* q) {
  // the performer must cover [t - lag_max, t]: its oldest sample kept at or before t - lag_max
  if (PerformerT(performer_begin_) > t - lag_max_ns_) return false;
  // i: the newest sample at or before t (binary search over the ring, times increasing)
  uint64_t lo = performer_begin_, hi = performer_end_;  // T(lo) <= t < T(hi) (hi may be the end)
  while (hi - lo > 1) {
    const uint64_t mid = lo + (hi - lo) / 2;
    if (PerformerT(mid) <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const uint64_t i = lo;
  // no gap in [t - lag_max, t]: the segments (j, j + 1) with T(j) < t and T(j + 1) > t - lag_max
  for (uint64_t j = i;; --j) {
    if (j + 1 < performer_end_ && PerformerT(j) < t && PerformerT(j + 1) - PerformerT(j) > max_gap_ns_) return false;
    if (PerformerT(j) <= t - lag_max_ns_ || j == performer_begin_) break;
  }

  // the bucket of t: cleared when it is reused for a newer second
  const int64_t id = FloorDiv(t, bucket_ns_);
  const int64_t nb = static_cast<int64_t>(buckets_.size());
  Bucket& b = buckets_[static_cast<size_t>(((id % nb) + nb) % nb)];
  if (b.id != id) {
    b.id = id;
    b.count = 0;
    std::fill(b.sum_sq.begin(), b.sum_sq.end(), 0.0);
    std::fill(b.max_abs.begin(), b.max_abs.end(), 0.0);
  }
  newest_bucket_ = std::max(newest_bucket_, id);
  ++b.count;

  // every lag, query times decreasing: the segment index only moves back
  const size_t nj = joints_.size();
  uint64_t k = i;
  for (int l = 0; l < num_lags_; ++l) {
    const int64_t s = t - lag_ns_[l];
    while (k > performer_begin_ && PerformerT(k) > s) --k;
    const double* a = PerformerAt(k);
    double w = 0.0;
    const double* c = a;
    if (k + 1 < performer_end_ && PerformerT(k) < s) {
      c = PerformerAt(k + 1);
      w = static_cast<double>(s - PerformerT(k)) / static_cast<double>(PerformerT(k + 1) - PerformerT(k));
    }
    double* sum_sq = &b.sum_sq[static_cast<size_t>(l) * nj];
    double* max_abs = &b.max_abs[static_cast<size_t>(l) * nj];
    for (size_t n = 0; n < nj; ++n) {
      const int j = joints_[n];
      const double e = q[j] - ((1.0 - w) * a[j] + w * c[j]);
      sum_sq[n] += e * e;
      max_abs[n] = std::max(max_abs[n], std::abs(e));
    }
  }
  return true;
}

LiveFidelityView LiveFidelity::View() const {
  LiveFidelityView v;
  const size_t nj = joints_.size();
  v.num_joints = static_cast<int>(nj);
  for (size_t n = 0; n < nj; ++n) v.joints[n] = joints_[n];
  v.total_compared = total_compared_;
  v.dropped_unreached = dropped_unreached_;
  v.dropped_uncovered = dropped_uncovered_;
  v.performer_rejected = performer_rejected_;
  v.robot_rejected = robot_rejected_;
  if (newest_bucket_ == INT64_MIN) return v;

  const int64_t oldest = newest_bucket_ - static_cast<int64_t>(buckets_.size()) + 1;
  auto in_window = [&](const Bucket& b) { return b.id != INT64_MIN && b.id >= oldest && b.id <= newest_bucket_; };
  int buckets_used = 0;
  for (const Bucket& b : buckets_) {
    if (in_window(b) && b.count > 0) {
      v.compared += b.count;
      ++buckets_used;
    }
  }
  if (v.compared == 0) return v;
  v.valid = true;
  v.window = buckets_used * config_.bucket;
  const double n = static_cast<double>(v.compared);
  auto mse = [&](int l) {
    double s = 0.0;
    for (const Bucket& b : buckets_) {
      if (!in_window(b)) continue;
      for (size_t k = 0; k < nj; ++k) s += b.sum_sq[static_cast<size_t>(l) * nj + k];
    }
    return s / (n * static_cast<double>(nj));
  };
  auto max_at = [&](int l) {
    double m = 0.0;
    for (const Bucket& b : buckets_) {
      if (!in_window(b)) continue;
      for (size_t k = 0; k < nj; ++k) m = std::max(m, b.max_abs[static_cast<size_t>(l) * nj + k]);
    }
    return m;
  };

  int best = 0;
  double best_mse = 0.0;
  for (int l = 0; l < num_lags_; ++l) {
    const double m = mse(l);
    if (l == 0) v.rms_zero = std::sqrt(m);
    if (l == 0 || m < best_mse) {
      best = l;
      best_mse = m;
    }
  }
  v.max_zero = max_at(0);
  v.max_best = max_at(best);
  v.best_at_limit = num_lags_ > 1 && best == num_lags_ - 1;
  v.lag = best * config_.lag_step;
  v.rms_best = std::sqrt(best_mse);
  // between the grid neighbours: the vertex of the parabola through the three mean squares
  if (best > 0 && best + 1 < num_lags_) {
    const double y0 = mse(best - 1), y2 = mse(best + 1);
    const double curvature = y0 - 2.0 * best_mse + y2;
    if (curvature > 0) {
      const double delta = std::clamp(0.5 * (y0 - y2) / curvature, -0.5, 0.5);
      v.lag = (best + delta) * config_.lag_step;
      v.rms_best = std::sqrt(std::max(best_mse - 0.25 * (y0 - y2) * delta, 0.0));
    }
  }
  for (size_t k = 0; k < nj; ++k) {
    double s = 0.0;
    for (const Bucket& b : buckets_) {
      if (in_window(b)) s += b.sum_sq[static_cast<size_t>(best) * nj + k];
    }
    v.joint_rms_best[k] = std::sqrt(s / n);
    if (v.worst_joint < 0 || v.joint_rms_best[k] > v.worst_rms) {
      v.worst_joint = joints_[k];
      v.worst_rms = v.joint_rms_best[k];
    }
  }
  return v;
}

}  // namespace mimic
