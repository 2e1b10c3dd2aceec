#include "sim/plant/target_interpolator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mimic {

TargetInterpolator::TargetInterpolator(std::vector<double> lower, std::vector<double> upper,
                                       std::vector<double> velocity, double tick_period,
                                       const TargetInterpolatorConfig& config)
    : lower_(std::move(lower)),
      upper_(std::move(upper)),
      vmax_(std::move(velocity)),
      tick_period_(tick_period),
      config_(config),
      mean_period_(1.0 / 120.0) {
  if (upper_.size() != lower_.size() || vmax_.size() != lower_.size() || !(tick_period_ > 0.0)) {
    throw std::invalid_argument("TargetInterpolator: limits of different sizes or a bad tick period");
  }
  if (config_.capacity < 2 || !(config_.margin >= 0.0) || !(config_.adapt_time > 0.0) ||
      !(config_.max_rate_change >= 0.0 && config_.max_rate_change < 1.0) || !(config_.resync > 0.0)) {
    throw std::invalid_argument("TargetInterpolatorConfig: capacity >= 2, margin >= 0, adapt_time > 0, "
                                "0 <= max_rate_change < 1, resync > 0");
  }
  const size_t n = lower_.size();
  tau_.assign(static_cast<size_t>(config_.capacity), 0.0);
  id_.assign(static_cast<size_t>(config_.capacity), 0);
  q_.assign(static_cast<size_t>(config_.capacity) * n, 0.0);
  ref_.assign(n, 0.0);
  ref_vel_.assign(n, 0.0);
  Reset(ref_);
}

void TargetInterpolator::Reset(std::span<const double> q) {
  for (int j = 0; j < num_joints(); ++j) {
    ref_[j] = std::clamp(std::isfinite(q[j]) ? q[j] : 0.0, lower_[j], upper_[j]);
    ref_vel_[j] = 0.0;
  }
  head_ = count_ = 0;
  play_ = 0.0;
  rate_ = 1.0;
  lag_estimate_ = 0.0;
  stalled_ = true;
  arrived_ = run_start_ = false;
  arrived_motion_ = 0.0;
  ticks_since_arrival_ = 0;
  motion_per_arrival_ = time_per_arrival_ = 0.0;
}

double TargetInterpolator::lag() const {
  return count_ == 0 ? 0.0 : tau_[static_cast<size_t>(Slot(count_ - 1))] - play_;
}

int64_t TargetInterpolator::AddTarget(std::span<const double> target, double period, int* clamped) {
  period = std::max(period, 1e-6);
  mean_period_ += 0.1 * (period - mean_period_);
  if (count_ == 0) {
    // the first vertex: the current reference, now
    tau_[static_cast<size_t>(Slot(0))] = play_ = 0.0;
    id_[static_cast<size_t>(Slot(0))] = 0;
    std::copy(ref_.begin(), ref_.end(), Q(Slot(0)));
    count_ = 1;
  } else if (count_ == config_.capacity) {
    // full: pass over the oldest vertex
    head_ = Slot(1);
    --count_;
    play_ = std::max(play_, tau_[static_cast<size_t>(Slot(0))]);
  }
  const int prev = Slot(count_ - 1), slot = Slot(count_);
  arrived_motion_ += period;
  // the first vertex of a run lies a full target lag ahead: the play-head starts with its lag
  if (count_ == 1) {
    run_start_ = true;
    period = std::max(period, target_lag());
  }
  const double* prev_q = Q(prev);
  double* q = Q(slot);
  int n_clamped = 0;
  for (int j = 0; j < num_joints(); ++j) {
    const double x = std::isfinite(target[j]) ? target[j] : prev_q[j];
    q[j] = std::clamp(x, lower_[j], upper_[j]);
    n_clamped += q[j] != target[j];
  }
  tau_[static_cast<size_t>(slot)] = tau_[static_cast<size_t>(prev)] + period;
  id_[static_cast<size_t>(slot)] = next_id_;
  ++count_;
  arrived_ = true;
  if (clamped) *clamped = n_clamped;
  return next_id_++;
}

void TargetInterpolator::Resynchronise() {
  // a backlog (a late burst, a run restarted on a late command, commands that bring motion time
  // faster than real time) would apply the newest command, due when the play-head passes the vertex
  // before it, more than `resync` after the margin: the play-head skips ahead to that margin, and
  // the reference heads from where it is, in a straight line, for the vertex now ahead of it
  const double before_newest = tau_[static_cast<size_t>(Slot(count_ - 2))];
  if (before_newest - play_ > config_.margin + config_.resync) {
    const double to = before_newest - config_.margin;
    while (count_ >= 2 && tau_[static_cast<size_t>(Slot(1))] <= to) {
      head_ = Slot(1);
      --count_;
    }
    tau_[static_cast<size_t>(Slot(0))] = play_ = to;
    std::copy(ref_.begin(), ref_.end(), Q(Slot(0)));
    ++resyncs_;
  }
  // the lag after the arrivals of a tick (each is seen up to a tick late), smoothed over such ticks,
  // sets the play rate until the next arrival
  lag_estimate_ = run_start_ ? lag() : lag_estimate_ + 0.1 * (lag() - lag_estimate_);
  // the rate at which the commands bring motion time, measured within runs
  if (!run_start_) {
    motion_per_arrival_ += 0.01 * (arrived_motion_ - motion_per_arrival_);
    time_per_arrival_ += 0.01 * (static_cast<double>(ticks_since_arrival_) * tick_period_ - time_per_arrival_);
  }
  arrived_motion_ = 0.0;
  ticks_since_arrival_ = 0;
  run_start_ = false;
  const double feed = time_per_arrival_ > 0.0 ? motion_per_arrival_ / time_per_arrival_ : 1.0;
  rate_ = std::clamp(feed + (lag_estimate_ - target_lag()) / config_.adapt_time, 1.0 - config_.max_rate_change,
                     1.0 + config_.max_rate_change);
}

void TargetInterpolator::Advance(int64_t ticks) {
  ticks = std::max<int64_t>(ticks, 1);
  if (count_ < 2) {
    // no segment to play: hold
    std::fill(ref_vel_.begin(), ref_vel_.end(), 0.0);
    stalled_ = true;
    arrived_ = false;
    return;
  }
  if (arrived_) Resynchronise();
  arrived_ = false;
  ticks_since_arrival_ += ticks;
  const double rate = rate_;
  for (int64_t t = 0; t < ticks && count_ >= 2; ++t) {
    // no faster than DB's velocity limits on the current segment
    const size_t a = static_cast<size_t>(Slot(0)), b = static_cast<size_t>(Slot(1));
    const double span = tau_[b] - tau_[a];
    double r = rate;
    for (int j = 0; j < num_joints(); ++j) {
      const double speed = std::abs(Q(Slot(1))[j] - Q(Slot(0))[j]) / span;
      if (vmax_[j] > 0.0 && speed * r > vmax_[j]) r = vmax_[j] / speed;
    }
    play_ += tick_period_ * r;
    // drop the vertices the play-head has passed (keep the newest)
    while (count_ >= 2 && tau_[static_cast<size_t>(Slot(1))] <= play_) {
      head_ = Slot(1);
      --count_;
    }
    if (count_ == 1) play_ = tau_[static_cast<size_t>(Slot(0))];
    Evaluate(r);
  }
}

void TargetInterpolator::Evaluate(double rate) {
  if (count_ == 1) {
    // stopped at the newest vertex
    stalled_ = true;
    const double* q = Q(Slot(0));
    std::copy(q, q + num_joints(), ref_.begin());
    std::fill(ref_vel_.begin(), ref_vel_.end(), 0.0);
    current_vertex_ = applied_through_ = std::max(applied_through_, id_[static_cast<size_t>(Slot(0))]);
    return;
  }
  stalled_ = false;
  const size_t a = static_cast<size_t>(Slot(0)), b = static_cast<size_t>(Slot(1));
  const double span = tau_[b] - tau_[a];
  const double alpha = std::clamp((play_ - tau_[a]) / span, 0.0, 1.0);
  const double* qa = Q(Slot(0));
  const double* qb = Q(Slot(1));
  for (int j = 0; j < num_joints(); ++j) {
    ref_[j] = qa[j] + alpha * (qb[j] - qa[j]);
    ref_vel_[j] = (qb[j] - qa[j]) / span * rate;
  }
  current_vertex_ = id_[b];
  applied_through_ = std::max(applied_through_, id_[b]);
}

}  // namespace mimic
