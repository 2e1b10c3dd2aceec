#include "core/limits/joint_limiter.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mimic {
namespace {

// The largest speed v from which DB can still stop within distance `d` >= 0 when it moves at v for
// this step (dt) and then brakes at `a`, whatever the later steps' lengths: v dt + v^2 / (2 a) <= d.
// (Each later braking step of any length dt' keeps v' dt' + v'^2 / (2 a) within what is left, so the
// envelope never asks for more than the acceleration limit.) Infinite when a = 0 (no limit).
double StopSpeed(double d, double a, double dt) {
  if (d <= 0.0) return 0.0;
  if (a <= 0.0) return INFINITY;
  const double adt = a * dt;
  return std::sqrt(adt * adt + 2.0 * a * d) - adt;
}

constexpr double kMinPeriod = 1e-4;  // s; shorter sample spacings are taken as unknown

}  // namespace

void JointLimiterConfig::Validate() const {
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("JointLimiterConfig.") + field + ": " + what);
  };
  check(std::isfinite(timeout) && timeout > 0.0 && timeout <= 10.0, "timeout", "expected (0, 10] s");
  check(std::isfinite(hold_period) && hold_period > 0.0 && hold_period <= 1.0, "hold_period", "expected (0, 1] s");
  check(std::isfinite(nominal_period) && nominal_period >= kMinPeriod && nominal_period <= timeout, "nominal_period",
        "expected [1e-4 s, timeout]");
}

JointLimiter::JointLimiter(const KinematicModel& db, const JointLimiterConfig& config)
    : config_(config), nominal_period_(config.nominal_period) {
  config_.Validate();
  const int n = db.num_joints();
  if (n > 32) throw std::invalid_argument("JointLimiter: at most 32 joints (the saturation mask)");
  for (const Joint& j : db.joints()) {
    lower_.push_back(j.lower);
    upper_.push_back(j.upper);
    vmax_.push_back(j.velocity);
    amax_.push_back(j.acceleration);
    NonMocapRule rule = NonMocapRule::kFromPose;
    if (!j.mocap) {
      const bool eye = j.name.find("eye") != std::string::npos;
      const bool wrist = j.name.find("wrist") != std::string::npos;
      rule = eye ? config_.eyes : wrist ? config_.wrists : NonMocapRule::kZero;
    }
    rule_.push_back(rule);
  }
  q_.assign(n, 0.0);
  v_.assign(n, 0.0);
  target_.assign(n, 0.0);
  prev_target_.assign(n, 0.0);
  saturations_.assign(n, {});
  for (int j = 0; j < n; ++j) q_[j] = std::clamp(0.0, lower_[j], upper_[j]);
}

void JointLimiter::Reset(std::span<const double> q) {
  if (static_cast<int>(q.size()) != num_joints()) {
    throw std::invalid_argument("JointLimiter::Reset: expected " + std::to_string(num_joints()) + " angles, got " +
                                std::to_string(q.size()));
  }
  for (int j = 0; j < num_joints(); ++j) {
    q_[j] = std::isfinite(q[j]) ? std::clamp(q[j], lower_[j], upper_[j]) : std::clamp(0.0, lower_[j], upper_[j]);
    v_[j] = 0.0;
  }
  have_prev_target_ = false;
}

bool JointLimiter::OnTarget(std::span<const double> target, int64_t sample_ns, int64_t now_ns) {
  if (static_cast<int>(target.size()) != num_joints()) {
    throw std::invalid_argument("JointLimiter::OnTarget: expected " + std::to_string(num_joints()) +
                                " angles, got " + std::to_string(target.size()));
  }
  for (int j = 0; j < num_joints(); ++j) {
    if (rule_[j] == NonMocapRule::kFromPose && !std::isfinite(target[j])) {
      ++rejected_;
      return false;
    }
  }
  // the motion's step: the spacing of consecutive samples, unless the stream was interrupted
  double dt = nominal_period_;
  if (have_prev_target_ && !holding_) {
    const double spacing = static_cast<double>(sample_ns - last_sample_ns_) * 1e-9;
    if (spacing >= kMinPeriod && spacing <= config_.timeout) {
      dt = spacing;
      nominal_period_ = spacing;
    }
  }
  for (int j = 0; j < num_joints(); ++j) {
    target_[j] = rule_[j] == NonMocapRule::kFromPose ? target[j] : 0.0;
  }
  Step(dt);
  std::copy(target_.begin(), target_.end(), prev_target_.begin());
  have_prev_target_ = true;
  last_sample_ns_ = sample_ns;
  last_target_now_ns_ = now_ns;
  last_output_now_ns_ = now_ns;
  holding_ = false;
  started_ = true;
  return true;
}

bool JointLimiter::OnIdle(int64_t now_ns) {
  if (!started_) return false;
  const int64_t timeout_ns = static_cast<int64_t>(config_.timeout * 1e9);
  if (!holding_) {
    if (now_ns - last_target_now_ns_ <= timeout_ns) return false;
    // silence: the plant has stopped at the last command; hold it there, at rest
    holding_ = true;
    have_prev_target_ = false;
  } else if (now_ns - last_output_now_ns_ < static_cast<int64_t>(config_.hold_period * 1e9)) {
    return false;
  }
  std::fill(v_.begin(), v_.end(), 0.0);
  period_ = config_.hold_period;
  saturated_mask_ = 0;
  last_output_now_ns_ = now_ns;
  return true;
}

void JointLimiter::Step(double dt) {
  saturated_mask_ = 0;
  period_ = dt;
  for (int j = 0; j < num_joints(); ++j) {
    const double lo = lower_[j], hi = upper_[j], vmax = vmax_[j], amax = amax_[j];
    const double q = q_[j], v = v_[j];
    bool pos_sat = false, vel_sat = false, acc_sat = false;

    // 1. the target inside the position limits
    const double x = std::clamp(target_[j], lo, hi);
    pos_sat = x != target_[j];
    // the target's own velocity, from the previous target (0 when unknown)
    const double xd = have_prev_target_ ? std::clamp((x - std::clamp(prev_target_[j], lo, hi)) / dt, -vmax, vmax) : 0.0;

    // 2. land on the target this step, unless DB could no longer brake to the target's velocity
    //    before reaching it, or to rest before a position limit
    const double e = x - q;
    double vd = e / dt;
    // (landing at once is fine too when the target's velocity can be matched next step)
    const double brake = std::max(StopSpeed(std::abs(e), amax, dt), amax > 0.0 ? amax * dt : INFINITY);
    if (e > 0.0 && vd > xd + brake) {
      vd = xd + brake;
      acc_sat = true;
    } else if (e < 0.0 && vd < xd - brake) {
      vd = xd - brake;
      acc_sat = true;
    }
    const double up = StopSpeed(hi - q, amax, dt), down = StopSpeed(q - lo, amax, dt);
    if (vd > up) {
      vd = up;
      pos_sat = true;
    } else if (vd < -down) {
      vd = -down;
      pos_sat = true;
    }
    // 3. velocity limit, then acceleration limit
    if (std::abs(vd) > vmax) {
      vd = std::copysign(vmax, vd);
      vel_sat = true;
    }
    if (amax > 0.0) {
      const double dv = amax * dt;
      if (vd > v + dv) {
        vd = v + dv;
        acc_sat = true;
      } else if (vd < v - dv) {
        vd = v - dv;
        acc_sat = true;
      }
    }
    // 4. integrate; the position limits are hard whatever the rounding
    double qn = q + vd * dt;
    if (qn > hi || qn < lo) {
      qn = std::clamp(qn, lo, hi);
      vd = (qn - q) / dt;
      pos_sat = true;
    }
    q_[j] = qn;
    v_[j] = vd;

    SaturationCount& s = saturations_[j];
    s.position += pos_sat;
    s.velocity += vel_sat;
    s.acceleration += acc_sat;
    if (pos_sat || vel_sat || acc_sat) saturated_mask_ |= 1u << j;
  }
}

uint64_t JointLimiter::total_saturations() const {
  uint64_t n = 0;
  for (const SaturationCount& s : saturations_) n += s.total();
  return n;
}

}  // namespace mimic
