#include "core/limits/joint_limiter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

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

constexpr double kMinPeriod = 1e-4;   // s; shorter sample spacings are taken as unknown
constexpr double kFeasibleSlack = 1e-9;  // relative slack of the exact-landing test
// Layer 1's penalties on a planned state beyond a limit, relative to the tracking error of one step
// (both in rad^2): stiff enough that the plan respects the limits to a small fraction of the
// tracking error, loose enough to keep the problem well conditioned. Layer 2 enforces the limits
// exactly in any case.
constexpr double kLimitPenalty = 1e3;
constexpr double kPlanTolerance = 1e-3;  // of the acceleration limit: the plan has settled


// H (lower triangle) += k w w^T.
void AddLowerOuter(double k, const Eigen::Matrix<double, JointLimiter::kMaxBlocks, 1>& w,
                   Eigen::Matrix<double, JointLimiter::kMaxBlocks, JointLimiter::kMaxBlocks>& H) {
  for (int c = 0; c < JointLimiter::kMaxBlocks; ++c) {
    const double kc = k * w[c];
    for (int r = c; r < JointLimiter::kMaxBlocks; ++r) H(r, c) += kc * w[r];
  }
}

// H = L L^T over the first nb rows and columns (H's lower triangle read; L's upper part left as it
// is): false when a pivot is not positive (rounding), then L is of no use. Unrolled over the plan's
// blocks only: Eigen's LLT of a fixed 8 x 8 goes through its dynamic-size kernels.
bool CholeskyLower(const Eigen::Matrix<double, JointLimiter::kMaxBlocks, JointLimiter::kMaxBlocks>& H, int nb,
                   Eigen::Matrix<double, JointLimiter::kMaxBlocks, JointLimiter::kMaxBlocks>& L) {
  for (int c = 0; c < nb; ++c) {
    double d = H(c, c);
    for (int k = 0; k < c; ++k) d -= L(c, k) * L(c, k);
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d), inv = 1.0 / l;
    L(c, c) = l;
    for (int r = c + 1; r < nb; ++r) {
      double s = H(r, c);
      for (int k = 0; k < c; ++k) s -= L(r, k) * L(c, k);
      L(r, c) = s * inv;
    }
  }
  return true;
}

// x = (L L^T)^-1 b over the first nb entries (forward, then back substitution); zero beyond them.
void CholeskySolve(const Eigen::Matrix<double, JointLimiter::kMaxBlocks, JointLimiter::kMaxBlocks>& L, int nb,
                   const Eigen::Matrix<double, JointLimiter::kMaxBlocks, 1>& b,
                   Eigen::Matrix<double, JointLimiter::kMaxBlocks, 1>& x) {
  x.setZero();
  for (int r = 0; r < nb; ++r) {
    double s = b[r];
    for (int k = 0; k < r; ++k) s -= L(r, k) * x[k];
    x[r] = s / L(r, r);
  }
  for (int r = nb - 1; r >= 0; --r) {
    double s = x[r];
    for (int k = r + 1; k < nb; ++k) s -= L(k, r) * x[k];
    x[r] = s / L(r, r);
  }
}

}  // namespace

void JointLimiterConfig::Validate() const {
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("JointLimiterConfig.") + field + ": " + what);
  };
  check(std::isfinite(timeout) && timeout > 0.0 && timeout <= 10.0, "timeout", "expected (0, 10] s");
  check(std::isfinite(hold_period) && hold_period > 0.0 && hold_period <= 1.0, "hold_period", "expected (0, 1] s");
  check(std::isfinite(nominal_period) && nominal_period >= kMinPeriod && nominal_period <= timeout, "nominal_period",
        "expected [1e-4 s, timeout]");
  check(std::isfinite(preview) && preview >= 0.0 && preview <= 1.0, "preview", "expected [0, 1] s");
  check(std::isfinite(horizon) && horizon >= 0.0 && horizon <= 1.0, "horizon", "expected [0, 1] s");
  check(std::isfinite(prediction_window) && prediction_window >= 0.0 && prediction_window <= 0.5,
        "prediction_window", "expected [0, 0.5] s");
  check(std::isfinite(prediction_span) && prediction_span >= 0.0 && prediction_span <= 1.0, "prediction_span",
        "expected [0, 1] s");
  check(max_buffered >= 16 && max_buffered <= 65536, "max_buffered", "expected [16, 65536] targets");
  check(plan_iterations >= 0 && plan_iterations <= 16, "plan_iterations", "expected [0, 16] (0: by the mode)");
}

JointLimiter::JointLimiter(const KinematicModel& db, const JointLimiterConfig& config)
    : config_(config), nominal_period_(config.nominal_period) {
  config_.Validate();
  newton_iterations_ = config_.plan_iterations > 0 ? config_.plan_iterations
                       : config_.preview > 0.0     ? kPreviewIterations
                                                   : kLiveIterations;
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
  q_before_.assign(n, 0.0);
  v_before_.assign(n, 0.0);
  ring_.assign(static_cast<size_t>(config_.max_buffered) * n, 0.0);
  ring_dt_.assign(static_cast<size_t>(config_.max_buffered), 0.0);
  saturations_.assign(n, {});
  warm_.assign(n, PlanVector::Zero());
  factors_.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) q_[j] = q_before_[j] = std::clamp(0.0, lower_[j], upper_[j]);

  // the prediction's fit: x(tau) ~ c0 + c1 tau + c2 tau^2 / 2 over the newest fit_n_ samples at unit
  // spacing (tau = 0, -1, ...), least squares; row 1 and 2 of the pseudo-inverse give c1 and c2
  fit_n_ = static_cast<int>(std::lround(config_.prediction_window / config_.nominal_period)) + 1;
  fit_n_ = std::clamp(fit_n_, 3, kMaxFit);
  if (config_.prediction_window <= 0.0) fit_n_ = 0;
  if (fit_n_ > 0) {
    Eigen::MatrixXd V(fit_n_, 3);
    for (int p = 0; p < fit_n_; ++p) {
      const double tau = -p;
      V(p, 0) = 1.0;
      V(p, 1) = tau;
      V(p, 2) = 0.5 * tau * tau;
    }
    const Eigen::MatrixXd P = (V.transpose() * V).ldlt().solve(V.transpose());
    for (int p = 0; p < fit_n_; ++p) {
      fit_vel_[p] = P(1, p);
      fit_acc_[p] = P(2, p);
    }
  }
}

void JointLimiter::Reset(std::span<const double> q) {
  if (static_cast<int>(q.size()) != num_joints()) {
    throw std::invalid_argument("JointLimiter::Reset: expected " + std::to_string(num_joints()) + " angles, got " +
                                std::to_string(q.size()));
  }
  for (int j = 0; j < num_joints(); ++j) {
    q_[j] = std::isfinite(q[j]) ? std::clamp(q[j], lower_[j], upper_[j]) : std::clamp(0.0, lower_[j], upper_[j]);
    v_[j] = 0.0;
    q_before_[j] = q_[j];
    v_before_[j] = 0.0;
    warm_[j].setZero();
  }
  in_run_ = false;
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
  // within a run, samples must come in order (a stale or repeated sample would move DB backwards)
  if (in_run_ && sample_ns <= last_sample_ns_) {
    ++out_of_order_;
    return false;
  }
  // the motion's step: the spacing of consecutive samples, unless the stream was interrupted
  double dt = nominal_period_;
  if (in_run_) {
    const double spacing = static_cast<double>(sample_ns - last_sample_ns_) * 1e-9;
    if (spacing > config_.timeout) {
      in_run_ = false;  // a gap: a new run from the current command
    } else if (spacing >= kMinPeriod) {
      dt = spacing;
      nominal_period_ = spacing;
    }
  }
  if (!in_run_) {
    in_run_ = true;
    taken_ = 0;
    lag_fixed_ = false;
    lag_targets_ = 0;
    run_start_ns_ = sample_ns;
  }
  for (int j = 0; j < num_joints(); ++j) {
    Buffered(taken_, j) = rule_[j] == NonMocapRule::kFromPose ? target[j] : 0.0;
  }
  ring_dt_[Slot(taken_)] = dt;
  ++taken_;
  last_sample_ns_ = sample_ns;
  last_target_now_ns_ = now_ns;
  holding_ = false;

  // the run's preview in targets: fixed once the newest target is `preview` after the first (to the
  // nearest target), or when the buffer is as full as prediction allows
  if (!lag_fixed_) {
    const double span = static_cast<double>(sample_ns - run_start_ns_) * 1e-9;
    const int room = config_.max_buffered - kMaxFit - 2;
    if (config_.preview <= 0.0 || span >= config_.preview - 0.5 * dt || taken_ - 1 >= room) {
      lag_fixed_ = true;
      lag_targets_ = static_cast<int>(taken_ - 1);
    }
  }
  command_ready_ = lag_fixed_;
  if (!command_ready_) return true;
  const int64_t index = taken_ - 1 - lag_targets_;
  Step(index, ring_dt_[Slot(index)]);
  last_output_now_ns_ = now_ns;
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
    in_run_ = false;
  } else if (now_ns - last_output_now_ns_ < static_cast<int64_t>(config_.hold_period * 1e9)) {
    return false;
  }
  std::copy(q_.begin(), q_.end(), q_before_.begin());
  std::fill(v_.begin(), v_.end(), 0.0);
  std::fill(v_before_.begin(), v_before_.end(), 0.0);
  for (auto& w : warm_) w.setZero();
  period_ = config_.hold_period;
  saturated_mask_ = 0;
  last_output_now_ns_ = now_ns;
  return true;
}

void JointLimiter::Prepare(double dt, int steps) {
  plan_dt_ = dt;
  plan_steps_ = steps;
  // blocks of 1, 1, 2, 2, 4, 4, ... steps; the last one runs to the end of the horizon
  int b = 0, len = 1, in_block = 0, size_index = 0;
  for (int i = 0; i < steps; ++i) {
    block_of_[i] = b;
    if (++in_block == len && b + 1 < kMaxBlocks) {
      ++b;
      in_block = 0;
      if (++size_index % 2 == 0) len *= 2;
    }
  }
  plan_blocks_ = block_of_[steps - 1] + 1;
  // v_i = v + dt sum_{l <= i} u_blk(l);  q_i = q + dt sum_{l <= i} v_l  (the command's own rule)
  // (columns from plan_blocks_ on: zero)
  for (int i = 0; i < steps; ++i) {
    for (int c = 0; c < kMaxBlocks; ++c) {
      F_[i][c] = (i > 0 ? F_[i - 1][c] : 0.0) + (block_of_[i] == c ? dt : 0.0);
      G_[i][c] = (i > 0 ? G_[i - 1][c] : 0.0) + dt * F_[i][c];
    }
  }
  // the steps at which the plan is scored: every step at first, then sparser (each weighs for the
  // steps up to the next one), as the blocks are
  plan_points_ = 0;
  for (int i = 0; i < steps;) {
    const int gap = i < 4 ? 1 : i < 12 ? 2 : 4;
    point_[plan_points_] = i;
    weight_[plan_points_] = std::min(gap, steps - i);
    ++plan_points_;
    i += gap;
  }
  double largest = 0.0;
  H0_.setIdentity();  // the blocks beyond plan_blocks_: decoupled, a zero step
  for (int r = 0; r < plan_blocks_; ++r) {
    for (int c = 0; c < plan_blocks_; ++c) {
      double s = 0.0;
      for (int m = 0; m < plan_points_; ++m) s += weight_[m] * G_[point_[m]][r] * G_[point_[m]][c];
      H0_(r, c) = s;
    }
    largest = std::max(largest, H0_(r, r));
  }
  for (int r = 0; r < plan_blocks_; ++r) H0_(r, r) += 1e-9 * largest;
  for (PlanFactor& f : factors_) f.valid = false;  // of the matrices before
}

void JointLimiter::Predict(int j, int64_t index, int steps, double dt) {
  const int64_t newest = taken_ - 1;
  // the recent past's velocity and acceleration (rad/s, rad/s^2) at the newest target
  double vel = 0.0, acc = 0.0;
  if (fit_n_ > 0 && taken_ >= fit_n_) {
    for (int p = 0; p < fit_n_; ++p) {
      const double s = Buffered(newest - p, j);
      vel += fit_vel_[p] * s;
      acc += fit_acc_[p] * s;
    }
    vel /= dt;
    acc /= dt * dt;
  }
  const double x_newest = Buffered(newest, j);
  const double span = config_.prediction_span;
  for (int i = 0; i < steps; ++i) {
    const int64_t k = index + i;
    if (k <= newest) {
      x_[i] = Buffered(k, j);
      continue;
    }
    const double tau = static_cast<double>(k - newest) * dt;
    if (tau <= span) {
      x_[i] = x_newest + vel * tau + 0.5 * acc * tau * tau;
    } else {
      x_[i] = x_newest + vel * span + 0.5 * acc * span * span + (vel + acc * span) * (tau - span);
    }
  }
}

double JointLimiter::Track(int j, int64_t index, double dt, bool& planned) {
  const double lo = lower_[j], hi = upper_[j], vmax = vmax_[j], amax = amax_[j];
  const double q = q_[j], v = v_[j];
  planned = false;
  // the horizon in steps; a spacing within the plan's tolerance of the last plan's keeps its steps
  // (at 120 Hz, horizon / dt is 30 to rounding and a stamp's jitter would flip it between 30 and 31,
  // each flip rebuilding the plan matrices and every joint's factorisation)
  const int steps = plan_steps_ > 0 && std::abs(dt - plan_dt_) <= 1e-3 * dt
                        ? plan_steps_
                        : std::min(kMaxSteps, static_cast<int>(std::ceil(config_.horizon / dt - 1e-9)));
  if (steps <= 0) return (std::clamp(Buffered(index, j), lo, hi) - q) / dt;
  // a joint held at 0 (the non-mocap rule): its targets, known and predicted, are all 0
  if (rule_[j] == NonMocapRule::kZero) {
    std::fill_n(x_.begin(), steps, 0.0);
  } else {
    Predict(j, index, steps, dt);
  }

  // the performer's motion over the horizon, clamped into the position limits and continued from
  // the command: within DB's velocity and acceleration limits? Then it is the nearest DB can be.
  {
    bool feasible = true;
    double y_prev = q, vel_prev = v;
    for (int i = 0; i < steps && feasible; ++i) {
      const double y = std::clamp(x_[i], lo, hi);
      const double vel = (y - y_prev) / dt;
      feasible = std::abs(vel) <= vmax * (1.0 + kFeasibleSlack) &&
                 (amax <= 0.0 || std::abs(vel - vel_prev) <= amax * dt * (1.0 + kFeasibleSlack));
      y_prev = y;
      vel_prev = vel;
    }
    if (feasible) return (std::clamp(x_[0], lo, hi) - q) / dt;
  }

  // no: the plan nearest the performer (file comment, layer 1)
  planned = true;
  if (std::abs(dt - plan_dt_) > 1e-3 * dt || steps != plan_steps_) Prepare(dt, steps);
  const int nb = plan_blocks_;
  const double ubound = amax > 0.0 ? amax : 1e9;
  const double mu_q = kLimitPenalty, mu_v = kLimitPenalty * dt * dt;
  // fixed-size algebra over kMaxBlocks: the blocks beyond nb have zero sensitivities (G_, F_), an
  // identity in H0_ and a zero plan, so they add exact zeros and solve to a zero step
  PlanVector& u = warm_[j];
  for (int c = 0; c < kMaxBlocks; ++c) u[c] = c < nb ? std::clamp(u[c], -ubound, ubound) : 0.0;
  const int np = plan_points_;
  // the scored states of a plan w (position and velocity at each point: affine in w)
  std::array<double, kMaxSteps> qu, vu, dq, dv, qt, vt;
  auto states = [&](const PlanVector& w, std::array<double, kMaxSteps>& qs, std::array<double, kMaxSteps>& vs) {
    for (int m = 0; m < np; ++m) {
      const int i = point_[m];
      qs[m] = q + (i + 1) * dt * v + G_[i].dot(w);
      vs[m] = v + F_[i].dot(w);
    }
  };
  // the cost (rad^2) of those states: the tracking error and the penalties of the states beyond a
  // limit (a piecewise quadratic, convex in w)
  // (and which of them are beyond a limit, bit m: point m, into pattern_q / pattern_v)
  auto cost_of = [&](const std::array<double, kMaxSteps>& qs, const std::array<double, kMaxSteps>& vs,
                     uint32_t& pattern_q, uint32_t& pattern_v) {
    double cost = 0.0;
    pattern_q = pattern_v = 0;
    for (int m = 0; m < np; ++m) {
      const double e = qs[m] - x_[point_[m]];
      const double over_q = qs[m] > hi ? qs[m] - hi : qs[m] < lo ? qs[m] - lo : 0.0;
      const double over_v = vs[m] > vmax ? vs[m] - vmax : vs[m] < -vmax ? vs[m] + vmax : 0.0;
      cost += 0.5 * weight_[m] * (e * e + mu_q * over_q * over_q + mu_v * over_v * over_v);
      if (over_q != 0.0) pattern_q |= 1u << m;
      if (over_v != 0.0) pattern_v |= 1u << m;
    }
    return cost;
  };
  // its gradient in w, and which scored states are beyond a limit (bit m: point m): with the blocks
  // held at their bounds, that pattern alone makes the Gauss-Newton Hessian
  PlanVector g, delta, trial;
  uint32_t beyond_q = 0, beyond_v = 0;
  auto gradient = [&](const std::array<double, kMaxSteps>& qs, const std::array<double, kMaxSteps>& vs) {
    g.setZero();
    beyond_q = beyond_v = 0;
    for (int m = 0; m < np; ++m) {
      const int i = point_[m];
      const double wm = weight_[m];
      const double e = qs[m] - x_[i];
      const double over_q = qs[m] > hi ? qs[m] - hi : qs[m] < lo ? qs[m] - lo : 0.0;
      const double over_v = vs[m] > vmax ? vs[m] - vmax : vs[m] < -vmax ? vs[m] + vmax : 0.0;
      g += (wm * (e + mu_q * over_q)) * G_[i] + (wm * mu_v * over_v) * F_[i];
      if (over_q != 0.0) beyond_q |= 1u << m;
      if (over_v != 0.0) beyond_v |= 1u << m;
    }
  };
  // projected Newton with backtracking: every accepted step lowers the cost
  states(u, qu, vu);
  uint32_t trial_q = 0, trial_v = 0;
  double cost = cost_of(qu, vu, trial_q, trial_v);
  gradient(qu, vu);
  for (int it = 0; it < newton_iterations_; ++it) {
    ++plan_iterations_;
    // the acceleration bounds: a block at its bound whose gradient pushes outwards stays there
    uint32_t fixed = 0;
    for (int c = 0; c < nb; ++c) {
      if ((u[c] >= ubound && g[c] < 0.0) || (u[c] <= -ubound && g[c] > 0.0)) {
        g[c] = 0.0;
        fixed |= 1u << c;
      }
    }
    // the Hessian (lower triangle: the factorisation reads no more): H0_, the penalties of the
    // states beyond a limit, the held blocks decoupled. It is positive definite (H0_ is, the rest
    // adds squares): Cholesky, and pivoting LDL^T should rounding say otherwise. The joint's last
    // factorisation is used again when the pattern is the same (the same matrix)
    PlanFactor& f = factors_[j];
    if (!(f.valid && f.beyond_q == beyond_q && f.beyond_v == beyond_v && f.fixed == fixed && f.mu_v == mu_v)) {
      PlanMatrix H = H0_;
      for (int m = 0; m < np; ++m) {
        if (beyond_q & (1u << m)) AddLowerOuter(weight_[m] * mu_q, G_[point_[m]], H);
        if (beyond_v & (1u << m)) AddLowerOuter(weight_[m] * mu_v, F_[point_[m]], H);
      }
      for (int c = 0; c < nb; ++c) {
        if (!(fixed & (1u << c))) continue;
        H.row(c).setZero();
        H.col(c).setZero();
        H(c, c) = 1.0;
      }
      f.valid = CholeskyLower(H, nb, f.L);
      f.beyond_q = beyond_q;
      f.beyond_v = beyond_v;
      f.fixed = fixed;
      f.mu_v = mu_v;
      if (!f.valid) f.ldlt.compute(H.selfadjointView<Eigen::Lower>());
    }
    if (f.valid) {
      CholeskySolve(f.L, nb, -g, delta);
    } else {
      delta = f.ldlt.solve(-g);
    }
    // along the step the states move by (dq, dv) per unit, as long as no block meets its bound
    for (int m = 0; m < np; ++m) {
      dq[m] = G_[point_[m]].dot(delta);
      dv[m] = F_[point_[m]].dot(delta);
    }
    double alpha = 1.0, trial_cost = cost;
    bool accepted = false, exact = false;
    for (int halving = 0; halving < 6 && !accepted; ++halving, alpha *= 0.5) {
      bool clamped = false;
      for (int c = 0; c < kMaxBlocks; ++c) {
        const double t = u[c] + alpha * delta[c];
        trial[c] = std::clamp(t, -ubound, ubound);
        clamped = clamped || trial[c] != t;
      }
      if (clamped) {
        states(trial, qt, vt);
      } else {
        for (int m = 0; m < np; ++m) {
          qt[m] = qu[m] + alpha * dq[m];
          vt[m] = vu[m] + alpha * dv[m];
        }
      }
      trial_cost = cost_of(qt, vt, trial_q, trial_v);
      accepted = trial_cost < cost;
      exact = accepted && halving == 0 && !clamped;
    }
    if (!accepted) break;
    double change = 0.0;
    for (int c = 0; c < nb; ++c) change = std::max(change, std::abs(trial[c] - u[c]));
    u = trial;
    const double previous = cost;
    cost = trial_cost;
    // settled, or the budget spent: the derivatives at u are not needed
    if (change <= kPlanTolerance * ubound || previous - cost <= 1e-9 * previous || it + 1 == newton_iterations_) break;
    // a full step within the bounds, onto a point whose states are beyond the same limits as the
    // step's Hessian assumed: the cost is that one quadratic there (its Hessian exact), the step
    // went to its minimum, and with no block held at a bound that is the plan's optimum (convex)
    if (exact && fixed == 0 && trial_q == f.beyond_q && trial_v == f.beyond_v) break;
    qu = qt;
    vu = vt;
    gradient(qu, vu);
  }
  const double vd = v + u[0] * dt;
  // the next step's first guess: the plan moved on by its first (one-step) block
  for (int c = 0; c + 1 < nb; ++c) u[c] = u[c + 1];
  return vd;
}

void JointLimiter::Step(int64_t index, double dt) {
  saturated_mask_ = 0;
  period_ = dt;
  step_dt_ = dt;
  std::copy(q_.begin(), q_.end(), q_before_.begin());
  std::copy(v_.begin(), v_.end(), v_before_.begin());
  bool any_planned = false;
  for (int j = 0; j < num_joints(); ++j) {
    const double lo = lower_[j], hi = upper_[j], vmax = vmax_[j], amax = amax_[j];
    const double q = q_[j], v = v_[j];
    bool pos_sat = false, vel_sat = false, acc_sat = false;

    // the target inside the position limits
    const double raw = Buffered(index, j);
    const double x = std::clamp(raw, lo, hi);
    pos_sat = x != raw;
    // the target's own velocity, from the previous target of the run (0 when unknown)
    const double xd =
        index > 0 ? std::clamp((x - std::clamp(Buffered(index - 1, j), lo, hi)) / dt, -vmax, vmax) : 0.0;

    // layer 1: the wanted velocity
    bool planned = false;
    double vd = Track(j, index, dt, planned);
    any_planned = any_planned || planned;

    // layer 2: no faster towards the target than DB can brake to the target's velocity before
    // reaching it, nor than it can brake to rest before a position limit
    const double e = x - q;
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
    // velocity limit, then acceleration limit
    if (std::abs(vd) >= vmax) {
      vel_sat = true;
      vd = std::copysign(vmax, vd);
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
    // integrate; the position limits are hard whatever the rounding
    double qn = q + vd * dt;
    if (qn > hi || qn < lo) {
      qn = std::clamp(qn, lo, hi);
      vd = (qn - q) / dt;
      pos_sat = true;
    }
    q_[j] = qn;
    v_[j] = vd;
    if (planned && !pos_sat && !vel_sat) acc_sat = true;  // anticipation

    SaturationCount& s = saturations_[j];
    s.position += pos_sat;
    s.velocity += vel_sat;
    s.acceleration += acc_sat;
    if (pos_sat || vel_sat || acc_sat) saturated_mask_ |= 1u << j;
  }
  planned_steps_ += any_planned;
}

void JointLimiter::BrakeJoints(uint32_t mask) {
  const double dt = step_dt_ > 0.0 ? step_dt_ : nominal_period_;
  for (int j = 0; j < num_joints(); ++j) {
    if (!(mask & (1u << j))) continue;
    const double v0 = v_before_[j];
    const double dv = amax_[j] > 0.0 ? amax_[j] * dt : INFINITY;
    double vb = std::abs(v0) <= dv ? 0.0 : v0 - std::copysign(dv, v0);
    const double qb = std::clamp(q_before_[j] + vb * dt, lower_[j], upper_[j]);
    vb = (qb - q_before_[j]) / dt;
    q_[j] = qb;
    v_[j] = vb;
    warm_[j].setZero();
    saturated_mask_ |= 1u << j;
  }
}

void JointLimiter::BrakedPosture(std::span<double> q) const {
  const double dt = step_dt_ > 0.0 ? step_dt_ : nominal_period_;
  for (int j = 0; j < num_joints(); ++j) {
    const double v0 = v_before_[j];
    const double dv = amax_[j] > 0.0 ? amax_[j] * dt : INFINITY;
    const double vb = std::abs(v0) <= dv ? 0.0 : v0 - std::copysign(dv, v0);
    q[j] = std::clamp(q_before_[j] + vb * dt, lower_[j], upper_[j]);
  }
}

void JointLimiter::StopPosture(std::span<double> q) const {
  for (int j = 0; j < num_joints(); ++j) {
    const double a = amax_[j];
    const double d = a > 0.0 ? v_[j] * std::abs(v_[j]) / (2.0 * a) : 0.0;
    q[j] = std::clamp(q_[j] + d, lower_[j], upper_[j]);
  }
}

uint64_t JointLimiter::total_saturations() const {
  uint64_t n = 0;
  for (const SaturationCount& s : saturations_) n += s.total();
  return n;
}

}  // namespace mimic
