#include "sim/plant/target_interpolator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mimic {

TargetInterpolator::TargetInterpolator(std::vector<double> lower, std::vector<double> upper,
                                       std::vector<double> velocity, std::vector<double> acceleration,
                                       double tick_period, const TargetInterpolatorConfig& config)
    : lower_(std::move(lower)),
      upper_(std::move(upper)),
      vmax_(std::move(velocity)),
      amax_(std::move(acceleration)),
      tick_period_(tick_period),
      config_(config),
      mean_period_(1.0 / 120.0) {
  const size_t n = lower_.size();
  if (upper_.size() != n || vmax_.size() != n || amax_.size() != n || !(tick_period_ > 0.0)) {
    throw std::invalid_argument("TargetInterpolator: limits of different sizes or a bad tick period");
  }
  const TargetInterpolatorConfig& c = config_;
  if (!(c.lag >= 0.0 && c.lag <= 1.0) || !(c.blend > 0.0 && c.blend <= 1.0) || !(c.margin >= 0.0 && c.margin <= 1.0) ||
      !(c.acceleration_gain >= 0.0 && c.acceleration_gain <= 1.0) || !(c.adapt_time > 0.0) || !(c.rate_time > 0.0) ||
      !(c.max_rate_change >= 0.0 && c.max_rate_change < 1.0) || !(c.resync > 0.0) || !(c.resync_back > 0.0)) {
    throw std::invalid_argument("TargetInterpolatorConfig: 0 <= lag <= 1 s, 0 < blend <= 1 s, 0 <= margin <= 1 s, "
                                "0 <= acceleration_gain <= 1, adapt_time > 0, rate_time > 0, 0 <= max_rate_change < 1, "
                                "resync > 0, resync_back > 0");
  }
  q_.assign(static_cast<size_t>(kHistory) * n, 0.0);
  for (std::vector<double>* v : {&pq_, &pv_, &pa_, &bq_, &bv_, &ba_, &hold_, &b0_, &b1_, &b2_, &b3_, &b4_, &b5_,
                                 &blend_age_, &ref_, &ref_vel_, &ref_acc_}) {
    v->assign(n, 0.0);
  }
  Reset(ref_);
}

void TargetInterpolator::Reset(std::span<const double> q) {
  for (int j = 0; j < num_joints(); ++j) {
    ref_[j] = std::clamp(std::isfinite(q[j]) ? q[j] : 0.0, lower_[j], upper_[j]);
    ref_vel_[j] = ref_acc_[j] = 0.0;
    blend_age_[j] = config_.blend;  // no blend running
  }
  history_ = 0;
  have_vertex_ = false;
  play_ = 0.0;
  rate_ = rate_target_ = 1.0;
  lag_estimate_ = 0.0;
  newest_age_ = previous_age_ = 0.0;
  stalled_ = true;
  arrived_ = run_start_ = false;
  arrived_motion_ = 0.0;
  ticks_since_arrival_ = 0;
  motion_per_arrival_ = time_per_arrival_ = 0.0;
}

int64_t TargetInterpolator::AddTarget(std::span<const double> target, double period, int* clamped, double age) {
  period = std::max(period, 1e-6);
  newest_age_ = std::isfinite(age) ? std::max(age, 0.0) : 0.0;
  mean_period_ += 0.1 * (period - mean_period_);
  // a run starts with the first command after Reset, or after the reference stopped for want of
  // commands: its first vertex is placed the target lag ahead of the play-head
  const bool start = !have_vertex_ || (stalled_ && !arrived_);
  const double tau = start ? play_ - rate_ * newest_age_ + config_.lag : tau_[0] + period;
  if (start) {
    history_ = 0;
    run_start_ = true;
  }
  // the previous target (for non-finite angles): the newest vertex, else the reference
  const int n = num_joints();
  double* prev = have_vertex_ ? Q(0) : ref_.data();
  // shift the history (newest first) into place; slot 0 gets the new vertex
  for (int i = kHistory - 1; i >= 1; --i) {
    tau_[i] = tau_[i - 1];
    std::copy(Q(i - 1), Q(i - 1) + n, Q(i));
  }
  if (have_vertex_) prev = Q(1);
  double* q = Q(0);
  int n_clamped = 0;
  for (int j = 0; j < n; ++j) {
    const double x = std::isfinite(target[j]) ? target[j] : prev[j];
    q[j] = std::clamp(x, lower_[j], upper_[j]);
    n_clamped += q[j] != target[j];
  }
  tau_[0] = tau;
  history_ = std::min(history_ + 1, kHistory);
  have_vertex_ = true;
  arrived_ = true;
  arrived_motion_ += period;
  if (clamped) *clamped = n_clamped;
  return next_id_++;
}

void TargetInterpolator::Predict() {
  // where braking starts: one mean command period (plus the margin) of play after this arrival
  brake_at_ = (play_ - tau_[0]) + mean_period_ + config_.margin;
  brake_time_ = mean_period_;
  const double T = brake_time_;
  for (int j = 0; j < num_joints(); ++j) {
    // velocity and acceleration at the newest vertex: the quadratic through the newest three
    double v = 0.0, a = 0.0;
    const double q0 = Q(0)[j];
    if (history_ >= 2) {
      const double h2 = tau_[0] - tau_[1];
      const double d2 = (q0 - Q(1)[j]) / h2;
      v = d2;
      if (history_ >= 3) {
        const double h1 = tau_[1] - tau_[2];
        const double d1 = (Q(1)[j] - Q(2)[j]) / h1;
        a = 2.0 * (d2 - d1) / (h1 + h2);
        v = d2 + 0.5 * a * h2;
      }
    }
    a *= config_.acceleration_gain;
    const double vmax = vmax_[j], amax = amax_[j];
    if (vmax > 0.0) v = std::clamp(v, -vmax, vmax);
    if (amax > 0.0) a = std::clamp(a, -amax, amax);
    // within the velocity limit up to where braking starts
    if (vmax > 0.0 && brake_at_ > 0.0) {
      const double vb = v + a * brake_at_;
      if (std::abs(vb) > vmax) a = (std::copysign(vmax, vb) - v) / brake_at_;
    }
    pq_[j] = q0;
    pv_[j] = v;
    pa_[j] = a;
    const double s = brake_at_;
    bq_[j] = q0 + s * (v + 0.5 * a * s);
    bv_[j] = v + a * s;
    ba_[j] = a;
    hold_[j] = bq_[j] + T * (0.5 * bv_[j] + ba_[j] * T / 12.0);
  }
}

void TargetInterpolator::Prediction(int j, double sigma, double* c, double* cd, double* cdd) const {
  if (sigma <= brake_at_) {
    *c = pq_[j] + sigma * (pv_[j] + 0.5 * pa_[j] * sigma);
    *cd = pv_[j] + pa_[j] * sigma;
    *cdd = pa_[j];
    return;
  }
  const double T = brake_time_;
  const double x = (sigma - brake_at_) / T;
  if (x >= 1.0) {
    *c = hold_[j];
    *cd = *cdd = 0.0;
    return;
  }
  // velocity from (bv, ba) to rest by a cubic Hermite in x; position its integral
  const double x2 = x * x, x3 = x2 * x, x4 = x3 * x;
  const double h00 = 1.0 - 3.0 * x2 + 2.0 * x3, h10 = x - 2.0 * x2 + x3;
  const double i00 = x - x3 + 0.5 * x4, i10 = 0.5 * x2 - 2.0 * x3 / 3.0 + 0.25 * x4;
  *c = bq_[j] + T * (bv_[j] * i00 + ba_[j] * T * i10);
  *cd = bv_[j] * h00 + ba_[j] * T * h10;
  *cdd = bv_[j] * (6.0 * x2 - 6.0 * x) / T + ba_[j] * (1.0 - 4.0 * x + 3.0 * x2);
}

void TargetInterpolator::StartBlend(int j, double r, double rd, double rdd) {
  // the quintic that takes the difference (position, velocity, acceleration) between the reference
  // and the prediction at the play-head to zero over `blend` s, C2 at both ends
  double c, cd, cdd;
  Prediction(j, play_ - tau_[0], &c, &cd, &cdd);
  const double e0 = r - c, e1 = rd - rate_ * cd, e2 = rdd - rate_ * rate_ * cdd;
  const double T = config_.blend, T2 = T * T, T3 = T2 * T;
  b0_[j] = e0;
  b1_[j] = e1;
  b2_[j] = 0.5 * e2;
  b3_[j] = (-20.0 * e0 - 12.0 * e1 * T - 3.0 * e2 * T2) / (2.0 * T3);
  b4_[j] = (30.0 * e0 + 16.0 * e1 * T + 3.0 * e2 * T2) / (2.0 * T3 * T);
  b5_[j] = (-12.0 * e0 - 6.0 * e1 * T - e2 * T2) / (2.0 * T3 * T2);
  blend_age_[j] = 0.0;
}

void TargetInterpolator::Advance(int64_t ticks) {
  ticks = std::max<int64_t>(ticks, 1);
  if (!have_vertex_) {
    // nothing to play: hold
    std::fill(ref_vel_.begin(), ref_vel_.end(), 0.0);
    std::fill(ref_acc_.begin(), ref_acc_.end(), 0.0);
    stalled_ = true;
    return;
  }
  if (arrived_) {
    // the lag at the newest arrival's instant, smoothed over arrivals, and the rate at which the
    // commands bring motion time, measured within runs
    const double lag_now = lag() + rate_ * newest_age_;
    if (run_start_) {
      lag_estimate_ = lag_now;
    } else {
      lag_estimate_ += 0.1 * (lag_now - lag_estimate_);
      motion_per_arrival_ += 0.01 * (arrived_motion_ - motion_per_arrival_);
      // the time between the two arrivals' instants (not the tick grid's)
      const double between = static_cast<double>(ticks_since_arrival_) * tick_period_ + previous_age_ - newest_age_;
      time_per_arrival_ += 0.01 * (between - time_per_arrival_);
    }
    // a play-head far behind its lag (a burst, periods faster than real time), or ahead of it for
    // long (commands lost, periods slower than real time), skips there; the blend keeps it smooth
    if (lag_now > config_.lag + config_.resync || lag_estimate_ < config_.lag - config_.resync_back) {
      play_ = tau_[0] - config_.lag + rate_ * newest_age_;
      lag_estimate_ = config_.lag;
      ++resyncs_;
    }
    const double feed = time_per_arrival_ > 0.0 ? motion_per_arrival_ / time_per_arrival_ : 1.0;
    rate_target_ = std::clamp(feed + (lag_estimate_ - config_.lag) / config_.adapt_time,
                              1.0 - config_.max_rate_change, 1.0 + config_.max_rate_change);
    arrived_motion_ = 0.0;
    ticks_since_arrival_ = 0;
    previous_age_ = newest_age_;
    run_start_ = false;
    arrived_ = false;
    // the new prediction, and the blend from the reference as it is onto it
    Predict();
    for (int j = 0; j < num_joints(); ++j) StartBlend(j, ref_[j], ref_vel_[j], ref_acc_[j]);
    applied_through_ = current_vertex_ = next_id_ - 1;
  }
  ticks_since_arrival_ += ticks;
  for (int64_t t = 0; t < ticks; ++t) Step(tick_period_);
}

void TargetInterpolator::Step(double dt) {
  rate_ += (rate_target_ - rate_) * std::min(1.0, dt / config_.rate_time);
  play_ += rate_ * dt;
  const double sigma = play_ - tau_[0];
  const double T = config_.blend;
  bool blending = false, guarded = false;
  for (int j = 0; j < num_joints(); ++j) {
    double c, cd, cdd;
    Prediction(j, sigma, &c, &cd, &cdd);
    double r = c, rd = rate_ * cd, rdd = rate_ * rate_ * cdd;
    double& age = blend_age_[j];
    if (age < T) {
      age = std::min(age + dt, T);
      const double t = age;
      r += b0_[j] + t * (b1_[j] + t * (b2_[j] + t * (b3_[j] + t * (b4_[j] + t * b5_[j]))));
      rd += b1_[j] + t * (2.0 * b2_[j] + t * (3.0 * b3_[j] + t * (4.0 * b4_[j] + t * 5.0 * b5_[j])));
      rdd += 2.0 * b2_[j] + t * (6.0 * b3_[j] + t * (12.0 * b4_[j] + t * 20.0 * b5_[j]));
      blending = blending || age < T;
    }
    // guards: DB's velocity limit, braking at DB's acceleration limit before a position limit (so
    // that the reference never runs into one), the position limits; on the velocity and the step
    const double prev = ref_[j], vmax = vmax_[j], amax = amax_[j];
    double rdg = rd, rddg = rdd;
    if (vmax > 0.0) rdg = std::clamp(rdg, -vmax, vmax);
    if (amax > 0.0) {
      // the largest speed v with v dt + v^2 / (2 amax) <= the distance left (as the limiter brakes)
      const double adt = amax * dt;
      const double up = std::sqrt(adt * adt + 2.0 * amax * std::max(upper_[j] - prev, 0.0)) - adt;
      const double down = std::sqrt(adt * adt + 2.0 * amax * std::max(prev - lower_[j], 0.0)) - adt;
      if (rdg > up) {
        rdg = up;
        rddg = -amax;
      } else if (rdg < -down) {
        rdg = -down;
        rddg = amax;
      }
    }
    double lo = lower_[j], hi = upper_[j];
    if (rdg != rd) lo = hi = prev + rdg * dt;  // the step follows the guarded velocity
    if (vmax > 0.0) {
      lo = std::max(lo, prev - vmax * dt);
      hi = std::min(hi, prev + vmax * dt);
    }
    const double rg = std::clamp(std::clamp(r, lo, hi), lower_[j], upper_[j]);
    if ((rg >= upper_[j] && rdg > 0.0) || (rg <= lower_[j] && rdg < 0.0)) rdg = rddg = 0.0;
    ref_[j] = rg;
    ref_vel_[j] = rdg;
    ref_acc_[j] = rdd;
    if (std::abs(rg - r) > 1e-12 || std::abs(rdg - rd) > 1e-9) {
      // the blend restarts from the guarded state
      if (rdg == rd) rddg = 0.0;
      ref_acc_[j] = rddg;
      StartBlend(j, rg, rdg, rddg);
      guarded = blending = true;
    }
  }
  guarded_ticks_ += guarded;
  stalled_ = !blending && sigma >= brake_at_ + brake_time_;
}

}  // namespace mimic
