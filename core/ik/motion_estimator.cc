#include "core/ik/motion_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mimic {
namespace {

// Weight of the newest frame in the running average of the RMS residual.
constexpr double kRmsAverageGain = 0.1;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

MotionEstimator::MotionEstimator(const KinematicModel& model, std::span<const BodyPoint> markers,
                                 const IkOptions& options)
    : model_(std::make_unique<const KinematicModel>(model)), options_(options) {
  options_.Validate(static_cast<int>(markers.size()));
  const std::vector<ThreeAxisJoint> three_axis = FindThreeAxisJoints(*model_);
  residual_ = std::make_unique<MarkerResidual>(*model_, markers, options_.marker_weights, options_.bounds,
                                               static_cast<int>(three_axis.size()));
  solver_ = MakeFrameSolver(*residual_, options_);
  initializer_ = std::make_unique<PoseInitializer>(*residual_);
  continuity_ = std::make_unique<ContinuityPrior>(*residual_, three_axis, options_.singularity_damping,
                                                  options_.singularity_conditioning);
  flips_ = std::make_unique<FlipDetector>(*model_, markers, options_.flips);

  const int m = residual_->num_markers();
  const int nu = residual_->num_unknowns();
  used_.assign(m, 0);
  y_world_ = Eigen::Matrix3Xd::Zero(3, m);
  x_.assign(nu, 0.0);
  x_previous_.assign(nu, 0.0);
  x_before_.assign(nu, 0.0);
  x_warm_.assign(nu, 0.0);
  x_default_.assign(nu, 0.0);
  x_reference_.assign(nu, 0.0);
  errors_.assign(m, 0.0);
  y_raw_ = Eigen::Matrix3Xd::Constant(3, m, kNaN);
  p_model_1_ = Eigen::Matrix3Xd::Zero(3, m);
  p_model_2_ = Eigen::Matrix3Xd::Zero(3, m);
  result_.theta.setZero(model_->num_joints());
}

void MotionEstimator::Reset() {
  has_estimate_ = false;
  force_init_ = false;
  history_ = 0;
  raw_frame_ = std::numeric_limits<std::int64_t>::min();
  rms_average_ = 0.0;
  stats_ = IkStats{};
  flips_->Reset();
  continuity_->Reset();
}

const IkResult& MotionEstimator::Estimate(const IkFrameInfo& info,
                                          const Eigen::Ref<const Eigen::Matrix3Xd>& p_world_markers,
                                          std::span<const double> strobe_offsets) {
  const auto start = std::chrono::steady_clock::now();
  const int m = residual_->num_markers();
  if (p_world_markers.cols() != m) {
    throw std::invalid_argument("MotionEstimator::Estimate: " + std::to_string(p_world_markers.cols()) +
                                " marker columns for a marker set of " + std::to_string(m));
  }
  if (!strobe_offsets.empty() && static_cast<int>(strobe_offsets.size()) != m) {
    throw std::invalid_argument("MotionEstimator::Estimate: " + std::to_string(strobe_offsets.size()) +
                                " strobe offsets for a marker set of " + std::to_string(m));
  }
  result_.source = info;
  result_.reinit_reason = IkReinitReason::kNone;
  result_.iterations = 0;
  result_.jumped = result_.flipped = 0;
  ++stats_.frames;

  // why the initialiser must run, if it must (the residual test comes after the warm solve)
  IkReinitReason reason = IkReinitReason::kNone;
  if (!has_estimate_ || force_init_) {
    reason = IkReinitReason::kFirstFrame;
  } else if (info.frame <= last_solved_frame_ || info.frame - last_solved_frame_ - 1 > options_.max_gap_frames) {
    reason = IkReinitReason::kGap;
  }

  // valid markers
  int num_used = 0, missing = 0, absurd = 0;
  for (int i = 0; i < m; ++i) {
    const auto c = p_world_markers.col(i);
    if (!c.allFinite()) {
      ++missing;
    } else if (c.cwiseAbs().maxCoeff() > options_.absurd_coordinate) {
      ++absurd;
    } else {
      y_world_.col(i) = c;
      used_[num_used++] = i;
    }
  }

  // strobe offsets: each measurement moved back to the frame instant along its marker's velocity,
  // measured over the last frame interval, or for a marker not seen in the previous frame the
  // model marker's velocity between the two previous solutions
  const bool follows = info.frame == raw_frame_ + 1 && info.time > raw_time_;
  if (options_.strobe_correction && !strobe_offsets.empty() && follows) {
    const double inv_dt = 1.0 / (info.time - raw_time_);
    const bool model_velocity = history_ == 2 && t_1_ > t_2_;
    for (int k = 0; k < num_used; ++k) {
      const int i = used_[k];
      if (std::isfinite(y_raw_(0, i))) {
        y_world_.col(i) -= strobe_offsets[i] * inv_dt * (y_world_.col(i) - y_raw_.col(i));
      } else if (model_velocity) {
        y_world_.col(i) -= strobe_offsets[i] / (t_1_ - t_2_) * (p_model_1_.col(i) - p_model_2_.col(i));
      }
    }
  }
  y_raw_.setConstant(kNaN);
  for (int k = 0; k < num_used; ++k) y_raw_.col(used_[k]) = p_world_markers.col(used_[k]);
  raw_frame_ = info.frame;
  raw_time_ = info.time;

  result_.markers_used = num_used;
  result_.markers_missing = missing;
  result_.markers_absurd = absurd;
  stats_.markers_missing += missing;
  stats_.markers_absurd += absurd;

  // too few markers: skip the frame, hold the previous estimate
  if (num_used < options_.min_markers) {
    result_.status = has_estimate_ ? IkStatus::kHeld : IkStatus::kFailed;
    ++(has_estimate_ ? stats_.held : stats_.failed);
    WritePose(x_previous_);
    result_.median_residual = result_.rms_residual = result_.max_residual = kNaN;
    result_.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result_;
  }

  // the frame's markers and the weak prior on joints no valid marker observes
  const std::span<const int> used(used_.data(), static_cast<size_t>(num_used));
  residual_->SetMarkers(used, y_world_);
  for (int e = 0; e < residual_->num_estimated(); ++e) {
    if (!residual_->observed(e)) {
      residual_->SetPrior(e, options_.prior_stiffness, has_estimate_ ? x_previous_[6 + e] : 0.0);
    }
  }
  // near a gimbal lock: the continuity prior toward the previous frame, its hold carried from the
  // previous accepted frame over the time since (none after a gap)
  if (has_estimate_) {
    const double dt = std::max(info.time - t_1_, 0.0);
    const double carry = (reason == IkReinitReason::kNone && options_.singularity_release_time > 0.0)
                             ? std::exp(-dt / options_.singularity_release_time)
                             : 0.0;
    continuity_->Apply(x_previous_.data(), carry);
  }
  const bool walk_prior = has_estimate_ && options_.continuity_step > 0.0 && rms_average_ > 0.0;
  // the previous estimate is not the previous frame's: a gap, or frames that failed since
  const bool after_gap = has_estimate_ && reason != IkReinitReason::kNone;
  if (walk_prior) {
    const double s = rms_average_ / options_.continuity_step;
    for (int e = 0; e < residual_->num_estimated(); ++e) {
      if (residual_->observed(e)) residual_->SetPrior(e, s, x_previous_[6 + e]);
    }
  }

  // warm start; a diverged or jumping solution calls for the initialiser
  double median = 0.0, max = 0.0, rms = 0.0;
  bool have_warm = false;
  double warm_cost = 0.0;
  if (reason == IkReinitReason::kNone) {
    x_ = x_previous_;
    if (options_.extrapolate_warm_start && history_ == 2 && t_1_ > t_2_) Extrapolate(info.time);
    const FrameSolveSummary s = solver_->Solve(x_.data());
    result_.iterations += s.iterations;
    rms = ResidualStatistics(x_, &median, &max);
    const bool jumped = rms > options_.residual_jump_floor && rms > options_.residual_jump_ratio * rms_average_;
    if (rms > options_.max_rms_residual || jumped) {
      reason = IkReinitReason::kResidual;
      x_warm_ = x_;
      warm_cost = s.final_cost;
      have_warm = true;
    }
  }

  // Section 6 initialiser, refined by the solver; keep the better of it and the warm solution
  bool reinitialised = false;
  if (reason != IkReinitReason::kNone) {
    result_.reinit_reason = reason;
    ++(reason == IkReinitReason::kFirstFrame ? stats_.reinit_first_frame
                                             : (reason == IkReinitReason::kGap ? stats_.reinit_gap
                                                                               : stats_.reinit_residual));
    // defaults: the previous root pose, previous angles for unobserved joints, 0 elsewhere
    for (int k = 0; k < 6; ++k) x_default_[k] = has_estimate_ ? x_previous_[k] : 0.0;
    for (int e = 0; e < residual_->num_estimated(); ++e) {
      x_default_[6 + e] = (has_estimate_ && !residual_->observed(e)) ? x_previous_[6 + e] : 0.0;
    }
    initializer_->Initialize(used, y_world_, x_default_.data(), has_estimate_, x_.data());
    // a locked joint's angles split nearest the previous frame (else nearest the defaults), and
    // held there by the continuity prior
    if (has_estimate_) {
      continuity_->NearestBranch(x_previous_.data(), x_.data());
    } else {
      continuity_->NearestBranch(x_default_.data(), x_.data());
      x_reference_ = x_;
      continuity_->Apply(x_reference_.data());
    }
    const FrameSolveSummary s = solver_->Solve(x_.data());
    result_.iterations += s.iterations;
    if (have_warm && warm_cost <= s.final_cost) {
      x_ = x_warm_;
    } else {
      reinitialised = true;
    }
    rms = ResidualStatistics(x_, &median, &max);
    // after a gap (or failed frames) the random-walk prior pulls toward the frame before it, which
    // the joints may have left while their markers were hidden: it has led the solve into its
    // basin, and the solve is taken again from there without it, so that those joints land where
    // the markers put them instead of creeping there over the next frames (a flip in all but
    // name). Kept when the markers fit it no worse.
    if (after_gap && walk_prior) {
      for (int e = 0; e < residual_->num_estimated(); ++e) {
        if (residual_->observed(e)) residual_->SetPrior(e, 0.0, 0.0);
      }
      x_warm_ = x_;
      const FrameSolveSummary free = solver_->Solve(x_warm_.data());
      result_.iterations += free.iterations;
      double free_median = 0.0, free_max = 0.0;
      const double free_rms = ResidualStatistics(x_warm_, &free_median, &free_max);
      if (free_rms <= rms) {
        x_ = x_warm_;
        rms = free_rms;
        median = free_median;
        max = free_max;
      }
    }
  }

  // wrap the rotation vector to |r| <= pi (the same rotation)
  const double angle = std::sqrt(x_[0] * x_[0] + x_[1] * x_[1] + x_[2] * x_[2]);
  if (angle > M_PI) {
    const double scale = 1.0 - 2.0 * M_PI / angle;
    for (int k = 0; k < 3; ++k) x_[k] *= scale;
  }

  result_.median_residual = median;
  result_.rms_residual = rms;
  result_.max_residual = max;
  if (rms > options_.max_rms_residual) {
    // still diverged: report it, output and keep the last accepted estimate, start afresh next frame
    WritePose(x_previous_);
    result_.status = IkStatus::kFailed;
    ++stats_.failed;
    force_init_ = true;
  } else {
    WritePose(x_);
    result_.status = reinitialised ? IkStatus::kReinitialised : IkStatus::kOk;
    ++(reinitialised ? stats_.reinitialised : stats_.ok);
    continuity_->Accept();
    const FlipVerdict verdict = flips_->Update(result_.theta, y_raw_);
    result_.jumped = verdict.jumped;
    result_.flipped = verdict.flipped;
    stats_.jumps += verdict.jumped != 0;
    if (verdict.flipped != 0) {
      ++stats_.flips;
      stats_.flips_reinitialised += reinitialised;
    }
    const bool continuous = has_estimate_ && !reinitialised && reason != IkReinitReason::kGap;
    rms_average_ = continuous ? (1.0 - kRmsAverageGain) * rms_average_ + kRmsAverageGain * rms : rms;
    x_before_ = x_previous_;
    x_previous_ = x_;
    has_estimate_ = true;
    force_init_ = false;
    last_solved_frame_ = info.frame;
    // model marker positions, for the strobe correction of markers not seen in the previous frame
    p_model_2_.swap(p_model_1_);
    t_2_ = t_1_;
    residual_->AllMarkerPositions(x_.data(), p_model_1_);
    t_1_ = info.time;
    history_ = continuous ? std::min(history_ + 1, 2) : 1;
  }
  result_.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result_;
}

void MotionEstimator::Extrapolate(double time) {
  // constant velocity from the two previous solved frames (x_before_ at t_2_, x_previous_ at t_1_)
  const double s = (time - t_1_) / (t_1_ - t_2_);
  for (size_t u = 3; u < x_.size(); ++u) x_[u] = x_previous_[u] + s * (x_previous_[u] - x_before_[u]);
  // root rotation on SO(3): R = (R_1 R_2^T)^s R_1, immune to the wrap of rotation vectors at pi
  const Eigen::Matrix3d R_1 = RotationFromVector(Eigen::Map<const Eigen::Vector3d>(x_previous_.data()));
  const Eigen::Matrix3d R_2 = RotationFromVector(Eigen::Map<const Eigen::Vector3d>(x_before_.data()));
  const Eigen::Vector3d step = s * VectorFromRotation(R_1 * R_2.transpose());
  const Eigen::Vector3d r = VectorFromRotation(RotationFromVector(step) * R_1);
  for (int k = 0; k < 3; ++k) x_[k] = r[k];
}

double MotionEstimator::ResidualStatistics(const std::vector<double>& x, double* median, double* max) {
  const int n = static_cast<int>(residual_->used().size());
  residual_->MarkerErrors(x.data(), errors_);
  double sum = 0.0;
  *max = 0.0;
  for (int k = 0; k < n; ++k) {
    sum += errors_[k] * errors_[k];
    *max = std::max(*max, errors_[k]);
  }
  // median by selection (n >= min_markers >= 3)
  const auto mid = errors_.begin() + n / 2;
  std::nth_element(errors_.begin(), mid, errors_.begin() + n);
  *median = (n % 2 == 1) ? *mid : 0.5 * (*mid + *std::max_element(errors_.begin(), mid));
  return std::sqrt(sum / n);
}

void MotionEstimator::WritePose(const std::vector<double>& x) {
  result_.r_world_B = Eigen::Vector3d(x[0], x[1], x[2]);
  result_.p_world_B = Eigen::Vector3d(x[3], x[4], x[5]);
  residual_->JointAngles(x.data(), result_.theta);
}

}  // namespace mimic
