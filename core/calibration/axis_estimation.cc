#include "core/calibration/axis_estimation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <mutex>
#include <sstream>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>
#include <Eigen/Geometry>

#include "core/kinematics/forward_kinematics.h"

namespace mimic {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kReinitResidual = 0.03;  // (m) RMS above which a frame's warm start is retried
constexpr int kMinFramesPerUnknown = 3;   // usable frames needed per axis unknown

std::string Fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

// One chain in a problem (a symmetric problem holds a left and a right chain).
struct Side {
  Chain chain;
  BodyPart parent;
  std::vector<int> joints;          // the chain's mocap joints, in path order
  bool mirrored = false;            // q of joint k = mirror of the shared parameters
  std::vector<int> markers;         // marker indices on the chain's parts (seen in the zero trial)
  std::vector<int> parent_markers;  // marker indices on the parent part (seen)
};

// One frame of one side: the parent pose and the visible chain markers.
struct FrameObs {
  int side = 0;
  int frame = 0;
  Eigen::Isometry3d T_P = Eigen::Isometry3d::Identity();
  std::vector<int> markers;             // indices into Side::markers
  std::vector<Eigen::Vector3d> y;       // observed world positions
  int theta_offset = 0;                 // into ChainProblem::theta_
  int cache_offset = 0;                 // first marker's slot in the caches
};

class ChainProblem;

// Weak prior of the axis parameters toward their starting values: (a - a0) / sigma.
class AxisPrior : public ceres::CostFunction {
 public:
  AxisPrior(std::vector<double> a0, double sigma) : a0_(std::move(a0)), sigma_(sigma) {
    set_num_residuals(static_cast<int>(a0_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(a0_.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int n = static_cast<int>(a0_.size());
    for (int i = 0; i < n; ++i) residuals[i] = (parameters[0][i] - a0_[i]) / sigma_;
    if (jacobians && jacobians[0]) {
      for (int i = 0; i < n * n; ++i) jacobians[0][i] = 0.0;
      for (int i = 0; i < n; ++i) jacobians[0][i * n + i] = 1.0 / sigma_;
    }
    return true;
  }

 private:
  std::vector<double> a0_;
  double sigma_;
};

// One marker in one frame: residual and Jacobian blocks read from the problem's cache.
class MarkerResidual : public ceres::CostFunction {
 public:
  MarkerResidual(const ChainProblem* problem, int slot, int n_theta, int n_axis);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const ChainProblem* problem_;
  int slot_;
  int n_theta_, n_axis_;
};

class ChainProblem : public ceres::EvaluationCallback {
 public:
  ChainProblem(const KinematicModel& model, std::vector<Side> sides, const LabelledMarkers& markers,
               const ZeroConfiguration& zero, const Eigen::VectorXd& theta_ref)
      : model_(model), sides_(std::move(sides)), markers_(markers), zero_(zero), theta_ref_(theta_ref),
        ws_(model_), ws_ref_(model_) {
    n_theta_ = static_cast<int>(sides_[0].joints.size());
    axis_.resize(2 * n_theta_);
    // the parameters start at the model's current locations (the first side's)
    for (int k = 0; k < n_theta_; ++k) {
      const Joint& j = model_.joint(sides_[0].joints[k]);
      const auto free = j.free_axes();
      axis_[2 * k] = j.q_B[free[0]];
      axis_[2 * k + 1] = j.q_B[free[1]];
    }
  }

  std::string Name() const {
    std::string n(ChainName(sides_[0].chain));
    for (size_t s = 1; s < sides_.size(); ++s) n += "+" + std::string(ChainName(sides_[s].chain));
    return n;
  }
  const std::vector<Side>& sides() const { return sides_; }
  int n_theta() const { return n_theta_; }

  // Collects the usable frames; returns the skipped count per side.
  std::vector<int> CollectFrames(const MarkerTrial& rom, int first, int last, int step) {
    std::vector<int> skipped(sides_.size(), 0);
    SetModelAxes();
    const std::vector<Eigen::Vector3d> p0 = ZeroPositions(model_, zero_, markers_, theta_ref_);
    for (size_t s = 0; s < sides_.size(); ++s) {
      const Side& side = sides_[s];
      const int min_markers = 3;
      for (int f = first; f <= last; f += step) {
        // the parent's pose by Arun's fit of its markers' zero positions to the observed ones
        std::vector<int> seen;
        for (int i : side.parent_markers) {
          if (markers_.Position(rom, f, i).allFinite()) seen.push_back(i);
        }
        FrameObs obs;
        obs.side = static_cast<int>(s);
        obs.frame = f;
        for (size_t k = 0; k < side.markers.size(); ++k) {
          const Eigen::Vector3d y = markers_.Position(rom, f, side.markers[k]);
          if (y.allFinite()) {
            obs.markers.push_back(static_cast<int>(k));
            obs.y.push_back(y);
          }
        }
        if (seen.size() < 3 || static_cast<int>(obs.markers.size()) < min_markers) {
          ++skipped[s];
          continue;
        }
        Eigen::Matrix3Xd src(3, seen.size()), dst(3, seen.size());
        for (size_t k = 0; k < seen.size(); ++k) {
          src.col(k) = p0[seen[k]];
          dst.col(k) = markers_.Position(rom, f, seen[k]);
        }
        obs.T_P.matrix() = Eigen::umeyama(src, dst, false);
        obs.theta_offset = static_cast<int>(frames_.size()) * n_theta_;
        obs.cache_offset = slots_;
        slots_ += static_cast<int>(obs.markers.size());
        frames_.push_back(std::move(obs));
      }
    }
    theta_.assign(frames_.size() * n_theta_, 0.0);
    res_.assign(3 * slots_, 0.0);
    jt_.assign(3 * slots_ * n_theta_, 0.0);
    ja_.assign(3 * slots_ * 2 * n_theta_, 0.0);
    return skipped;
  }
  int num_frames() const { return static_cast<int>(frames_.size()); }

  // The largest spread (m) of a chain marker in its parent's frame over the frames: ~0 if the chain
  // never moved.
  double MotionSpread(int s) const {
    double best = 0.0;
    for (size_t k = 0; k < sides_[s].markers.size(); ++k) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
      int n = 0;
      for (const FrameObs& o : frames_) {
        if (o.side != s) continue;
        for (size_t m = 0; m < o.markers.size(); ++m) {
          if (o.markers[m] != static_cast<int>(k)) continue;
          const Eigen::Vector3d local = o.T_P.inverse() * o.y[m];
          sum += local;
          sum2 += local.cwiseProduct(local);
          ++n;
        }
      }
      if (n > 1) {
        const Eigen::Vector3d var = (sum2 - sum.cwiseProduct(sum) / n) / (n - 1);
        best = std::max(best, std::sqrt(std::max(0.0, var.sum())));
      }
    }
    return best;
  }

  // Stage 1: every frame's angles with the axes held, in time order, each warm-started from the
  // previous frame (ceres::TinySolver); frames that fit badly retry from the reference pose and 0.
  void InitialiseAngles() {
    SetModelAxes();
    UpdateReference();
    std::vector<double> previous(sides_.size() * n_theta_, 0.0);
    for (size_t s = 0; s < sides_.size(); ++s) {
      for (int k = 0; k < n_theta_; ++k) previous[s * n_theta_ + k] = theta_ref_[sides_[s].joints[k]];
    }
    for (FrameObs& o : frames_) {
      FrameFunctor fn{this, &o};
      ceres::TinySolver<FrameFunctor> solver;
      solver.options.max_num_iterations = 30;
      auto solve_from = [&](const Eigen::VectorXd& start, Eigen::VectorXd& out) {
        out = start;
        solver.Solve(fn, &out);
        Clamp(o.side, out);
        Eigen::VectorXd r(fn.NumResiduals());
        fn(out.data(), r.data(), nullptr);
        return std::sqrt(r.squaredNorm() / o.markers.size());
      };
      Eigen::VectorXd x, best;
      double best_rms = solve_from(Eigen::Map<Eigen::VectorXd>(&previous[o.side * n_theta_], n_theta_), best);
      if (best_rms > kReinitResidual) {
        Eigen::VectorXd ref(n_theta_);
        for (int k = 0; k < n_theta_; ++k) ref[k] = theta_ref_[sides_[o.side].joints[k]];
        for (const Eigen::VectorXd& start : {ref, Eigen::VectorXd(Eigen::VectorXd::Zero(n_theta_))}) {
          const double rms = solve_from(start, x);
          if (rms < best_rms) {
            best_rms = rms;
            best = x;
          }
        }
      }
      std::copy(best.data(), best.data() + n_theta_, &theta_[o.theta_offset]);
      std::copy(best.data(), best.data() + n_theta_, &previous[o.side * n_theta_]);
    }
  }

  // Stage 2: axes and all angles together.
  ceres::Solver::Summary Solve(const AxisEstimationOptions& opt) {
    ceres::Problem::Options po;
    po.evaluation_callback = this;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    auto* ordering = new ceres::ParameterBlockOrdering;
    problem.AddParameterBlock(axis_.data(), 2 * n_theta_);
    ordering->AddElementToGroup(axis_.data(), 1);
    if (opt.axis_prior_sigma > 0) {
      double marker_sigma = opt.marker_sigma;
      if (marker_sigma == 0.0) {
        PrepareForEvaluation(false, true);
        marker_sigma = 0.0;
        for (size_t s = 0; s < sides_.size(); ++s) marker_sigma = std::max(marker_sigma, Rms(static_cast<int>(s)));
        marker_sigma = std::max(marker_sigma, 1e-5);
        evaluated_ = false;
      }
      problem.AddResidualBlock(new AxisPrior(axis_, opt.axis_prior_sigma / marker_sigma), nullptr, axis_.data());
    }
    for (const FrameObs& o : frames_) {
      double* theta = &theta_[o.theta_offset];
      problem.AddParameterBlock(theta, n_theta_);
      ordering->AddElementToGroup(theta, 0);
      const Side& side = sides_[o.side];
      for (int k = 0; k < n_theta_; ++k) {
        const Joint& j = model_.joint(side.joints[k]);
        problem.SetParameterLowerBound(theta, k, j.human_lower - margin_);
        problem.SetParameterUpperBound(theta, k, j.human_upper + margin_);
      }
      for (size_t m = 0; m < o.markers.size(); ++m) {
        ceres::LossFunction* loss = opt.robust_loss > 0 ? new ceres::HuberLoss(opt.robust_loss) : nullptr;
        problem.AddResidualBlock(new MarkerResidual(this, o.cache_offset + static_cast<int>(m), n_theta_, 2 * n_theta_),
                                 loss, theta, axis_.data());
      }
    }
    // held joints keep their location (in a symmetric problem, a held joint of either side)
    std::vector<int> held;
    for (int k = 0; k < n_theta_; ++k) {
      for (const Side& side : sides_) {
        const std::string& name = model_.joint(side.joints[k]).name;
        if (std::find(opt.held_joints.begin(), opt.held_joints.end(), name) != opt.held_joints.end()) {
          held.insert(held.end(), {2 * k, 2 * k + 1});
          break;
        }
      }
    }
    if (static_cast<int>(held.size()) == 2 * n_theta_) {
      problem.SetParameterBlockConstant(axis_.data());
    } else if (!held.empty()) {
      problem.SetManifold(axis_.data(), new ceres::SubsetManifold(2 * n_theta_, held));
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.linear_solver_ordering.reset(ordering);
    so.max_num_iterations = opt.max_iterations;
    so.num_threads = 1;
    so.function_tolerance = 1e-8;
    so.parameter_tolerance = 1e-9;
    so.gradient_tolerance = 1e-12;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    PrepareForEvaluation(false, true);  // caches at the solution
    return summary;
  }

  // Writes the estimated locations into `model` for every side.
  void WriteAxes(KinematicModel& model) const {
    for (const Side& side : sides_) {
      for (int k = 0; k < n_theta_; ++k) model.SetAxisPoint(side.joints[k], AxisPoint(side, k));
    }
  }

  // RMS marker residual (m) of a side at the current caches, and the per-joint angle ranges.
  double Rms(int s) const {
    double sum = 0.0;
    int n = 0;
    for (const FrameObs& o : frames_) {
      if (o.side != s) continue;
      for (size_t m = 0; m < o.markers.size(); ++m) {
        sum += Eigen::Map<const Eigen::Vector3d>(&res_[3 * (o.cache_offset + m)]).squaredNorm();
        ++n;
      }
    }
    return n ? std::sqrt(sum / n) : 0.0;
  }
  double AngleRange(int s, int k) const {
    double lo = 1e9, hi = -1e9;
    for (const FrameObs& o : frames_) {
      if (o.side != s) continue;
      lo = std::min(lo, theta_[o.theta_offset + k]);
      hi = std::max(hi, theta_[o.theta_offset + k]);
    }
    return hi - lo;
  }
  int UsedFrames(int s) const {
    return static_cast<int>(std::count_if(frames_.begin(), frames_.end(), [&](const FrameObs& o) { return o.side == s; }));
  }

  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (!new_evaluation_point && evaluated_) return;
    SetModelAxes();
    UpdateReference();
    for (const FrameObs& o : frames_) EvaluateFrame(o, &theta_[o.theta_offset], true);
    evaluated_ = true;
  }

  const double* res(int slot) const { return &res_[3 * slot]; }
  const double* jt(int slot) const { return &jt_[3 * slot * n_theta_]; }
  const double* ja(int slot) const { return &ja_[3 * slot * 2 * n_theta_]; }

 private:
  // Functor of ceres::TinySolver for one frame's angles with the axes held.
  struct FrameFunctor {
    using Scalar = double;
    enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };
    ChainProblem* problem;
    FrameObs* obs;
    int NumResiduals() const { return 3 * static_cast<int>(obs->markers.size()); }
    int NumParameters() const { return problem->n_theta_; }
    bool operator()(const double* theta, double* residuals, double* jacobian) const {
      problem->EvaluateFrame(*obs, theta, jacobian != nullptr);
      const int n = NumResiduals();
      std::copy(&problem->res_[3 * obs->cache_offset], &problem->res_[3 * obs->cache_offset] + n, residuals);
      if (jacobian) {
        // cache rows are row-major per marker (3 x n_theta); TinySolver wants column-major (n x n_theta)
        for (int row = 0; row < n; ++row) {
          for (int k = 0; k < problem->n_theta_; ++k) {
            jacobian[k * n + row] = problem->jt_[(3 * obs->cache_offset + row) * problem->n_theta_ + k];
          }
        }
      }
      return true;
    }
  };

  Eigen::Vector3d AxisPoint(const Side& side, int k) const {
    const Joint& j = model_.joint(side.joints[k]);
    const auto free = j.free_axes();
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    q[free[0]] = axis_[2 * k];
    q[free[1]] = axis_[2 * k + 1];
    if (side.mirrored) q.y() = -q.y();
    return q;
  }

  void SetModelAxes() {
    for (const Side& side : sides_) {
      for (int k = 0; k < n_theta_; ++k) model_.SetAxisPoint(side.joints[k], AxisPoint(side, k));
    }
  }

  // Zero positions p0 of the chain markers and their derivatives through the reference pose:
  // p0 = E(theta_ref)^-1 p_ref, d p0 / d q_k = -R_E(theta_ref)^T M_k(theta_ref) (DESIGN section 5).
  void UpdateReference() {
    UpdateKinematics(model_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), theta_ref_, ws_ref_);
    p0_.assign(markers_.size(), Eigen::Vector3d::Zero());
    d0_.assign(markers_.size() * n_theta_ * sides_.size(), Eigen::Matrix<double, 3, 2>::Zero());
    for (size_t s = 0; s < sides_.size(); ++s) {
      const Side& side = sides_[s];
      for (int i : side.markers) {
        const int link = model_.PartLink(markers_.parts[i]);
        const Eigen::Isometry3d& E = ws_ref_.E[link];
        p0_[i] = E.inverse() * zero_.p_ref_B[i];
        for (int k = 0; k < n_theta_; ++k) {
          const int j = side.joints[k];
          if (!OnPath(link, j)) continue;
          const Eigen::Matrix3d D = -E.linear().transpose() * ws_ref_.M[j];
          const auto free = model_.joint(j).free_axes();
          Eigen::Matrix<double, 3, 2>& out = d0_[(i * sides_.size() + s) * n_theta_ + k];
          out.col(0) = D.col(free[0]);
          out.col(1) = D.col(free[1]);
        }
      }
    }
  }

  bool OnPath(int link, int joint) const {
    for (const ChainStep& st : model_.PathToLink(link)) {
      if (st.joint == joint) return true;
    }
    return false;
  }

  // Residuals and Jacobian blocks of one frame's markers into the caches.
  void EvaluateFrame(const FrameObs& o, const double* theta, bool jacobians) {
    const Side& side = sides_[o.side];
    Eigen::VectorXd full = Eigen::VectorXd::Zero(model_.num_joints());
    for (int k = 0; k < n_theta_; ++k) full[side.joints[k]] = theta[k];
    // non-mocap joints on the chain (wrists) stay at 0; the parent's own path is at 0 so E_parent = I
    UpdateKinematics(model_, VectorFromRotation(o.T_P.linear()), o.T_P.translation(), full, ws_);
    const int nj = model_.num_joints();
    const int K = static_cast<int>(o.markers.size());
    points_.resize(K);
    for (int m = 0; m < K; ++m) {
      const int i = side.markers[o.markers[m]];
      points_[m] = {model_.PartLink(markers_.parts[i]), p0_[i]};
    }
    p_.resize(3 * K);
    J_.resize(3 * K, 3 * nj);
    PointsAndJacobian(model_, ws_, points_, p_, J_, {.theta = 0, .axis = nj});
    for (int m = 0; m < K; ++m) {
      const int slot = o.cache_offset + m;
      const int i = side.markers[o.markers[m]];
      const double sqrt_w = std::sqrt(markers_.weight(i));  // the residual is sqrt(w_i) (h_i - y_i)
      const Eigen::Vector3d r = sqrt_w * (p_.segment<3>(3 * m) - o.y[m]);
      std::copy(r.data(), r.data() + 3, &res_[3 * slot]);
      if (!jacobians) continue;
      const Eigen::Matrix3d R_world_E = o.T_P.linear() * ws_.E[points_[m].link].linear();
      for (int k = 0; k < n_theta_; ++k) {
        const int j = side.joints[k];
        Eigen::Matrix<double, 3, 2> Ja;
        Ja.col(0) = J_.block<3, 1>(3 * m, nj + 2 * j);
        Ja.col(1) = J_.block<3, 1>(3 * m, nj + 2 * j + 1);
        Ja += R_world_E * d0_[(i * sides_.size() + o.side) * n_theta_ + k];
        if (side.mirrored) {
          // the parameters are the first side's coordinates; this side's y coordinate is negated
          const auto free = model_.joint(j).free_axes();
          for (int c = 0; c < 2; ++c) {
            if (free[c] == 1) Ja.col(c) = -Ja.col(c);
          }
        }
        for (int row = 0; row < 3; ++row) {
          jt_[(3 * slot + row) * n_theta_ + k] = sqrt_w * J_(3 * m + row, j);
          ja_[(3 * slot + row) * 2 * n_theta_ + 2 * k] = sqrt_w * Ja(row, 0);
          ja_[(3 * slot + row) * 2 * n_theta_ + 2 * k + 1] = sqrt_w * Ja(row, 1);
        }
      }
    }
  }

  void Clamp(int s, Eigen::VectorXd& x) const {
    for (int k = 0; k < n_theta_; ++k) {
      const Joint& j = model_.joint(sides_[s].joints[k]);
      x[k] = std::clamp(x[k], j.human_lower - margin_, j.human_upper + margin_);
    }
  }

  KinematicModel model_;
  std::vector<Side> sides_;
  const LabelledMarkers& markers_;
  const ZeroConfiguration& zero_;
  Eigen::VectorXd theta_ref_;
  KinematicsWorkspace ws_, ws_ref_;
  int n_theta_ = 0;
  std::vector<double> axis_;
  std::vector<FrameObs> frames_;
  std::vector<double> theta_;
  int slots_ = 0;
  std::vector<double> res_, jt_, ja_;  // per marker slot: 3, 3 x n_theta, 3 x 2 n_theta (row-major)
  std::vector<Eigen::Vector3d> p0_;
  std::vector<Eigen::Matrix<double, 3, 2>> d0_;
  std::vector<BodyPoint> points_;
  Eigen::VectorXd p_;
  Eigen::MatrixXd J_;
  bool evaluated_ = false;

 public:
  double margin_ = 0.0;  // rad, widening of the human limits
};

MarkerResidual::MarkerResidual(const ChainProblem* problem, int slot, int n_theta, int n_axis)
    : problem_(problem), slot_(slot), n_theta_(n_theta), n_axis_(n_axis) {
  set_num_residuals(3);
  mutable_parameter_block_sizes()->push_back(n_theta);
  mutable_parameter_block_sizes()->push_back(n_axis);
}

bool MarkerResidual::Evaluate(double const* const* /*parameters*/, double* residuals, double** jacobians) const {
  // the EvaluationCallback has evaluated every frame at the current parameters
  std::copy(problem_->res(slot_), problem_->res(slot_) + 3, residuals);
  if (jacobians) {
    if (jacobians[0]) std::copy(problem_->jt(slot_), problem_->jt(slot_) + 3 * n_theta_, jacobians[0]);
    if (jacobians[1]) std::copy(problem_->ja(slot_), problem_->ja(slot_) + 3 * n_axis_, jacobians[1]);
  }
  return true;
}

}  // namespace

AxisEstimationResult EstimateAxisLocations(KinematicModel& model, const ZeroConfiguration& zero,
                                           const LabelledMarkers& markers, const Eigen::VectorXd& theta_ref,
                                           const MarkerTrial& rom, int first, int last,
                                           const AxisEstimationOptions& opt) {
  const std::string where = rom.source + " frames " + std::to_string(rom.first_frame + first) + "-" +
                            std::to_string(rom.first_frame + last);
  if (first < 0 || last >= rom.num_frames() || first > last) {
    throw CalibrationError(where + ": outside the trial's " + std::to_string(rom.num_frames()) + " frames");
  }
  if (opt.frame_step < 1) throw CalibrationError("axis estimation: frame_step must be at least 1");
  if (opt.num_threads < 1) throw CalibrationError("axis estimation: num_threads must be at least 1");
  if (opt.max_iterations < 1) throw CalibrationError("axis estimation: max_iterations must be at least 1");
  if (opt.robust_loss < 0) throw CalibrationError("axis estimation: robust_loss must not be negative");
  if (opt.axis_prior_sigma < 0) throw CalibrationError("axis estimation: axis_prior_sigma must not be negative");
  if (opt.limit_margin_deg < 0) throw CalibrationError("axis estimation: limit_margin_deg must not be negative");
  if (opt.marker_sigma < 0) throw CalibrationError("axis estimation: marker_sigma must not be negative");
  if (theta_ref.size() != model.num_joints()) throw CalibrationError("axis estimation: reference pose has the wrong size");
  for (const ChainStep& s : model.PathToPart(BodyPart::kPelvis)) {
    if (theta_ref[s.joint] != 0.0) {
      throw CalibrationError("reference pose: the waist joint " + model.joint(s.joint).name +
                             " must be 0 (the pelvis anchors the legs)");
    }
  }

  // the sides of each problem
  auto make_side = [&](Chain c, bool mirrored) {
    Side s;
    s.chain = c;
    s.parent = ChainParent(c);
    s.mirrored = mirrored;
    for (int j : model.ChainJoints(c)) {
      if (model.joint(j).mocap) s.joints.push_back(j);
    }
    // parts reached from the parent through mocap joints only (not the hands, behind the wrists)
    auto driven = [&](BodyPart p) {
      for (const ChainStep& st : model.PathToPart(p)) {
        if (!model.joint(st.joint).mocap) return false;
      }
      return true;
    };
    std::vector<int> other_torso;
    for (int i = 0; i < markers.size(); ++i) {
      if (!zero.seen[i]) continue;
      if (markers.parts[i] == s.parent) s.parent_markers.push_back(i);
      if (markers.parts[i] == s.parent && i != markers.left_shoulder && i != markers.right_shoulder) {
        other_torso.push_back(i);
      }
      for (BodyPart p : ChainParts(c)) {
        if (markers.parts[i] == p && driven(p)) s.markers.push_back(i);
      }
    }
    if (s.parent == BodyPart::kTorso && other_torso.size() >= 3) s.parent_markers = other_torso;
    return s;
  };
  std::vector<std::vector<Side>> problems;
  problems.push_back({make_side(Chain::kHead, false)});
  problems.push_back({make_side(Chain::kTorso, false)});
  if (opt.symmetric) {
    problems.push_back({make_side(Chain::kLeftArm, false), make_side(Chain::kRightArm, true)});
    problems.push_back({make_side(Chain::kLeftLeg, false), make_side(Chain::kRightLeg, true)});
  } else {
    for (Chain c : {Chain::kLeftArm, Chain::kRightArm, Chain::kLeftLeg, Chain::kRightLeg}) {
      problems.push_back({make_side(c, false)});
    }
  }
  for (const auto& sides : problems) {
    for (const Side& s : sides) {
      if (s.parent_markers.size() < 3) {
        throw CalibrationError(std::string(ChainName(s.chain)) + ": its parent part " +
                               std::string(BodyPartName(s.parent)) + " has " + std::to_string(s.parent_markers.size()) +
                               " markers seen in the zero trial; Arun's fit needs 3");
      }
      if (s.markers.empty()) {
        throw CalibrationError(std::string(ChainName(s.chain)) + ": no markers on the chain's parts");
      }
    }
  }

  AxisEstimationResult result;
  std::mutex mutex;
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  auto worker = [&] {
    for (size_t p = next++; p < problems.size(); p = next++) {
      try {
        const auto t0 = std::chrono::steady_clock::now();
        ChainProblem problem(model, problems[p], markers, zero, theta_ref);
        problem.margin_ = opt.limit_margin_deg / kRadToDeg;
        const std::vector<int> skipped = problem.CollectFrames(rom, first, last, opt.frame_step);
        const int unknowns = 2 * problem.n_theta();
        for (size_t s = 0; s < problem.sides().size(); ++s) {
          const std::string name(ChainName(problem.sides()[s].chain));
          const int used = problem.UsedFrames(static_cast<int>(s));
          if (used < kMinFramesPerUnknown * unknowns) {
            throw CalibrationError(where + ": chain " + name + " is usable in only " + std::to_string(used) +
                                   " frames (" + std::to_string(skipped[s]) + " skipped for too few markers); " +
                                   std::to_string(kMinFramesPerUnknown * unknowns) + " are needed");
          }
          const double spread = problem.MotionSpread(static_cast<int>(s));
          if (spread < opt.min_chain_motion) {
            throw CalibrationError(where + ": chain " + name + " never moves (its markers stay within " +
                                   Fmt(spread * 1000.0) + " mm of their place on the parent part): its axes are unobservable");
          }
        }
        problem.InitialiseAngles();
        const ceres::Solver::Summary summary = problem.Solve(opt);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::lock_guard<std::mutex> lock(mutex);
        problem.WriteAxes(model);
        for (size_t s = 0; s < problem.sides().size(); ++s) {
          const Side& side = problem.sides()[s];
          ChainReport rep;
          rep.frames_used = problem.UsedFrames(static_cast<int>(s));
          rep.frames_skipped = skipped[s];
          rep.rms_residual = problem.Rms(static_cast<int>(s));
          rep.iterations = static_cast<int>(summary.iterations.size());
          rep.termination = ceres::TerminationTypeToString(summary.termination_type);
          result.chains[std::string(ChainName(side.chain))] = rep;
          for (int k = 0; k < problem.n_theta(); ++k) {
            const double range = problem.AngleRange(static_cast<int>(s), k) * kRadToDeg;
            if (range < opt.min_joint_range_deg) {
              result.warnings.push_back(where + ": joint " + model.joint(side.joints[k]).name + " moves only " +
                                        Fmt(range) + " deg: its axis location is poorly determined");
            }
          }
          if (opt.progress) {
            opt.progress("chain " + std::string(ChainName(side.chain)) + ": " + std::to_string(rep.frames_used) +
                         " frames, " + std::to_string(rep.iterations) + " iterations, RMS " +
                         Fmt(rep.rms_residual * 1000.0) + " mm, " + Fmt(secs) + " s");
          }
        }
        result.summary += problem.Name() + ": " + summary.BriefReport() + "\n";
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = problems.size();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(opt.num_threads, static_cast<int>(problems.size())); ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  return result;
}

}  // namespace mimic
