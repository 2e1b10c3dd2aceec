#include "sim/planning/clip_concat.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <Eigen/Geometry>

namespace mimic {
namespace {

// Times this close (s) are the same instant: CSV times have 6 decimals (mimic-synth, this writer),
// so a frame of a 120 Hz clip is up to 0.5 us off its grid point.
constexpr double kTimeSnap = 2e-6;

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f s", s);
  return buf;
}

Eigen::Quaterniond FromRotationVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-15) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle));
}

Eigen::Vector3d ToRotationVector(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q.normalized());
  return aa.angle() * aa.axis();
}

Eigen::Vector3d Slerp(const Eigen::Vector3d& r0, const Eigen::Vector3d& r1, double u) {
  return ToRotationVector(FromRotationVector(r0).slerp(u, FromRotationVector(r1)));
}

// Whole frame periods that cover `span` seconds.
long Periods(double span, double rate) { return std::max(0L, static_cast<long>(std::ceil((span - kTimeSnap) * rate))); }

// One posture sample of the output.
struct Sample {
  Eigen::Vector3d r, d;
  Eigen::VectorXd theta;
};

// A part of the output timeline: a clip, or a transition (with its pauses).
struct Part {
  long first_period = 0;  // output period the part starts at
  long periods = 0;       // its length in periods
  const JointClip* clip = nullptr;
  // transition: the motion, its pause, and the root poses it moves between
  JointTrajectory trajectory;
  double pause = 0.0;
  Eigen::Vector3d r0, d0, r1, d1;
};

// The clip's posture at local time tau (s from its first frame), holding its last frame after it;
// a frame within kTimeSnap of the instant is taken as it is.
void SampleClip(const JointClip& c, double tau, Sample& out) {
  const double t = c.time.front() + tau;
  auto frame = [&](size_t f) {
    out.r = c.r[f];
    out.d = c.d[f];
    out.theta = c.theta[f];
  };
  const size_t last = c.time.size() - 1;
  if (t >= c.time.back() - kTimeSnap) return frame(last);
  if (t <= c.time.front() + kTimeSnap) return frame(0);
  const size_t i = std::upper_bound(c.time.begin(), c.time.end(), t) - c.time.begin();  // time[i-1] <= t < time[i]
  if (t - c.time[i - 1] < kTimeSnap) return frame(i - 1);
  if (c.time[i] - t < kTimeSnap) return frame(i);
  const double u = (t - c.time[i - 1]) / (c.time[i] - c.time[i - 1]);
  out.theta = c.theta[i - 1] + u * (c.theta[i] - c.theta[i - 1]);
  out.d = c.d[i - 1] + u * (c.d[i] - c.d[i - 1]);
  out.r = Slerp(c.r[i - 1], c.r[i], u);
}

void SampleTransition(const Part& p, double tau, Sample& out) {
  p.trajectory.Sample(tau - p.pause, out.theta);
  const double total = p.trajectory.duration() + 2 * p.pause;
  const double u = total > 0.0 ? std::clamp(tau / total, 0.0, 1.0) : 1.0;
  out.d = p.d0 + u * (p.d1 - p.d0);
  out.r = Slerp(p.r0, p.r1, u);
}

}  // namespace

void ConcatOptions::Validate() const {
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    throw std::invalid_argument("ConcatOptions.rate_hz must be >= 0 Hz (0: the first clip's rate)");
  if (!(pause >= 0.0) || !std::isfinite(pause)) throw std::invalid_argument("ConcatOptions.pause must be >= 0 s");
}

ConcatResult ConcatenateClips(const std::vector<NamedClip>& clips_in, TransitionPlanner& planner,
                              const ConcatOptions& options) {
  options.Validate();
  if (clips_in.empty()) throw ConcatError("no clips to join");
  const int nj = planner.num_joints();
  ConcatResult result;

  // the clips, clamped when asked
  std::vector<NamedClip> clips = clips_in;
  for (NamedClip& c : clips) {
    if (c.clip.num_frames() == 0) throw ConcatError(c.name + ": no frames");
    for (const Eigen::VectorXd& q : c.clip.theta)
      if (q.size() != nj)
        throw ConcatError(c.name + ": " + std::to_string(q.size()) + " joint angles per frame, expected " +
                          std::to_string(nj));
    if (!options.clamp_to_limits) continue;
    for (Eigen::VectorXd& q : c.clip.theta) {
      const Eigen::VectorXd clamped = q.cwiseMax(planner.lower_limit()).cwiseMin(planner.upper_limit());
      result.clamped_values += static_cast<int>((clamped.array() != q.array()).count());
      q = clamped;
    }
  }

  // the output rate
  double rate = options.rate_hz;
  for (size_t i = 0; rate == 0.0 && i < clips.size(); ++i) rate = clips[i].clip.rate_hz();
  if (!(rate > 0.0)) throw ConcatError("no clip has two frames to take a frame rate from: give the output rate");
  result.rate_hz = rate;

  // the timeline: clips and the transitions between them, each a whole number of periods
  std::vector<std::unique_ptr<Part>> parts;
  long period = 0;
  auto add_transition = [&](const Eigen::VectorXd& q0, const Eigen::Vector3d& r0, const Eigen::Vector3d& d0,
                            const std::string& from, const Eigen::VectorXd& q1, const Eigen::Vector3d& r1,
                            const Eigen::Vector3d& d1, const std::string& to) {
    const PlanResult plan = planner.Plan(q0, q1);
    if (!plan.ok())
      throw ConcatError("transition " + std::to_string(result.transitions.size() + 1) + " from " + from + " to " + to +
                        ": " + plan.message);
    auto part = std::make_unique<Part>();
    part->trajectory = plan.trajectory;
    part->pause = options.pause;
    part->r0 = r0;
    part->d0 = d0;
    part->r1 = r1;
    part->d1 = d1;
    part->first_period = period;
    part->periods = Periods(plan.trajectory.duration() + 2 * options.pause, rate);
    TransitionReport report;
    report.from = from;
    report.to = to;
    report.start = period / rate;
    report.duration = plan.trajectory.duration();
    report.waypoints = static_cast<int>(plan.trajectory.waypoints().size());
    report.direct = plan.direct;
    report.planning_seconds = plan.total_seconds;
    result.transitions.push_back(report);
    period += part->periods;
    parts.push_back(std::move(part));
  };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nj);
  for (size_t i = 0; i < clips.size(); ++i) {
    const JointClip& c = clips[i].clip;
    if (i == 0 && options.from_zero)
      add_transition(zero, c.r.front(), c.d.front(), "the zero posture", c.theta.front(), c.r.front(), c.d.front(),
                     clips[i].name + " (first frame)");
    if (i > 0) {
      const JointClip& prev = clips[i - 1].clip;
      add_transition(prev.theta.back(), prev.r.back(), prev.d.back(),
                     clips[i - 1].name + " (last frame, " + Seconds(prev.time.back()) + ")", c.theta.front(),
                     c.r.front(), c.d.front(), clips[i].name + " (first frame, " + Seconds(c.time.front()) + ")");
    }
    auto part = std::make_unique<Part>();
    part->clip = &c;
    part->first_period = period;
    part->periods = Periods(c.duration(), rate);
    period += part->periods;
    parts.push_back(std::move(part));
  }
  if (options.to_zero) {
    const JointClip& last = clips.back().clip;
    add_transition(last.theta.back(), last.r.back(), last.d.back(), clips.back().name + " (last frame)", zero,
                   last.r.back(), last.d.back(), "the zero posture");
  }

  // sample the timeline on its grid: each grid point belongs to the latest part starting at or before it
  JointClip& out = result.clip;
  Sample s;
  s.theta.resize(nj);
  size_t p = 0;
  for (long k = 0; k <= period; ++k) {
    while (p + 1 < parts.size() && parts[p + 1]->first_period <= k) ++p;
    const Part& part = *parts[p];
    const double tau = (k - part.first_period) / rate;
    if (part.clip)
      SampleClip(*part.clip, tau, s);
    else
      SampleTransition(part, tau, s);
    out.frame.push_back(k + 1);
    out.time.push_back(k / rate);
    out.r.push_back(s.r);
    out.d.push_back(s.d);
    out.theta.push_back(s.theta);
  }
  return result;
}

}  // namespace mimic
