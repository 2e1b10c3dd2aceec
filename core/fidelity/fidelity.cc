#include "core/fidelity/fidelity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace mimic {

namespace {

constexpr double kDeg = 180.0 / M_PI;

int64_t SecondsToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

void Check(bool ok, const char* field, const std::string& problem) {
  if (!ok) throw FidelityError(std::string("fidelity options: ") + field + " " + problem);
}

std::string Span(const JointSeries& s) {
  if (s.empty()) return "no samples";
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%d samples, %.3f-%.3f s", s.size(), static_cast<double>(s.t_ns.front()) * 1e-9,
                static_cast<double>(s.t_ns.back()) * 1e-9);
  return buf;
}

// The robot samples compared at every lag (fidelity.h): performer known over [t - lag_max, t], no gap.
std::vector<int> ComparedSamples(const JointSeries& performer, const JointSeries& robot, const FidelityOptions& o) {
  std::vector<int> out;
  if (performer.size() < 2 || robot.empty()) return out;
  const int64_t lag_max = SecondsToNs(o.lag_max);
  const int64_t max_gap = SecondsToNs(o.max_gap);
  // gaps (a, b) of the performer: consecutive samples more than max_gap apart
  std::vector<std::pair<int64_t, int64_t>> gaps;
  for (int k = 0; k + 1 < performer.size(); ++k) {
    if (performer.t_ns[k + 1] - performer.t_ns[k] > max_gap) gaps.emplace_back(performer.t_ns[k], performer.t_ns[k + 1]);
  }
  size_t g = 0;
  for (int k = 0; k < robot.size(); ++k) {
    const int64_t t = robot.t_ns[k];
    if (t - lag_max < performer.t_ns.front() || t > performer.t_ns.back()) continue;
    // [t - lag_max, t] meets the open gap (a, b) when a < t and b > t - lag_max
    while (g < gaps.size() && gaps[g].second <= t - lag_max) ++g;
    if (g < gaps.size() && gaps[g].first < t) continue;
    out.push_back(k);
  }
  return out;
}

// The figures at `lag` over the compared samples; sums in `sum_sq`, `max_abs` (per joint).
LagFigures Evaluate(const JointSeries& performer, const JointSeries& robot, const std::vector<int>& joints,
                    const std::vector<int>& compared, double lag) {
  const int nj = static_cast<int>(joints.size());
  std::vector<double> sum_sq(nj, 0.0), max_abs(nj, 0.0);
  Eigen::VectorXd p(performer.num_joints());
  SeriesCursor cursor(performer);
  const int64_t lag_ns = SecondsToNs(lag);
  for (int k : compared) {
    if (!cursor.At(robot.t_ns[k] - lag_ns, p)) continue;  // never: the compared set is inside the span
    for (int i = 0; i < nj; ++i) {
      const double e = robot.q(joints[i], k) - p[joints[i]];
      sum_sq[i] += e * e;
      max_abs[i] = std::max(max_abs[i], std::abs(e));
    }
  }
  LagFigures f;
  f.lag = lag;
  f.joints.resize(nj);
  const double n = static_cast<double>(compared.size());
  double total = 0.0;
  for (int i = 0; i < nj; ++i) {
    f.joints[i] = {std::sqrt(sum_sq[i] / n), max_abs[i]};
    total += sum_sq[i];
    f.overall.max = std::max(f.overall.max, max_abs[i]);
    if (f.worst < 0 || f.joints[i].rms > f.joints[f.worst].rms) f.worst = i;
  }
  f.overall.rms = std::sqrt(total / (n * nj));
  return f;
}

}  // namespace

void FidelityOptions::Validate() const {
  Check(std::isfinite(lag_max) && lag_max >= 0 && lag_max <= 10, "lag_max", "must be in [0, 10] s");
  Check(std::isfinite(lag_step) && lag_step > 0, "lag_step", "must be > 0 s");
  Check(lag_max / lag_step <= 1e5, "lag_step", "gives more than 100000 lags: take a larger step");
  Check(std::isfinite(max_gap) && max_gap > 0, "max_gap", "must be > 0 s");
}

std::vector<int> MocapJoints(const KinematicModel& model) {
  std::vector<int> out;
  for (int j = 0; j < model.num_joints(); ++j) {
    if (model.joint(j).mocap) out.push_back(j);
  }
  return out;
}

FidelityReport CompareJointSeries(const KinematicModel& model, const JointSeries& performer, const JointSeries& robot,
                                  const std::vector<int>& joints, const FidelityOptions& options) {
  options.Validate();
  if (performer.num_joints() != robot.num_joints()) {
    throw FidelityError("fidelity: the performer series has " + std::to_string(performer.num_joints()) +
                        " joints, the robot series " + std::to_string(robot.num_joints()));
  }
  if (joints.empty()) throw FidelityError("fidelity: no joints to compare");
  for (int j : joints) {
    if (j < 0 || j >= robot.num_joints() || j >= model.num_joints()) {
      throw FidelityError("fidelity: joint index " + std::to_string(j) + " out of range");
    }
  }
  const std::vector<int> compared = ComparedSamples(performer, robot, options);
  if (compared.empty()) {
    throw FidelityError("fidelity: no robot sample to compare: the performer (" + Span(performer) +
                        ") does not cover the robot (" + Span(robot) + ") over a lag range of " +
                        std::to_string(options.lag_max) + " s without a gap");
  }

  FidelityReport r;
  r.options = options;
  r.joints = joints;
  for (int j : joints) r.joint_names.push_back(model.joint(j).name);
  r.robot_samples = robot.size();
  r.performer_samples = performer.size();
  r.compared = static_cast<int64_t>(compared.size());
  r.first_ns = robot.t_ns[compared.front()];
  r.last_ns = robot.t_ns[compared.back()];

  // the grid 0, step, ..., and lag_max itself when the step does not land on it
  const int64_t steps = static_cast<int64_t>(std::floor(options.lag_max / options.lag_step + 1e-9));
  for (int64_t i = 0; i <= steps; ++i) r.lags.push_back(static_cast<double>(i) * options.lag_step);
  if (options.lag_max - r.lags.back() > 1e-12) r.lags.push_back(options.lag_max);
  int best = 0;
  for (size_t i = 0; i < r.lags.size(); ++i) {
    const double rms = i == 0 ? (r.at_zero = Evaluate(performer, robot, joints, compared, 0.0)).overall.rms
                              : Evaluate(performer, robot, joints, compared, r.lags[i]).overall.rms;
    r.rms_by_lag.push_back(rms);
    if (rms < r.rms_by_lag[best]) best = static_cast<int>(i);
  }
  r.best_at_limit = r.lags.size() > 1 && best == static_cast<int>(r.lags.size()) - 1;

  // refine between the grid neighbours: golden-section search on the exact RMS
  double a = r.lags[std::max(best - 1, 0)];
  double b = r.lags[std::min<size_t>(best + 1, r.lags.size() - 1)];
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  auto rms_at = [&](double lag) { return Evaluate(performer, robot, joints, compared, lag).overall.rms; };
  double c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = rms_at(c), fd = rms_at(d);
  while (b - a > 1e-6) {  // 1 us
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - ratio * (b - a);
      fc = rms_at(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + ratio * (b - a);
      fd = rms_at(d);
    }
  }
  const double refined = 0.5 * (a + b);
  r.at_best = Evaluate(performer, robot, joints, compared, refined);
  if (r.at_best.overall.rms > r.rms_by_lag[best]) r.at_best = Evaluate(performer, robot, joints, compared, r.lags[best]);
  return r;
}

SampleErrors SampleErrorsAtLag(const JointSeries& performer, const JointSeries& robot, const std::vector<int>& joints,
                               const FidelityOptions& options, double lag) {
  options.Validate();
  SampleErrors out;
  const std::vector<int> compared = ComparedSamples(performer, robot, options);
  Eigen::VectorXd p(performer.num_joints());
  SeriesCursor cursor(performer);
  const int64_t lag_ns = SecondsToNs(lag);
  for (int k : compared) {
    if (!cursor.At(robot.t_ns[k] - lag_ns, p)) continue;
    double sum = 0.0;
    for (int j : joints) {
      const double e = robot.q(j, k) - p[j];
      sum += e * e;
    }
    out.t_ns.push_back(robot.t_ns[k]);
    out.rms.push_back(std::sqrt(sum / static_cast<double>(joints.size())));
  }
  return out;
}

std::vector<std::string> FidelityText(const FidelityReport& r, int worst) {
  std::vector<std::string> lines;
  char buf[512];
  std::snprintf(buf, sizeof(buf), "lag 0: RMS %.2f deg, max %.1f deg", r.at_zero.overall.rms * kDeg,
                r.at_zero.overall.max * kDeg);
  lines.push_back(buf);
  std::snprintf(buf, sizeof(buf), "best lag %.1f ms%s: RMS %.2f deg, max %.1f deg", r.at_best.lag * 1e3,
                r.best_at_limit ? " (the end of the search: the delay may be longer)" : "",
                r.at_best.overall.rms * kDeg, r.at_best.overall.max * kDeg);
  lines.push_back(buf);
  std::vector<int> order(r.joints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int x, int y) { return r.at_best.joints[x].rms > r.at_best.joints[y].rms; });
  std::string w = "worst joints at the best lag (RMS / max, deg):";
  for (int i = 0; i < std::min<int>(worst, static_cast<int>(order.size())); ++i) {
    std::snprintf(buf, sizeof(buf), "%s %s %.1f / %.1f", i ? "," : "", r.joint_names[order[i]].c_str(),
                  r.at_best.joints[order[i]].rms * kDeg, r.at_best.joints[order[i]].max * kDeg);
    w += buf;
  }
  lines.push_back(w);
  std::snprintf(buf, sizeof(buf),
                "compared %lld of %lld robot samples over %.1f s against %lld performer samples, %zu joints; "
                "lags 0-%.0f ms by %.3g ms",
                static_cast<long long>(r.compared), static_cast<long long>(r.robot_samples),
                static_cast<double>(r.last_ns - r.first_ns) * 1e-9, static_cast<long long>(r.performer_samples),
                r.joints.size(), r.options.lag_max * 1e3, r.options.lag_step * 1e3);
  lines.push_back(buf);
  return lines;
}

}  // namespace mimic
