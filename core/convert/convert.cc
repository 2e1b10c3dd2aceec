#include "core/convert/convert.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <fstream>
#include <stdexcept>

#include <Eigen/Geometry>

#include "core/kinematics/twist.h"
#include "core/timing/percentile.h"

namespace mimic {
namespace {

double Percentile(std::vector<double> v, double p) { return PercentileInPlace(v.begin(), v.end(), p, 0.0); }

const char* StatusName(IkStatus s) {
  switch (s) {
    case IkStatus::kOk: return "ok";
    case IkStatus::kReinitialised: return "reinitialised";
    case IkStatus::kHeld: return "held";
    case IkStatus::kFailed: return "failed";
  }
  return "?";
}

// Writes through a temporary beside `path`, renamed over it when complete.
void WriteAtomically(const std::string& path, const std::function<void(std::ostream&)>& body) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot create " + tmp);
    body(out);
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp + " to it");
  }
}

}  // namespace

std::vector<int> ModelColumns(const PerformerModel& model, const MarkerTrial& trial, const MarkerSet* set) {
  std::vector<int> columns(model.markers.size(), -1);
  MarkerMapping mapping;
  if (set) mapping = MatchLabels(*set, trial.labels);
  int found = 0;
  for (size_t i = 0; i < model.markers.size(); ++i) {
    const std::string& name = model.markers[i].name;
    if (set) {
      const int k = set->MarkerIndex(name);
      columns[i] = k >= 0 ? mapping.marker_column[k] : -1;
    } else {
      columns[i] = trial.MarkerIndexByName(name);
    }
    found += columns[i] >= 0;
  }
  if (found == 0) throw std::runtime_error(trial.source + ": none of the model's markers is in the trial");
  return columns;
}

ConvertedTrial ConvertTrial(const PerformerModel& model, const MarkerTrial& trial, const std::vector<int>& columns,
                            const IkOptions& options, const std::function<void(int, int)>& progress) {
  MotionEstimator estimator(model.kinematics, model.BodyPoints(), options);
  ConvertedTrial out;
  out.frames.reserve(trial.num_frames());
  Eigen::Matrix3Xd y(3, model.markers.size());
  const int total = trial.num_frames();
  for (int f = 0; f < total; ++f) {
    for (size_t i = 0; i < columns.size(); ++i) {
      y.col(i) = columns[i] >= 0 ? Eigen::Vector3d(trial.frames[f].col(columns[i])) : Eigen::Vector3d::Constant(kMissing);
    }
    IkFrameInfo info;
    info.frame = f;
    info.time = f / trial.rate_hz;
    out.frames.push_back(estimator.Estimate(info, y));
    if (progress && (f % 100 == 0 || f + 1 == total)) progress(f + 1, total);
  }
  out.stats = estimator.stats();
  return out;
}

ConvertSummary Summarise(const ConvertedTrial& c, const KinematicModel& model, IkBounds bounds) {
  ConvertSummary s;
  s.jumps_per_joint.assign(model.num_joints(), 0);
  s.flips_per_joint.assign(model.num_joints(), 0);
  std::vector<double> residual, rms, iterations, solve;
  double sum_squares = 0.0;
  long markers = 0;
  const IkResult* previous_solved = nullptr;  // the frame the flip detector compared with
  for (const IkResult& r : c.frames) {
    ++s.frames;
    s.jumps += r.jumped != 0;
    if (r.flipped != 0) {
      ++s.flips;
      s.flips_reinitialised += r.status == IkStatus::kReinitialised;
      s.flip_frames.push_back(s.frames - 1);
      double largest = 0.0, turn = 0.0;
      if (previous_solved != nullptr) {
        for (int j = 0; j < model.num_joints(); ++j) {
          if ((r.flipped >> j) & 1u) largest = std::max(largest, std::abs(r.theta[j] - previous_solved->theta[j]));
        }
        const Eigen::Matrix3d R_step = RotationFromVector(r.r_world_B) * RotationFromVector(previous_solved->r_world_B).transpose();
        turn = Eigen::AngleAxisd(R_step).angle();
      }
      s.flip_largest_steps.push_back(largest);
      s.flip_root_turns.push_back(turn);
    }
    if (r.status == IkStatus::kOk || r.status == IkStatus::kReinitialised) previous_solved = &r;
    for (int j = 0; j < model.num_joints(); ++j) {
      s.jumps_per_joint[j] += (r.jumped >> j) & 1u;
      s.flips_per_joint[j] += (r.flipped >> j) & 1u;
    }
    switch (r.status) {
      case IkStatus::kOk: ++s.ok; break;
      case IkStatus::kReinitialised: ++s.reinitialised; break;
      case IkStatus::kHeld: ++s.held; break;
      case IkStatus::kFailed: ++s.failed; break;
    }
    if (r.status == IkStatus::kOk || r.status == IkStatus::kReinitialised) {
      residual.push_back(r.median_residual);
      rms.push_back(r.rms_residual);
      sum_squares += r.rms_residual * r.rms_residual * r.markers_used;
      markers += r.markers_used;
      iterations.push_back(r.iterations);
    }
    solve.push_back(r.solve_time);
    for (int j = 0; j < model.num_joints(); ++j) {
      const Joint& jt = model.joint(j);
      const double lo = bounds == IkBounds::kDb ? jt.lower : jt.human_lower;
      const double hi = bounds == IkBounds::kDb ? jt.upper : jt.human_upper;
      if (r.theta[j] < lo - 1e-9 || r.theta[j] > hi + 1e-9) ++s.joints_outside_limits;
    }
  }
  s.residual_median = Percentile(residual, 50);
  s.residual_p95 = Percentile(residual, 95);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  s.rms_median = rms.empty() ? kNaN : Percentile(rms, 50);
  s.rms_p95 = rms.empty() ? kNaN : Percentile(rms, 95);
  s.rms_max = rms.empty() ? kNaN : *std::max_element(rms.begin(), rms.end());
  s.rms_pooled = markers > 0 ? std::sqrt(sum_squares / markers) : kNaN;
  s.iterations_median = Percentile(iterations, 50);
  double sum = 0.0;
  for (double i : iterations) sum += i;
  s.iterations_mean = iterations.empty() ? 0.0 : sum / iterations.size();
  s.solve_median = Percentile(solve, 50);
  s.solve_p99 = Percentile(solve, 99);
  return s;
}

std::vector<MarkerResidualStats> MarkerResiduals(const PerformerModel& model, const MarkerTrial& trial,
                                                 const std::vector<int>& columns, const ConvertedTrial& c,
                                                 double absurd_coordinate) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::vector<BodyPoint> points = model.BodyPoints();
  std::vector<MarkerResidualStats> out(model.markers.size());
  std::vector<double> sum_squares(out.size(), 0.0);
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].name = model.markers[i].name;
    out[i].max = 0.0;
  }
  KinematicsWorkspace ws(model.kinematics);
  const int frames = std::min(trial.num_frames(), static_cast<int>(c.frames.size()));
  for (int f = 0; f < frames; ++f) {
    const IkResult& r = c.frames[f];
    const bool solved = r.status == IkStatus::kOk || r.status == IkStatus::kReinitialised;
    if (solved) UpdateKinematics(model.kinematics, r.r_world_B, r.p_world_B, r.theta, ws);
    for (size_t i = 0; i < out.size(); ++i) {
      if (columns[i] < 0) continue;
      const Eigen::Vector3d y = trial.frames[f].col(columns[i]);
      if (!y.allFinite() || y.cwiseAbs().maxCoeff() > absurd_coordinate) continue;
      ++out[i].frames_seen;
      if (!solved) continue;
      const double e = (PointInWorld(ws, points[i]) - y).norm();
      sum_squares[i] += e * e;
      out[i].max = std::max(out[i].max, e);
      ++out[i].frames_solved;
    }
  }
  for (size_t i = 0; i < out.size(); ++i) {
    MarkerResidualStats& m = out[i];
    m.visible = trial.num_frames() > 0 ? static_cast<double>(m.frames_seen) / trial.num_frames() : 0.0;
    m.rms = m.frames_solved > 0 ? std::sqrt(sum_squares[i] / m.frames_solved) : kNaN;
    if (m.frames_solved == 0) m.max = kNaN;
  }
  return out;
}

double PooledRms(const std::vector<MarkerResidualStats>& markers, const std::vector<std::string>& names) {
  double sum = 0.0;
  long n = 0;
  for (const MarkerResidualStats& m : markers) {
    if (!names.empty() && std::find(names.begin(), names.end(), m.name) == names.end()) continue;
    if (m.frames_solved == 0) continue;
    sum += m.rms * m.rms * m.frames_solved;
    n += m.frames_solved;
  }
  return n > 0 ? std::sqrt(sum / n) : std::numeric_limits<double>::quiet_NaN();
}

void WriteJointsCsv(const ConvertedTrial& c, const MarkerTrial& trial, const KinematicModel& model,
                    const std::string& path) {
  WriteAtomically(path, [&](std::ostream& out) {
    out << "frame,time,rx,ry,rz,dx,dy,dz";
    for (const Joint& j : model.joints()) out << ',' << j.name;
    out << '\n';
    char buf[48];
    for (size_t f = 0; f < c.frames.size(); ++f) {
      const IkResult& r = c.frames[f];
      out << trial.first_frame + static_cast<int>(f);
      std::snprintf(buf, sizeof(buf), ",%.6f", f / trial.rate_hz);
      out << buf;
      for (int a = 0; a < 3; ++a) { std::snprintf(buf, sizeof(buf), ",%.9g", r.r_world_B[a]); out << buf; }
      for (int a = 0; a < 3; ++a) { std::snprintf(buf, sizeof(buf), ",%.9g", r.p_world_B[a]); out << buf; }
      for (int j = 0; j < model.num_joints(); ++j) { std::snprintf(buf, sizeof(buf), ",%.9g", r.theta[j]); out << buf; }
      out << '\n';
    }
  });
}

void WriteSeriesCsv(const ConvertedTrial& c, const MarkerTrial& trial, const std::string& path) {
  WriteAtomically(path, [&](std::ostream& out) {
    out << "frame,time,status,residual_median_mm,residual_rms_mm,residual_max_mm,iterations,solve_us,markers_used,"
           "jumped,flipped\n";
    char buf[256];
    for (size_t f = 0; f < c.frames.size(); ++f) {
      const IkResult& r = c.frames[f];
      std::snprintf(buf, sizeof(buf), "%d,%.6f,%s,%.4f,%.4f,%.4f,%d,%.2f,%d,%u,%u\n",
                    trial.first_frame + static_cast<int>(f), f / trial.rate_hz, StatusName(r.status),
                    r.median_residual * 1e3, r.rms_residual * 1e3, r.max_residual * 1e3, r.iterations,
                    r.solve_time * 1e6, r.markers_used, r.jumped, r.flipped);
      out << buf;
    }
  });
}

}  // namespace mimic
