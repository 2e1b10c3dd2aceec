#include "core/calibration/axis_estimation.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <sstream>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "core/calibration/anthropometry.h"
#include "core/ik/body_axis_ik.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/twist.h"

namespace mimic {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kReinitResidual = 0.03;  // (m) RMS above which a frame's warm start is retried
constexpr int kMinFramesPerUnknown = 3;   // usable frames needed per axis unknown
constexpr int kMaxChainJoints = 8;        // mocap joints of one chain (DB's have 3 or 4)
// Per frame, after the chain's angles: the rotation vector (rad, world) that corrects the parent's
// Arun pose about its markers' centroid (see ChainProblem::EvaluateFrame).
constexpr int kParentDof = 3;
// The parent markers' scale (ChainProblem::UpdateParentScale) above which the chain is solved again.
constexpr double kParentScaleRefit = 1.25;
// Arun's fit of a segment needs its markers spread in a plane: the second principal standard
// deviation of their zero positions must reach this (m), or the rotation about their line is open.
constexpr double kMinFitSpread = 0.01;
// A 2-3 axis decomposition is near its gimbal lock when |sin| of the middle angle exceeds this
// (about 76 deg): the outer angles are then poorly separated by the rotation alone.
constexpr double kSingularSine = 0.97;
// A joint whose angle spans less than this (deg) over the trial never moved.
constexpr double kNeverMovesDeg = 1.0;
// The wrong-basin test (see axis_estimation.h): a chain's RMS residual is near the marker noise if
// it is at most kBasinFactor times the noise RMS plus kBasinMargin; a frame is an outlier if its
// RMS exceeds kFrameOutlierFactor times the noise RMS plus kFrameOutlierMargin.
constexpr double kBasinFactor = 3.0;
constexpr double kBasinMargin = 0.002;        // m
constexpr double kFrameOutlierFactor = 4.0;
constexpr double kFrameOutlierMargin = 0.003;  // m

// The motion a joint makes, in the words of a range-of-motion protocol.
std::string MotionName(const std::string& joint) {
  const std::pair<const char*, const char*> names[] = {
      {"shoulder_flex", "shoulder flexion"}, {"shoulder_abd", "shoulder abduction"},
      {"shoulder_rot", "shoulder rotation"}, {"elbow", "elbow flexion"},
      {"hip_flex", "hip flexion"},           {"hip_abd", "hip abduction"},
      {"knee", "knee flexion"},              {"ankle", "ankle flexion"},
      {"neck_pitch", "nodding (neck flexion)"}, {"neck_roll", "neck side bending"},
      {"neck_yaw", "neck rotation"},         {"waist_pitch", "trunk flexion"},
      {"waist_roll", "trunk side bending"},  {"waist_yaw", "trunk rotation"}};
  for (const auto& [key, name] : names) {
    if (joint.find(key) != std::string::npos) return name;
  }
  return joint + " motion";
}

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
  MidPlane mirror;                  // the parent's mid-plane (B, m) a mirrored side is mirrored about
  std::vector<int> markers;         // marker indices on the chain's parts (seen in the zero trial)
  std::vector<int> parent_markers;  // marker indices on the parent part (seen)
};

// A marker-bearing part of a side's chain, for the analytic IK of the initial angles: the joints
// that enter it from the previous marker-bearing part (or the parent).
struct Segment {
  std::vector<int> markers;         // indices into Side::markers
  std::vector<int> joints;          // indices into Side::joints, proximal first
  std::vector<BodyAxisJoint> axes;  // those joints as body-axis rotations (body_axis_ik.h)
};

// One frame of one side: the parent pose and the visible chain markers.
struct FrameObs {
  int side = 0;
  int frame = 0;
  Eigen::Isometry3d T_P = Eigen::Isometry3d::Identity();
  Eigen::Vector3d r_P = Eigen::Vector3d::Zero();  // T_P's rotation as a rotation vector
  std::vector<int> markers;             // indices into Side::markers
  std::vector<Eigen::Vector3d> y;       // observed world positions
  std::vector<Eigen::Vector3d> parent_p0, parent_y;  // the parent's seen markers: zero positions (B), observed (world)
  std::vector<double> parent_sqrt_w;    // and their sqrt weights
  Eigen::Vector3d c_P = Eigen::Vector3d::Zero();  // (world) the observed parent markers' centroid
  int theta_offset = 0;                 // into ChainProblem::theta_: the angles, then the parent's correction
  int cache_offset = 0;                 // first marker's slot in the caches
  int parent_offset = 0;                // first parent marker's slot in the parent caches
  bool analytic = false;                // all angles from the analytic IK, away from gimbal lock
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

// `count` parent markers of one frame (consecutive slots), against the frame's parent correction:
// read from the cache. One block for all of a frame's (fewer blocks, less of Ceres's overhead), or
// one per marker with a robust loss, which applies per marker.
class ParentResidual : public ceres::CostFunction {
 public:
  ParentResidual(const ChainProblem* problem, int slot, int count, int n_theta);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const ChainProblem* problem_;
  int slot_, count_;
  int n_theta_;
};

class ChainProblem : public ceres::EvaluationCallback {
 public:
  ChainProblem(const KinematicModel& model, std::vector<Side> sides, const LabelledMarkers& markers,
               const ZeroConfiguration& zero, const Eigen::VectorXd& theta_ref, double margin)
      : model_(model), sides_(std::move(sides)), markers_(markers), zero_(zero), theta_ref_(theta_ref),
        ws_(model_), ws_ref_(model_), margin_(margin) {
    n_theta_ = static_cast<int>(sides_[0].joints.size());
    if (n_theta_ > kMaxChainJoints) {
      throw CalibrationError(std::string(ChainName(sides_[0].chain)) + ": " + std::to_string(n_theta_) +
                             " mocap joints, more than the " + std::to_string(kMaxChainJoints) + " a chain may have");
    }
    axis_.resize(2 * n_theta_);
    // the parameters start at the model's current locations (the first side's)
    for (int k = 0; k < n_theta_; ++k) {
      const Joint& j = model_.joint(sides_[0].joints[k]);
      const auto free = j.free_axes();
      axis_[2 * k] = j.q_B[free[0]];
      axis_[2 * k + 1] = j.q_B[free[1]];
    }
    axis_start_ = axis_;
    theta_full_ = Eigen::VectorXd::Zero(model_.num_joints());
    // the links each side's evaluation updates: its markers' links and every link above them
    for (const Side& side : sides_) {
      std::vector<char> needed(model_.num_links(), 0);
      for (int i : side.markers) {
        for (int l = model_.PartLink(markers_.parts[i]); l >= 0; l = model_.link(l).parent) needed[l] = 1;
      }
      std::vector<int> links;
      for (int l = 0; l < model_.num_links(); ++l) {
        if (needed[l]) links.push_back(l);
      }
      links_.push_back(std::move(links));
    }
    // the marker-bearing parts of each side and the joints entering each (Section 6's segments)
    segments_.resize(sides_.size());
    for (size_t s = 0; s < sides_.size(); ++s) {
      const Side& side = sides_[s];
      const std::vector<ChainStep>* previous = &model_.PathToPart(side.parent);
      for (BodyPart part : ChainParts(side.chain)) {
        Segment seg;
        for (size_t k = 0; k < side.markers.size(); ++k) {
          if (markers_.parts[side.markers[k]] == part) seg.markers.push_back(static_cast<int>(k));
        }
        if (seg.markers.empty()) continue;
        const std::vector<ChainStep>& path = model_.PathToPart(part);
        for (const ChainStep& st : path) {
          const bool before = std::any_of(previous->begin(), previous->end(), [&](const ChainStep& p) { return p.joint == st.joint; });
          const auto it = std::find(side.joints.begin(), side.joints.end(), st.joint);
          if (before || it == side.joints.end()) continue;
          const Joint& j = model_.joint(st.joint);
          seg.joints.push_back(static_cast<int>(it - side.joints.begin()));
          seg.axes.push_back({j.body_axis, j.n_B[j.body_axis] * st.sign, j.human_lower - margin_, j.human_upper + margin_});
        }
        segments_[s].push_back(std::move(seg));
        previous = &path;
      }
    }
    // the axis points of a mirrored side, affine in the shared parameters a (the first side's):
    // its root joint centre H (the joints entering its first marker-bearing part: a hip) is the
    // reflection of the first side's about the parent's mid-plane, and every axis lies where the
    // first side's does relative to H, mirrored in B's y. Legs hang along B's -z on both sides at
    // zero configuration, so a pelvis tilted or turned against B moves a whole leg with its hip.
    // With S the plane's reflection, D = diag(1, -1, 1), H_first = A a + h0 (the centre from the
    // first side's axes: each coordinate the mean of those the root joints give):
    //   q_k = D P_k a + (S - D) (A a + h0) + (I - S) c,
    // P_k a the first side's axis point of joint k (its two free coordinates, 0 along the axis).
    parent_scale_.assign(sides_.size(), 1.0);
    mirror_map_.resize(sides_.size());
    mirror_offset_.assign(sides_.size(), Eigen::Vector3d::Zero());
    const int na = 2 * n_theta_;
    for (size_t s = 0; s < sides_.size(); ++s) {
      if (!sides_[s].mirrored) continue;
      const MidPlane& plane = sides_[s].mirror;
      const Eigen::Matrix3d S = Eigen::Matrix3d::Identity() - 2.0 * plane.normal * plane.normal.transpose();
      const Eigen::Matrix3d D = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
      Eigen::Matrix<double, 3, Eigen::Dynamic> A = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, na);
      Eigen::Vector3d h0 = Eigen::Vector3d::Zero(), count = Eigen::Vector3d::Zero();
      const std::vector<int> root = segments_[s].empty() ? std::vector<int>{0} : segments_[s][0].joints;
      for (int k : root) {
        for (int c = 0; c < 2; ++c) {
          const int axis = model_.joint(sides_[0].joints[k]).free_axes()[c];
          A(axis, 2 * k + c) += 1.0;
          count[axis] += 1.0;
        }
      }
      for (int axis = 0; axis < 3; ++axis) {
        if (count[axis] > 0) {
          A.row(axis) /= count[axis];
        } else if (!root.empty()) {
          h0[axis] = model_.joint(sides_[0].joints[root[0]]).q_B[axis];  // a coordinate no root joint gives
        }
      }
      for (int k = 0; k < n_theta_; ++k) {
        Eigen::Matrix<double, 3, Eigen::Dynamic> P = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, na);
        const auto free = model_.joint(sides_[0].joints[k]).free_axes();
        P(free[0], 2 * k) = 1.0;
        P(free[1], 2 * k + 1) = 1.0;
        mirror_map_[s].push_back(D * P + (S - D) * A);
      }
      mirror_offset_[s] = (S - D) * h0 + (Eigen::Matrix3d::Identity() - S) * plane.point;
    }
  }

  std::string Name() const {
    std::string n(ChainName(sides_[0].chain));
    for (size_t s = 1; s < sides_.size(); ++s) n += "+" + std::string(ChainName(sides_[s].chain));
    return n;
  }
  const std::vector<Side>& sides() const { return sides_; }
  int n_theta() const { return n_theta_; }
  // The solver's parameter blocks: a frame's (stride()) and the axis parameters (2 n_theta).
  double* frame_parameters(int f) { return &theta_[frames_[f].theta_offset]; }
  double* axis_parameters() { return axis_.data(); }
  const FrameObs& frame(int f) const { return frames_[f]; }
  const KinematicModel& model() const { return model_; }
  // Stage 1c's functor of frame f's angles (FrameFunctor) at phi: 3 residuals per visible marker
  // and, when `jacobian` is given, their Jacobian in phi, column-major (TinySolver's layout).
  void EvaluateFrameAngles(int f, const double* phi, double* residuals, double* jacobian) {
    FrameFunctor fn{this, &frames_[f]};
    fn(phi, residuals, jacobian);
  }
  // per frame: the angles and, with the parent correction, its rotation vector
  int stride() const { return n_theta_ + (parent_correction_ ? kParentDof : 0); }
  void set_parent_correction(bool on) { parent_correction_ = on; }

  // Collects the usable frames; returns the skipped count per side.
  std::vector<int> CollectFrames(const MarkerTrial& rom, int first, int last, int step) {
    std::vector<int> skipped(sides_.size(), 0);
    parent_ssr_.assign(sides_.size(), 0.0);
    parent_dof_.assign(sides_.size(), 0.0);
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
        obs.r_P = VectorFromRotation(obs.T_P.linear());
        obs.c_P = dst.rowwise().mean();
        for (size_t k = 0; k < seen.size(); ++k) {
          obs.parent_p0.push_back(src.col(k));
          obs.parent_y.push_back(dst.col(k));
          obs.parent_sqrt_w.push_back(std::sqrt(markers_.weight(seen[k])));
        }
        // the parent fit's residual: the marker noise (and skin motion) the chain's fit can reach
        if (seen.size() > 2) {
          parent_ssr_[s] += ((obs.T_P * src) - dst).squaredNorm();
          parent_dof_[s] += 3.0 * static_cast<double>(seen.size()) - 6.0;
        }
        obs.theta_offset = static_cast<int>(frames_.size()) * stride();
        obs.cache_offset = slots_;
        slots_ += static_cast<int>(obs.markers.size());
        obs.parent_offset = parent_slots_;
        parent_slots_ += static_cast<int>(obs.parent_p0.size());
        frames_.push_back(std::move(obs));
      }
    }
    theta_.assign(frames_.size() * stride(), 0.0);
    theta_analytic_.assign(frames_.size() * stride(), 0.0);
    res_.assign(3 * slots_, 0.0);
    jt_.assign(3 * slots_ * stride(), 0.0);
    ja_.assign(3 * slots_ * 2 * n_theta_, 0.0);
    parent_res_.assign(3 * parent_slots_, 0.0);
    parent_jw_.assign(9 * parent_slots_, 0.0);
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

  // Stage 1a, the paper's Section 6 on each frame: every segment with 3 markers spread in a plane
  // posed by Arun's fit, the angles between consecutive posed segments by the analytic IK of their
  // body axes. A segment with 2 markers next to a posed one across a single joint (the upper arm,
  // thigh and shank of sets like CMU's) is posed too: the joint's angle is the one that turns its
  // two markers' direction as observed. The rotations depend on no axis location, so these angles
  // do not inherit the starting axes' errors. Frames where a segment cannot be posed, or a
  // decomposition is near its gimbal lock, are marked not analytic; their angles come from stage 1c.
  void AnalyticAngles() {
    UpdateReference();
    for (FrameObs& o : frames_) {
      double* theta = &theta_analytic_[o.theta_offset];
      for (int k = 0; k < n_theta_; ++k) theta[k] = theta_ref_[sides_[o.side].joints[k]];
      o.analytic = true;
      const std::vector<Segment>& segs = segments_[o.side];
      const int n = static_cast<int>(segs.size());
      std::vector<Eigen::Matrix3d> R(n);
      std::vector<char> posed(n, 0);
      for (int i = 0; i < n; ++i) posed[i] = FitSegment(o, segs[i], R[i]);
      // 2-marker segments from a posed distal neighbour, then from a posed proximal one
      for (int i = n - 1; i >= 0; --i) {
        if (!posed[i] && i + 1 < n && posed[i + 1] && segs[i + 1].axes.size() == 1) {
          posed[i] = PoseFromDirection(o, segs[i], R[i + 1], segs[i + 1].axes[0], true, R[i]);
        }
      }
      for (int i = 0; i < n; ++i) {
        const bool previous_posed = i == 0 || posed[i - 1];
        if (!posed[i] && previous_posed && segs[i].axes.size() == 1) {
          posed[i] = PoseFromDirection(o, segs[i], i == 0 ? o.T_P.linear() : R[i - 1], segs[i].axes[0], false, R[i]);
        }
      }
      // the analytic IK between consecutive posed segments
      Eigen::Matrix3d R_world_previous = o.T_P.linear();
      std::vector<int> pending_joints;
      std::vector<BodyAxisJoint> pending_axes;
      for (int i = 0; i < n; ++i) {
        const Segment& seg = segs[i];
        pending_joints.insert(pending_joints.end(), seg.joints.begin(), seg.joints.end());
        pending_axes.insert(pending_axes.end(), seg.axes.begin(), seg.axes.end());
        if (!posed[i]) continue;
        if (!pending_axes.empty()) {
          const Eigen::Matrix3d Rrel = R_world_previous.transpose() * R[i];
          double angles[3] = {0.0, 0.0, 0.0};
          if (pending_axes.size() > 3 || !SolveBodyAxisJoints(pending_axes, Rrel, angles)) {
            o.analytic = false;
          } else {
            for (size_t a = 0; a < pending_joints.size(); ++a) theta[pending_joints[a]] = angles[a];
            if (pending_axes.size() >= 2) {
              // Tait-Bryan middle angle: |R(i, k)| is |sin| of it (k: third axis or the dropped one)
              const int ai = pending_axes[0].axis, aj = pending_axes[1].axis;
              const int ak = pending_axes.size() == 3 ? pending_axes[2].axis : 3 - ai - aj;
              if (std::abs(Rrel(ai, ak)) > kSingularSine) o.analytic = false;
            }
          }
        }
        pending_joints.clear();
        pending_axes.clear();
        R_world_previous = R[i];
      }
      if (!pending_axes.empty()) o.analytic = false;  // the last joints entered no posed segment
    }
  }
  int AnalyticFrames(int s) const {
    return static_cast<int>(std::count_if(frames_.begin(), frames_.end(), [&](const FrameObs& o) { return o.side == s && o.analytic; }));
  }

  // Stage 1b: the axis locations that best fit the analytic frames with their angles held. With the
  // angles held the markers are affine in the axis locations (every exp(theta xi) maps a point p to
  // R p + (I - R) q), so this is linear least squares: one Gauss-Newton step solves it.
  // The weak prior of Solve keeps unexcited directions at their start.
  // Held joints (AxisEstimationOptions::held_joints) keep their coordinates here as in Solve.
  void AxesFromAnalyticAngles(const AxisEstimationOptions& opt) {
    const double axis_prior_sigma = opt.axis_prior_sigma, robust_loss = opt.robust_loss;
    std::copy(theta_analytic_.begin(), theta_analytic_.end(), theta_.begin());
    const int na = 2 * n_theta_;
    const std::vector<int> held = HeldCoordinates(opt);
    if (static_cast<int>(held.size()) == na) return;
    // with a robust loss, iteratively reweighted (Huber weights of the markers' residuals)
    const int rounds = robust_loss > 0 ? 4 : 1;
    for (int round = 0; round < rounds; ++round) {
      SetModelAxes();
      UpdateReference();
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(na, na);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(na);
      double ssr = 0.0;
      int n = 0;
      for (const FrameObs& o : frames_) {
        if (!o.analytic) continue;
        EvaluateFrame(o, &theta_[o.theta_offset], true);
        for (size_t m = 0; m < o.markers.size(); ++m) {
          const int slot = o.cache_offset + static_cast<int>(m);
          const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> Ja(&ja_[3 * slot * na], 3, na);
          const Eigen::Map<const Eigen::Vector3d> r(&res_[3 * slot]);
          const double e = r.norm();
          const double w = robust_loss > 0 && e > robust_loss ? robust_loss / e : 1.0;
          H.noalias() += w * Ja.transpose() * Ja;
          g.noalias() += w * Ja.transpose() * r;
          ssr += r.squaredNorm();
          ++n;
        }
      }
      if (n == 0) return;
      const Eigen::Map<const Eigen::VectorXd> a(axis_.data(), na), a0(axis_start_.data(), na);
      const double rms = std::sqrt(ssr / n);
      const double w = axis_prior_sigma > 0 ? std::pow(std::max(rms, 1e-5) / axis_prior_sigma, 2) : 1e-12;
      H.diagonal().array() += w;
      g += w * (a - a0);
      for (int i : held) {
        H.row(i).setZero();
        H.col(i).setZero();
        H(i, i) = 1.0;
        g[i] = 0.0;
      }
      const Eigen::VectorXd delta = -H.ldlt().solve(g);
      if (!delta.allFinite()) break;
      for (int i = 0; i < na; ++i) axis_[i] += delta[i];
    }
    evaluated_ = false;
  }

  // Stage 1c: every frame's angles. An analytic frame keeps its analytic angles; any other is
  // fitted with the axes held (ceres::TinySolver), in time order, from the previous frame's angles
  // and from its own analytic ones (which hold the right rotation near a gimbal lock), the better
  // fit kept; frames that still fit badly retry from the reference pose and 0. With
  // `use_analytic` false every frame is warm-started from the previous one (the fallback fit).
  void FitAngles(bool use_analytic) {
    SetModelAxes();
    UpdateReference();
    std::vector<double> previous(sides_.size() * n_theta_, 0.0);
    for (size_t s = 0; s < sides_.size(); ++s) {
      for (int k = 0; k < n_theta_; ++k) previous[s * n_theta_ + k] = theta_ref_[sides_[s].joints[k]];
    }
    Eigen::VectorXd x, best;
    for (FrameObs& o : frames_) {
      const Eigen::Map<const Eigen::VectorXd> warm(&previous[o.side * n_theta_], n_theta_);
      const Eigen::Map<const Eigen::VectorXd> analytic(&theta_analytic_[o.theta_offset], n_theta_);
      if (use_analytic && o.analytic) {
        // the analytic angles are already at the noise level: stage 2 refines them
        std::copy(analytic.data(), analytic.data() + n_theta_, &theta_[o.theta_offset]);
        std::copy(analytic.data(), analytic.data() + n_theta_, &previous[o.side * n_theta_]);
        continue;
      }
      double best_rms = SolveFrame(o, warm, best);
      if (use_analytic) {
        const double rms = SolveFrame(o, analytic, x);
        if (rms < best_rms) {
          best_rms = rms;
          best = x;
        }
      }
      if (best_rms > kReinitResidual) {
        Eigen::VectorXd ref(n_theta_);
        for (int k = 0; k < n_theta_; ++k) ref[k] = theta_ref_[sides_[o.side].joints[k]];
        for (const Eigen::VectorXd& start : {ref, Eigen::VectorXd(Eigen::VectorXd::Zero(n_theta_))}) {
          const double rms = SolveFrame(o, start, x);
          if (rms < best_rms) {
            best_rms = rms;
            best = x;
          }
        }
      }
      std::copy(best.data(), best.data() + n_theta_, &theta_[o.theta_offset]);
      std::copy(best.data(), best.data() + n_theta_, &previous[o.side * n_theta_]);
    }
    evaluated_ = false;
  }

  // The median over a side's frames of the frame RMS (m) at the current caches.
  double MedianFrameRms(int s) const {
    std::vector<double> rms;
    for (const FrameObs& o : frames_) {
      if (o.side == s) rms.push_back(FrameRms(o));
    }
    if (rms.empty()) return 0.0;
    std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
    return rms[rms.size() / 2];
  }

  // Frames whose RMS (at the current caches) exceeds their side's `threshold` (m): each re-solved
  // with the axes held from its analytic angles, its neighbours' angles, the reference pose and 0;
  // the best fit kept. Returns how many frames improved.
  int ResolveOutlierFrames(const std::vector<double>& threshold) {
    PrepareForEvaluation(false, false);  // the caches, unless they are already at the current angles
    std::vector<int> outliers;
    std::vector<double> before, now;
    for (size_t f = 0; f < frames_.size(); ++f) {
      const double rms = FrameRms(frames_[f]);
      if (rms > threshold[frames_[f].side]) {
        outliers.push_back(static_cast<int>(f));
        before.push_back(rms);
      }
    }
    now = before;
    // forward, then backward: a frame put right helps its neighbour in a run of bad frames
    Eigen::VectorXd x, best;
    for (int pass = 0; pass < 2; ++pass) {
      for (size_t n = 0; n < outliers.size(); ++n) {
        const size_t idx = pass == 0 ? n : outliers.size() - 1 - n;
        const int f = outliers[idx];
        FrameObs& o = frames_[f];
        if (now[idx] <= threshold[o.side]) continue;
        std::vector<Eigen::VectorXd> starts;
        starts.push_back(Eigen::Map<const Eigen::VectorXd>(&theta_analytic_[o.theta_offset], n_theta_));
        for (int nb : {f - 1, f + 1}) {
          if (nb >= 0 && nb < static_cast<int>(frames_.size()) && frames_[nb].side == o.side) {
            starts.push_back(Eigen::Map<const Eigen::VectorXd>(&theta_[frames_[nb].theta_offset], n_theta_));
          }
        }
        Eigen::VectorXd ref(n_theta_);
        for (int k = 0; k < n_theta_; ++k) ref[k] = theta_ref_[sides_[o.side].joints[k]];
        starts.push_back(ref);
        starts.push_back(Eigen::VectorXd::Zero(n_theta_));
        double best_rms = SolveFrame(o, Eigen::Map<const Eigen::VectorXd>(&theta_[o.theta_offset], n_theta_), best);
        for (const Eigen::VectorXd& start : starts) {
          const double rms = SolveFrame(o, start, x);
          if (rms < best_rms) {
            best_rms = rms;
            best = x;
          }
        }
        now[idx] = best_rms;
        std::copy(best.data(), best.data() + n_theta_, &theta_[o.theta_offset]);
      }
    }
    int improved = 0;
    for (size_t n = 0; n < outliers.size(); ++n) improved += now[n] < 0.5 * before[n];
    if (!outliers.empty()) {
      evaluated_ = false;  // SolveFrame left trial angles in the outliers' caches
      PrepareForEvaluation(false, true);  // caches at the new angles
    }
    return improved;
  }

  // The noise RMS of a side's markers (m): the parent fits' per-coordinate noise, as the 3-D RMS of
  // a fit with n_theta angles per frame.
  double NoiseRms(int s) const {
    if (parent_dof_[s] <= 0) return 0.0;
    const double sigma2 = parent_ssr_[s] / parent_dof_[s];
    double markers = 0.0;
    int frames = 0;
    for (const FrameObs& o : frames_) {
      if (o.side != s) continue;
      markers += static_cast<double>(o.markers.size());
      ++frames;
    }
    const double per_frame = frames ? markers / frames : 1.0;
    return std::sqrt(3.0 * sigma2 * std::max(0.1, 1.0 - n_theta_ / (3.0 * per_frame)));
  }

  // The state a restart may have to return to.
  struct State {
    std::vector<double> axis, theta;
  };
  State Save() const { return {axis_, theta_}; }
  void Restore(const State& st) {
    axis_ = st.axis;
    theta_ = st.theta;
    evaluated_ = false;
    PrepareForEvaluation(false, true);
  }
  // Back to the starting axes (the fallback fit).
  void ResetAxes() {
    axis_ = axis_start_;
    for (const FrameObs& o : frames_) {
      std::fill(&theta_[o.theta_offset + n_theta_], &theta_[o.theta_offset] + stride(), 0.0);
    }
    evaluated_ = false;
  }

  // The parent markers weighed against the chain's as their noise compares (maximum likelihood
  // with a noise level per group), from the current fit: the chain's RMS over what the parent's
  // noise alone gives it (NoiseRms), at least 1. Soft tissue moves a real chain's markers far more
  // than the parent's; weighed alike, the correction would turn the parent to follow it (on HDM05,
  // 57 mm off the hip flexion axis). Returns whether a side's scale exceeds kParentScaleRefit.
  bool UpdateParentScale() {
    if (!parent_correction_) return false;
    PrepareForEvaluation(false, false);
    bool changed = false;
    for (size_t s = 0; s < sides_.size(); ++s) {
      const double noise = NoiseRms(static_cast<int>(s));
      parent_scale_[s] = noise > 0.0 ? std::max(1.0, Rms(static_cast<int>(s)) / noise) : 1.0;
      changed |= parent_scale_[s] > kParentScaleRefit;
    }
    evaluated_ = false;
    return changed;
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
        PrepareForEvaluation(false, false);
        marker_sigma = 0.0;
        for (size_t s = 0; s < sides_.size(); ++s) marker_sigma = std::max(marker_sigma, Rms(static_cast<int>(s)));
        marker_sigma = std::max(marker_sigma, 1e-5);
      }
      problem.AddResidualBlock(new AxisPrior(axis_start_, opt.axis_prior_sigma / marker_sigma), nullptr, axis_.data());
    }
    for (const FrameObs& o : frames_) {
      double* theta = &theta_[o.theta_offset];
      problem.AddParameterBlock(theta, stride());
      ordering->AddElementToGroup(theta, 0);
      const Side& side = sides_[o.side];
      for (int k = 0; k < n_theta_; ++k) {
        const Joint& j = model_.joint(side.joints[k]);
        problem.SetParameterLowerBound(theta, k, j.human_lower - margin_);
        problem.SetParameterUpperBound(theta, k, j.human_upper + margin_);
      }
      for (size_t m = 0; m < o.markers.size(); ++m) {
        ceres::LossFunction* loss = opt.robust_loss > 0 ? new ceres::HuberLoss(opt.robust_loss) : nullptr;
        problem.AddResidualBlock(new MarkerResidual(this, o.cache_offset + static_cast<int>(m), stride(), 2 * n_theta_),
                                 loss, theta, axis_.data());
      }
      const int n_parent = static_cast<int>(o.parent_p0.size());
      const int per_block = opt.robust_loss > 0 ? 1 : n_parent;
      for (int m = 0; parent_correction_ && m < n_parent; m += per_block) {
        ceres::LossFunction* loss = opt.robust_loss > 0 ? new ceres::HuberLoss(opt.robust_loss) : nullptr;
        problem.AddResidualBlock(new ParentResidual(this, o.parent_offset + m, per_block, n_theta_), loss, theta);
      }
    }
    const std::vector<int> held = HeldCoordinates(opt);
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
    // with bounds, Ceres follows each step by a projected line search; interpolated quadratically
    // it needs only costs, where the default cubic one evaluates the Jacobians at every trial
    // (the search shortens the steps that bounds clip, which the hard basins need)
    so.line_search_interpolation_type = ceres::QUADRATIC;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    PrepareForEvaluation(false, true);  // caches at the solution
    return summary;
  }

  // The axis parameters of held joints: they keep their location (in a symmetric problem, a held
  // joint of either side).
  std::vector<int> HeldCoordinates(const AxisEstimationOptions& opt) const {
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
    return held;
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

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (!new_evaluation_point && evaluated_ && (jacobians_evaluated_ || !evaluate_jacobians)) return;
    SetModelAxes();
    UpdateReference();
    for (const FrameObs& o : frames_) EvaluateFrame(o, &theta_[o.theta_offset], evaluate_jacobians);
    evaluated_ = true;
    jacobians_evaluated_ = evaluate_jacobians;
  }

  const double* res(int slot) const { return &res_[3 * slot]; }
  const double* jt(int slot) const { return &jt_[3 * slot * stride()]; }
  const double* parent_res(int slot) const { return &parent_res_[3 * slot]; }
  const double* parent_jw(int slot) const { return &parent_jw_[9 * slot]; }
  const double* ja(int slot) const { return &ja_[3 * slot * 2 * n_theta_]; }

 private:
  // Functor of ceres::TinySolver for one frame's angles with the axes held.
  // TinySolver has no bounds: the angles are theta = mid + half sin(phi), inside the bounds for
  // every phi (a solution at a bound is approached, not crossed).
  struct FrameFunctor {
    using Scalar = double;
    enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };
    ChainProblem* problem;
    FrameObs* obs;
    int NumResiduals() const { return 3 * static_cast<int>(obs->markers.size()); }
    int NumParameters() const { return problem->n_theta_; }
    void Theta(const double* phi, double* theta) const {
      for (int k = 0; k < problem->n_theta_; ++k) {
        const double lo = problem->Lower(obs->side, k), hi = problem->Upper(obs->side, k);
        theta[k] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * std::sin(phi[k]);
      }
    }
    void Phi(const double* theta, double* phi) const {
      for (int k = 0; k < problem->n_theta_; ++k) {
        const double lo = problem->Lower(obs->side, k), hi = problem->Upper(obs->side, k);
        phi[k] = std::asin(std::clamp((2.0 * theta[k] - lo - hi) / (hi - lo), -1.0, 1.0));
      }
    }
    bool operator()(const double* phi, double* residuals, double* jacobian) const {
      double theta[kMaxChainJoints];
      Theta(phi, theta);
      problem->EvaluateFrame(*obs, theta, jacobian != nullptr);
      const int n = NumResiduals();
      std::copy(&problem->res_[3 * obs->cache_offset], &problem->res_[3 * obs->cache_offset] + n, residuals);
      if (jacobian) {
        // cache rows are row-major per marker (3 x n_theta); TinySolver wants column-major (n x n_theta)
        for (int k = 0; k < problem->n_theta_; ++k) {
          const double dtheta = 0.5 * (problem->Upper(obs->side, k) - problem->Lower(obs->side, k)) * std::cos(phi[k]);
          for (int row = 0; row < n; ++row) {
            jacobian[k * n + row] = problem->jt_[(3 * obs->cache_offset + row) * problem->stride() + k] * dtheta;
          }
        }
      }
      return true;
    }
  };
  double Lower(int s, int k) const { return model_.joint(sides_[s].joints[k]).human_lower - margin_; }
  double Upper(int s, int k) const { return model_.joint(sides_[s].joints[k]).human_upper + margin_; }

  // Arun's fit of a segment's visible markers (zero positions to observed): its rotation in the
  // world. False when fewer than 3 are seen or they do not spread in a plane.
  bool FitSegment(const FrameObs& o, const Segment& seg, Eigen::Matrix3d& R_world_seg) const {
    Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 16> src(3, 0), dst(3, 0);
    for (size_t m = 0; m < o.markers.size() && src.cols() < 16; ++m) {
      if (std::find(seg.markers.begin(), seg.markers.end(), o.markers[m]) == seg.markers.end()) continue;
      src.conservativeResize(3, src.cols() + 1);
      dst.conservativeResize(3, dst.cols() + 1);
      src.col(src.cols() - 1) = p0_[sides_[o.side].markers[o.markers[m]]];
      dst.col(dst.cols() - 1) = o.y[m];
    }
    if (src.cols() < 3) return false;
    const Eigen::Vector3d mean = src.rowwise().mean();
    const Eigen::Matrix3d cov = (src.colwise() - mean) * (src.colwise() - mean).transpose() / static_cast<double>(src.cols());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov, Eigen::EigenvaluesOnly);
    if (std::sqrt(std::max(eig.eigenvalues()[1], 0.0)) < kMinFitSpread) return false;
    R_world_seg = Eigen::umeyama(src, dst, false).topLeftCorner<3, 3>();
    return true;
  }

  // Poses a segment from the direction between its first and last visible markers and a posed
  // neighbour across a single body-axis joint `joint`: `distal` (the neighbour is the next segment,
  // R_world_next = R_world_seg * A) or proximal (R_world_seg = R_world_previous * A), A the joint's
  // rotation. False with fewer than 2 markers seen or a direction too near the joint's axis.
  bool PoseFromDirection(const FrameObs& o, const Segment& seg, const Eigen::Matrix3d& R_world_neighbour,
                         const BodyAxisJoint& joint, bool distal, Eigen::Matrix3d& R_world_seg) const {
    int first = -1, last = -1;
    for (size_t m = 0; m < o.markers.size(); ++m) {
      if (std::find(seg.markers.begin(), seg.markers.end(), o.markers[m]) == seg.markers.end()) continue;
      if (first < 0) first = static_cast<int>(m);
      last = static_cast<int>(m);
    }
    if (first < 0 || first == last) return false;
    const std::vector<int>& side_markers = sides_[o.side].markers;
    const Eigen::Vector3d u = p0_[side_markers[o.markers[last]]] - p0_[side_markers[o.markers[first]]];  // in B
    const Eigen::Vector3d w = R_world_neighbour.transpose() * (o.y[last] - o.y[first]);  // in the neighbour
    // the rotation about the joint's axis that takes u to w (distal: w to u), in the plane normal to it
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(joint.axis);
    const Eigen::Vector3d from = (distal ? w : u) - axis * axis.dot(distal ? w : u);
    const Eigen::Vector3d to = (distal ? u : w) - axis * axis.dot(distal ? u : w);
    if (from.norm() < kMinFitSpread || to.norm() < kMinFitSpread) return false;
    const double phi = std::atan2(from.cross(to).dot(axis), from.dot(to));
    const Eigen::Matrix3d A = Eigen::AngleAxisd(phi, axis).toRotationMatrix();
    R_world_seg = distal ? Eigen::Matrix3d(R_world_neighbour * A.transpose()) : Eigen::Matrix3d(R_world_neighbour * A);
    return true;
  }

  // One frame's angles from `start` with the axes held (TinySolver, clamped to the bounds); returns
  // the frame's RMS marker residual (m).
  double SolveFrame(FrameObs& o, const Eigen::Ref<const Eigen::VectorXd>& start, Eigen::VectorXd& out) {
    FrameFunctor fn{this, &o};
    ceres::TinySolver<FrameFunctor> solver;
    solver.options.max_num_iterations = 30;
    // start a little inside the bounds: sin has no slope at them
    out = start;
    for (int k = 0; k < n_theta_; ++k) {
      const double inset = 1e-3 * (Upper(o.side, k) - Lower(o.side, k));
      out[k] = std::clamp(out[k], Lower(o.side, k) + inset, Upper(o.side, k) - inset);
    }
    phi_.resize(n_theta_);
    fn.Phi(out.data(), phi_.data());
    solver.Solve(fn, &phi_);
    fn.Theta(phi_.data(), out.data());
    frame_res_.resize(fn.NumResiduals());
    fn(phi_.data(), frame_res_.data(), nullptr);
    return std::sqrt(frame_res_.squaredNorm() / o.markers.size());
  }

  // A frame's RMS marker residual (m) at the current caches.
  double FrameRms(const FrameObs& o) const {
    const Eigen::Map<const Eigen::VectorXd> r(&res_[3 * o.cache_offset], 3 * static_cast<int>(o.markers.size()));
    return std::sqrt(r.squaredNorm() / o.markers.size());
  }

  Eigen::Vector3d AxisPoint(const Side& side, int k) const {
    const Joint& j = model_.joint(side.joints[k]);
    const auto free = j.free_axes();
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    if (side.mirrored) {
      const size_t s = static_cast<size_t>(&side - sides_.data());
      return mirror_map_[s][k] * Eigen::Map<const Eigen::VectorXd>(axis_.data(), 2 * n_theta_) + mirror_offset_[s];
    }
    q[free[0]] = axis_[2 * k];
    q[free[1]] = axis_[2 * k + 1];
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
    for (int k = 0; k < n_theta_; ++k) theta_full_[side.joints[k]] = theta[k];
    // the parent's pose: Arun's, turned by the frame's correction w about the parent markers'
    // centroid c (world), R(w) (X_P p - c) + c. The parent's pose is a measurement with noise of its
    // own: held at Arun's, the chain's angles absorb its rotation noise about c, which a fixed axis
    // cannot, and the axes are pulled toward c (errors in variables). So w is estimated with the
    // chain, against the parent markers' residuals as well (ParentResidual). Read from the frame's
    // committed parameters, also when `theta` is a trial point of the angles alone (SolveFrame).
    Eigen::Vector3d r_root = o.r_P, d_root = o.T_P.translation();
    Eigen::Matrix3d R_root = o.T_P.linear(), R_w = Eigen::Matrix3d::Identity(), Jl_w = Eigen::Matrix3d::Identity();
    if (parent_correction_) {
      const Eigen::Map<const Eigen::Vector3d> w(&theta_[o.theta_offset + n_theta_]);
      R_w = RotationFromVector(w);
      Jl_w = LeftJacobianSO3(w);
      R_root = R_w * o.T_P.linear();
      r_root = VectorFromRotation(R_root);
      d_root = R_w * (o.T_P.translation() - o.c_P) + o.c_P;
      // the parent markers' residuals and their derivatives in w: d (R(w) v) / d w = -[R(w) v]x Jl(w)
      for (size_t m = 0; m < o.parent_p0.size(); ++m) {
        const Eigen::Vector3d v = R_w * (o.T_P * o.parent_p0[m] - o.c_P);
        const double sqrt_w = o.parent_sqrt_w[m] * parent_scale_[o.side];
        const int slot = o.parent_offset + static_cast<int>(m);
        Eigen::Map<Eigen::Vector3d> res(&parent_res_[3 * slot]);
        res = sqrt_w * (v + o.c_P - o.parent_y[m]);
        if (jacobians) {
          Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> jw(&parent_jw_[9 * slot]);
          jw = -sqrt_w * Hat(v) * Jl_w;
        }
      }
    }
    // only the side's links: the rest of the body does not move its markers. Non-mocap joints on
    // the chain (wrists) stay at 0; the parent's own path is at 0 so E_parent = I
    UpdateKinematicsOfLinks(model_, r_root, d_root, theta_full_, links_[o.side], ws_);
    const int K = static_cast<int>(o.markers.size());
    points_.resize(K);
    for (int m = 0; m < K; ++m) {
      const int i = side.markers[o.markers[m]];
      points_[m] = {model_.PartLink(markers_.parts[i]), p0_[i]};
    }
    if (!jacobians) {
      for (int m = 0; m < K; ++m) {
        const double sqrt_w = std::sqrt(markers_.weight(side.markers[o.markers[m]]));  // sqrt(w_i) (h_i - y_i)
        const Eigen::Vector3d r = sqrt_w * (PointInWorld(ws_, points_[m]) - o.y[m]);
        std::copy(r.data(), r.data() + 3, &res_[3 * (o.cache_offset + m)]);
      }
      return;
    }
    if (p_.size() < 3 * K) {
      p_.resize(3 * K);
      J_.resize(3 * K, 3 * n_theta_);
    }
    PointsAndJointJacobian(model_, ws_, points_, side.joints, p_.head(3 * K), J_.topRows(3 * K));
    for (int m = 0; m < K; ++m) {
      const int slot = o.cache_offset + m;
      const int i = side.markers[o.markers[m]];
      const double sqrt_w = std::sqrt(markers_.weight(i));  // the residual is sqrt(w_i) (h_i - y_i)
      const Eigen::Vector3d r = sqrt_w * (p_.segment<3>(3 * m) - o.y[m]);
      std::copy(r.data(), r.data() + 3, &res_[3 * slot]);
      const Eigen::Matrix3d R_world_E = R_root * ws_.E[points_[m].link].linear();
      if (parent_correction_) {
        // the marker turns with the parent's correction about c
        const Eigen::Matrix3d Jw = -sqrt_w * Hat(p_.segment<3>(3 * m) - o.c_P) * Jl_w;
        for (int row = 0; row < 3; ++row) {
          for (int c = 0; c < kParentDof; ++c) jt_[(3 * slot + row) * stride() + n_theta_ + c] = Jw(row, c);
        }
      }
      // a mirrored side: the parameters are the first side's, through the map d q_k / d a
      Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 2 * kMaxChainJoints> Jmirror;
      if (side.mirrored) Jmirror.setZero(3, 2 * n_theta_);
      for (int k = 0; k < n_theta_; ++k) {
        const int j = side.joints[k];
        Eigen::Matrix<double, 3, 2> Ja = J_.block<3, 2>(3 * m, n_theta_ + 2 * k);
        Ja += R_world_E * d0_[(i * sides_.size() + o.side) * n_theta_ + k];
        for (int row = 0; row < 3; ++row) jt_[(3 * slot + row) * stride() + k] = sqrt_w * J_(3 * m + row, k);
        if (side.mirrored) {
          // d marker / d q_k is Ja in q_k's free coordinates and 0 along the axis
          const auto free = model_.joint(j).free_axes();
          for (int c = 0; c < 2; ++c) Jmirror.noalias() += Ja.col(c) * mirror_map_[o.side][k].row(free[c]);
          continue;
        }
        for (int row = 0; row < 3; ++row) {
          ja_[(3 * slot + row) * 2 * n_theta_ + 2 * k] = sqrt_w * Ja(row, 0);
          ja_[(3 * slot + row) * 2 * n_theta_ + 2 * k + 1] = sqrt_w * Ja(row, 1);
        }
      }
      if (side.mirrored) {
        for (int row = 0; row < 3; ++row) {
          for (int c = 0; c < 2 * n_theta_; ++c) ja_[(3 * slot + row) * 2 * n_theta_ + c] = sqrt_w * Jmirror(row, c);
        }
      }
    }
  }

  KinematicModel model_;
  std::vector<Side> sides_;
  const LabelledMarkers& markers_;
  const ZeroConfiguration& zero_;
  Eigen::VectorXd theta_ref_;
  KinematicsWorkspace ws_, ws_ref_;
  int n_theta_ = 0;
  std::vector<double> axis_, axis_start_;
  std::vector<std::vector<Segment>> segments_;  // per side
  // per mirrored side: d q_k / d a (3 x 2 n_theta) per joint k, and the constant part of q_k (m)
  std::vector<std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>>> mirror_map_;
  std::vector<Eigen::Vector3d> mirror_offset_;
  std::vector<std::vector<int>> links_;         // per side: the links its markers' poses depend on, ascending
  std::vector<FrameObs> frames_;
  std::vector<double> theta_, theta_analytic_;
  std::vector<double> parent_ssr_, parent_dof_;  // per side: the parent fits' squared residuals, degrees of freedom
  Eigen::VectorXd theta_full_, frame_res_, phi_;
  int slots_ = 0;
  std::vector<double> res_, jt_, ja_;  // per marker slot: 3, 3 x stride, 3 x 2 n_theta (row-major)
  int parent_slots_ = 0;
  std::vector<double> parent_res_, parent_jw_;  // per parent marker slot: 3, 3 x 3 (row-major)
  bool parent_correction_ = true;
  std::vector<double> parent_scale_;  // per side: the parent residuals' scale (UpdateParentScale)
  std::vector<Eigen::Vector3d> p0_;
  std::vector<Eigen::Matrix<double, 3, 2>> d0_;
  std::vector<BodyPoint> points_;
  Eigen::VectorXd p_;
  Eigen::MatrixXd J_;
  bool evaluated_ = false, jacobians_evaluated_ = false;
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

ParentResidual::ParentResidual(const ChainProblem* problem, int slot, int count, int n_theta)
    : problem_(problem), slot_(slot), count_(count), n_theta_(n_theta) {
  set_num_residuals(3 * count);
  mutable_parameter_block_sizes()->push_back(n_theta + kParentDof);
}

bool ParentResidual::Evaluate(double const* const* /*parameters*/, double* residuals, double** jacobians) const {
  std::copy(problem_->parent_res(slot_), problem_->parent_res(slot_) + 3 * count_, residuals);
  if (jacobians && jacobians[0]) {
    // (3 count) x (n_theta + 3), row-major: 0 in the angles, the cached blocks in the correction
    const int n = n_theta_ + kParentDof;
    for (int row = 0; row < 3 * count_; ++row) {
      for (int k = 0; k < n_theta_; ++k) jacobians[0][row * n + k] = 0.0;
      for (int c = 0; c < kParentDof; ++c) jacobians[0][row * n + n_theta_ + c] = problem_->parent_jw(slot_)[3 * row + c];
    }
  }
  return true;
}

// A residual block of a chain problem as the solver sees it, for the numeric check of its
// Jacobians (detail::ChainProblemBlocks): its parameters are put into the problem and every frame
// evaluated there, as the EvaluationCallback does at each evaluation point, then the block reads
// its residuals and Jacobians from the caches.
class EvaluatingBlock : public ceres::CostFunction {
 public:
  EvaluatingBlock(ChainProblem* problem, int frame, std::unique_ptr<ceres::CostFunction> block)
      : problem_(problem), frame_(frame), block_(std::move(block)) {
    set_num_residuals(block_->num_residuals());
    *mutable_parameter_block_sizes() = block_->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    std::copy(parameters[0], parameters[0] + sizes[0], problem_->frame_parameters(frame_));
    if (sizes.size() > 1) std::copy(parameters[1], parameters[1] + sizes[1], problem_->axis_parameters());
    problem_->PrepareForEvaluation(jacobians != nullptr, true);
    return block_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  ChainProblem* problem_;
  int frame_;
  std::unique_ptr<ceres::CostFunction> block_;
};

// Stage 1c's functor of one frame's angles (ChainProblem::FrameFunctor) in its variables phi, with
// the axes and the frame's parent correction the problem holds, as a cost function (row-major
// Jacobian) for the same check.
class FrameAnglesCost : public ceres::CostFunction {
 public:
  FrameAnglesCost(ChainProblem* problem, int frame) : problem_(problem), frame_(frame) {
    set_num_residuals(3 * static_cast<int>(problem_->frame(frame).markers.size()));
    mutable_parameter_block_sizes()->push_back(problem_->n_theta());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    problem_->PrepareForEvaluation(false, true);  // the model's axes and the reference, as FitAngles sets them
    const int n = num_residuals(), k = problem_->n_theta();
    if (!jacobians || !jacobians[0]) {
      problem_->EvaluateFrameAngles(frame_, parameters[0], residuals, nullptr);
      return true;
    }
    std::vector<double> column_major(static_cast<size_t>(n) * k);
    problem_->EvaluateFrameAngles(frame_, parameters[0], residuals, column_major.data());
    for (int row = 0; row < n; ++row) {
      for (int c = 0; c < k; ++c) jacobians[0][row * k + c] = column_major[static_cast<size_t>(c) * n + row];
    }
    return true;
  }

 private:
  ChainProblem* problem_;
  int frame_;
};

// The side of chain `c` in a chain problem: its parent part, its mocap joints, the markers on its
// parts and on its parent seen in the zero trial; `mirrored`: its axes are the mirror image of the
// problem's first side's, about B's x-z plane (arms) or `pelvis_plane` (legs).
Side MakeSide(const KinematicModel& model, const ZeroConfiguration& zero, const LabelledMarkers& markers, Chain c,
              bool mirrored, const MidPlane& pelvis_plane) {
  Side s;
  s.chain = c;
  s.parent = ChainParent(c);
  s.mirrored = mirrored;
  if (s.parent == BodyPart::kPelvis) s.mirror = pelvis_plane;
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
}

// Throws CalibrationError when a side cannot be fitted: fewer than 3 parent markers, or none on the chain.
void CheckSide(const Side& s) {
  if (s.parent_markers.size() < 3) {
    throw CalibrationError(std::string(ChainName(s.chain)) + ": its parent part " +
                           std::string(BodyPartName(s.parent)) + " has " + std::to_string(s.parent_markers.size()) +
                           " markers seen in the zero trial; Arun's fit needs 3");
  }
  if (s.markers.empty()) {
    throw CalibrationError(std::string(ChainName(s.chain)) + ": no markers on the chain's parts");
  }
}

// Whether a problem estimates its parent's rotation with the chains: one of its sides is named in
// AxisEstimationOptions::parent_correction (a symmetric pair: either side named).
bool CorrectsParent(const std::vector<Side>& sides, const AxisEstimationOptions& opt) {
  bool correct = false;
  for (const Side& side : sides) {
    correct |= std::find(opt.parent_correction.begin(), opt.parent_correction.end(), ChainName(side.chain)) !=
               opt.parent_correction.end();
  }
  return correct;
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
  // the mid-plane a mirrored side is mirrored about: the arms' is B's x-z plane, midway between the
  // shoulder markers (Eq. 4-6); the legs' is the pelvis's own, which need not be centred under them
  const MidPlane pelvis_plane = PelvisMidPlane(zero, markers);
  auto make_side = [&](Chain c, bool mirrored) { return MakeSide(model, zero, markers, c, mirrored, pelvis_plane); };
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
    for (const Side& s : sides) CheckSide(s);
  }

  AxisEstimationResult result;
  std::mutex mutex;
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  auto worker = [&] {
    for (size_t p = next++; p < problems.size(); p = next++) {
      try {
        const auto t0 = std::chrono::steady_clock::now();
        ChainProblem problem(model, problems[p], markers, zero, theta_ref, opt.limit_margin_deg / kRadToDeg);
        problem.set_parent_correction(CorrectsParent(problems[p], opt));
        const std::vector<int> skipped = problem.CollectFrames(rom, first, last, opt.frame_step);
        const int unknowns = 2 * problem.n_theta();
        const int num_sides = static_cast<int>(problem.sides().size());
        auto motions = [&](const Side& side) {
          std::string out;
          for (size_t k = 0; k < side.joints.size(); ++k) {
            out += (k == 0 ? "" : (k + 1 == side.joints.size() ? " and " : ", ")) + MotionName(model.joint(side.joints[k]).name);
          }
          return out;
        };
        for (int s = 0; s < num_sides; ++s) {
          const std::string name(ChainName(problem.sides()[s].chain));
          const int used = problem.UsedFrames(s);
          if (used < kMinFramesPerUnknown * unknowns) {
            throw CalibrationError(where + ": chain " + name + " is usable in only " + std::to_string(used) +
                                   " frames (" + std::to_string(skipped[s]) + " skipped for too few markers); " +
                                   std::to_string(kMinFramesPerUnknown * unknowns) + " are needed");
          }
          const double spread = problem.MotionSpread(s);
          if (spread < opt.min_chain_motion) {
            throw CalibrationError(where + ": chain " + name + " never moves (its markers stay within " +
                                   Fmt(spread * 1000.0) + " mm of their place on the parent part): the trial lacks " +
                                   motions(problem.sides()[s]) + " of the " + name + ", so its axes are unobservable");
          }
        }

        // stage 1: analytic angles (Section 6), the axes they imply, every frame's angles with those
        // axes; without enough analytic frames, the frames warm-started from the starting axes
        problem.AnalyticAngles();
        bool analytic = true;
        for (int s = 0; s < num_sides; ++s) analytic &= problem.AnalyticFrames(s) >= kMinFramesPerUnknown * unknowns;
        if (analytic) problem.AxesFromAnalyticAngles(opt);
        problem.FitAngles(analytic);
        // a joint the trial never moves leaves its axis unobservable
        for (int s = 0; s < num_sides; ++s) {
          const Side& side = problem.sides()[s];
          for (int k = 0; k < problem.n_theta(); ++k) {
            const double range = problem.AngleRange(s, k) * kRadToDeg;
            if (range < kNeverMovesDeg) {
              const std::string joint = model.joint(side.joints[k]).name;
              throw CalibrationError(where + ": chain " + std::string(ChainName(side.chain)) + ": " + joint + " moves " +
                                     Fmt(range, 2) + " deg: the trial lacks " + MotionName(joint) + " of the " +
                                     std::string(ChainName(side.chain)) + ", so its axis is unobservable");
            }
          }
        }

        // stage 2, then the wrong-basin test: frames far above the noise re-solved from other
        // starts; a chain still far above it refitted from the starting axes, the better fit kept
        std::vector<double> noise(num_sides);
        for (int s = 0; s < num_sides; ++s) noise[s] = problem.NoiseRms(s);
        auto near_noise = [&](int s) { return problem.Rms(s) <= kBasinFactor * noise[s] + kBasinMargin; };
        auto all_near_noise = [&] {
          bool ok = true;
          for (int s = 0; s < num_sides; ++s) ok &= near_noise(s);
          return ok;
        };
        std::vector<double> outlier(num_sides);
        for (int s = 0; s < num_sides; ++s) outlier[s] = kFrameOutlierFactor * noise[s] + kFrameOutlierMargin;
        // frames the initialisation left far off the others (an angle on the wrong branch)
        problem.PrepareForEvaluation(false, true);
        std::vector<double> init_outlier(num_sides);
        for (int s = 0; s < num_sides; ++s) init_outlier[s] = std::max(outlier[s], kFrameOutlierFactor * problem.MedianFrameRms(s));
        problem.ResolveOutlierFrames(init_outlier);
        ceres::Solver::Summary summary = problem.Solve(opt);
        int iterations = static_cast<int>(summary.iterations.size());
        if (problem.UpdateParentScale()) {
          // a chain far above its parent's noise (soft tissue): solved again with the parent's
          // markers weighed as the noise levels compare
          summary = problem.Solve(opt);
          iterations += static_cast<int>(summary.iterations.size());
        }
        int restarts = 0;
        const bool first_ok = all_near_noise();
        if (problem.ResolveOutlierFrames(outlier) > 0) {
          ++restarts;
          summary = problem.Solve(opt);
          iterations += static_cast<int>(summary.iterations.size());
        }
        if (!all_near_noise()) {
          const ChainProblem::State kept = problem.Save();
          // the fits compared by the objective the solver minimised (robust loss and prior included)
          const double kept_cost = summary.final_cost;
          const ceres::Solver::Summary kept_summary = summary;
          problem.ResetAxes();
          problem.FitAngles(false);
          ++restarts;
          summary = problem.Solve(opt);
          iterations += static_cast<int>(summary.iterations.size());
          if (problem.ResolveOutlierFrames(outlier) > 0) {
            summary = problem.Solve(opt);
            iterations += static_cast<int>(summary.iterations.size());
          }
          if (summary.final_cost >= kept_cost) {
            problem.Restore(kept);
            summary = kept_summary;
          }
        }
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::lock_guard<std::mutex> lock(mutex);
        problem.WriteAxes(model);
        for (int s = 0; s < num_sides; ++s) {
          const Side& side = problem.sides()[s];
          const std::string name(ChainName(side.chain));
          ChainReport rep;
          rep.frames_used = problem.UsedFrames(s);
          rep.frames_skipped = skipped[s];
          rep.rms_residual = problem.Rms(s);
          rep.iterations = iterations;
          rep.termination = ceres::TerminationTypeToString(summary.termination_type);
          rep.noise_rms = noise[s];
          rep.restarts = restarts;
          rep.convergence = !near_noise(s) ? ChainConvergence::kNotConverged
                                           : (first_ok && restarts == 0 ? ChainConvergence::kConverged : ChainConvergence::kRestarted);
          result.chains[name] = rep;
          if (rep.convergence == ChainConvergence::kNotConverged) {
            result.warnings.push_back(where + ": chain " + name + " did not converge: RMS " + Fmt(rep.rms_residual * 1000.0) +
                                      " mm against " + Fmt(noise[s] * 1000.0) + " mm of marker noise, after " +
                                      std::to_string(restarts) + " restarts");
          }
          for (int k = 0; k < problem.n_theta(); ++k) {
            const double range = problem.AngleRange(s, k) * kRadToDeg;
            if (range < opt.min_joint_range_deg) {
              result.warnings.push_back(where + ": joint " + model.joint(side.joints[k]).name + " moves only " +
                                        Fmt(range) + " deg: its axis location is poorly determined");
            }
          }
          if (opt.progress) {
            opt.progress("chain " + name + ": " + std::to_string(rep.frames_used) + " frames, " +
                         std::to_string(rep.iterations) + " iterations, RMS " + Fmt(rep.rms_residual * 1000.0) +
                         " mm (noise " + Fmt(noise[s] * 1000.0) + " mm), " + ChainConvergenceName(rep.convergence) +
                         ", " + Fmt(secs) + " s");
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


namespace detail {

struct ChainProblemBlocks::Impl {
  LabelledMarkers markers;  // the problem refers to these
  ZeroConfiguration zero;
  std::unique_ptr<ChainProblem> problem;
};

ChainProblemBlocks::ChainProblemBlocks(const KinematicModel& model, const ZeroConfiguration& zero,
                                       const LabelledMarkers& markers, const Eigen::VectorXd& theta_ref,
                                       const MarkerTrial& rom, int first, int last, Chain chain,
                                       const AxisEstimationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (options.symmetric && (chain == Chain::kRightArm || chain == Chain::kRightLeg)) {
    throw std::invalid_argument("ChainProblemBlocks: a symmetric problem is named by its left chain");
  }
  impl_->markers = markers;
  impl_->zero = zero;
  const MidPlane pelvis_plane = PelvisMidPlane(impl_->zero, impl_->markers);
  std::vector<Side> sides = {MakeSide(model, impl_->zero, impl_->markers, chain, false, pelvis_plane)};
  if (options.symmetric && (chain == Chain::kLeftArm || chain == Chain::kLeftLeg)) {
    const Chain right = chain == Chain::kLeftArm ? Chain::kRightArm : Chain::kRightLeg;
    sides.push_back(MakeSide(model, impl_->zero, impl_->markers, right, true, pelvis_plane));
  }
  for (const Side& side : sides) CheckSide(side);
  const bool correct = CorrectsParent(sides, options);
  impl_->problem = std::make_unique<ChainProblem>(model, std::move(sides), impl_->markers, impl_->zero, theta_ref,
                                                  options.limit_margin_deg / kRadToDeg);
  impl_->problem->set_parent_correction(correct);
  impl_->problem->CollectFrames(rom, first, last, options.frame_step);
}

ChainProblemBlocks::~ChainProblemBlocks() = default;

int ChainProblemBlocks::num_frames() const { return impl_->problem->num_frames(); }

Chain ChainProblemBlocks::frame_chain(int f) const {
  return impl_->problem->sides()[impl_->problem->frame(f).side].chain;
}

std::vector<std::string> ChainProblemBlocks::frame_joints(int f) const {
  std::vector<std::string> names;
  for (int j : impl_->problem->sides()[impl_->problem->frame(f).side].joints) names.push_back(impl_->problem->model().joint(j).name);
  return names;
}

bool ChainProblemBlocks::parent_correction() const { return impl_->problem->stride() > impl_->problem->n_theta(); }
int ChainProblemBlocks::frame_size() const { return impl_->problem->stride(); }
int ChainProblemBlocks::axis_size() const { return 2 * impl_->problem->n_theta(); }
int ChainProblemBlocks::num_markers(int f) const { return static_cast<int>(impl_->problem->frame(f).markers.size()); }
int ChainProblemBlocks::num_parent_markers(int f) const {
  return static_cast<int>(impl_->problem->frame(f).parent_p0.size());
}

std::vector<double> ChainProblemBlocks::axis_parameters() const {
  const double* a = impl_->problem->axis_parameters();
  return std::vector<double>(a, a + axis_size());
}

void ChainProblemBlocks::SetParameters(int f, const std::vector<double>& frame, const std::vector<double>& axis) {
  if (static_cast<int>(frame.size()) != frame_size() || static_cast<int>(axis.size()) != axis_size()) {
    throw std::invalid_argument("ChainProblemBlocks::SetParameters: wrong sizes");
  }
  std::copy(frame.begin(), frame.end(), impl_->problem->frame_parameters(f));
  std::copy(axis.begin(), axis.end(), impl_->problem->axis_parameters());
}

std::unique_ptr<ceres::CostFunction> ChainProblemBlocks::MarkerBlock(int f, int m) {
  ChainProblem* p = impl_->problem.get();
  return std::make_unique<EvaluatingBlock>(
      p, f, std::make_unique<MarkerResidual>(p, p->frame(f).cache_offset + m, p->stride(), 2 * p->n_theta()));
}

std::unique_ptr<ceres::CostFunction> ChainProblemBlocks::ParentBlock(int f) {
  ChainProblem* p = impl_->problem.get();
  if (!parent_correction()) return nullptr;
  return std::make_unique<EvaluatingBlock>(
      p, f, std::make_unique<ParentResidual>(p, p->frame(f).parent_offset, num_parent_markers(f), p->n_theta()));
}

std::unique_ptr<ceres::CostFunction> ChainProblemBlocks::FrameAnglesBlock(int f) {
  return std::make_unique<FrameAnglesCost>(impl_->problem.get(), f);
}

std::unique_ptr<ceres::CostFunction> ChainProblemBlocks::AxisPriorBlock(std::vector<double> a0, double sigma) {
  return std::make_unique<AxisPrior>(std::move(a0), sigma);
}

}  // namespace detail

}  // namespace mimic
