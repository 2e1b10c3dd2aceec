#include "core/ik/pose_initializer.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace mimic {
namespace {

// Arun's fit needs the markers spread in a plane at least: the second principal standard deviation
// of their zero-configuration positions must reach this (m), or the rotation about their line is
// not determined.
constexpr double kMinFitSpread = 0.01;
// Two points on a 1-axis joint's axis, this far apart (m), stand for the axis in a fit.
constexpr double kAxisPointSpacing = 0.1;
// Axes of a joint group meet in a point if it lies this close (m) to every one of them.
constexpr double kIntersectionTolerance = 1e-6;

// Points fixed in both segments that the joints of a group connect: two points on the axis of a
// single joint, the common point of 2-3 intersecting axes, or none.
std::vector<Eigen::Vector3d> SharedPoints(const std::vector<Eigen::Vector3d>& n,
                                          const std::vector<Eigen::Vector3d>& q) {
  if (n.size() == 1) return {q[0], q[0] + kAxisPointSpacing * n[0]};
  // least-squares point nearest to all axes
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t a = 0; a < n.size(); ++a) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - n[a] * n[a].transpose();
    A += P;
    b += P * q[a];
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (lu.rank() < 3) return {};
  const Eigen::Vector3d c = lu.solve(b);
  for (size_t a = 0; a < n.size(); ++a) {
    if (((Eigen::Matrix3d::Identity() - n[a] * n[a].transpose()) * (c - q[a])).norm() > kIntersectionTolerance) {
      return {};
    }
  }
  return {c};
}

// Arun's fit (Eigen::umeyama, no scaling) if the points spread in a plane.
template <typename Points>
bool FitPose(const Points& src, const Points& dst, Eigen::Matrix3d* R, Eigen::Vector3d* p) {
  const int n = static_cast<int>(src.cols());
  if (n < 3) return false;
  const Eigen::Vector3d mean = src.rowwise().mean();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int c = 0; c < n; ++c) cov += (src.col(c) - mean) * (src.col(c) - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / n, Eigen::EigenvaluesOnly);
  if (std::sqrt(std::max(eig.eigenvalues()[1], 0.0)) < kMinFitSpread) return false;
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
  *R = T.topLeftCorner<3, 3>();
  *p = T.topRightCorner<3, 1>();
  return true;
}

}  // namespace

PoseInitializer::PoseInitializer(const MarkerResidual& residual)
    : residual_(&residual),
      segment_of_marker_(residual.num_markers(), -1),
      theta_(Eigen::VectorXd::Zero(residual.model().num_joints())),
      ws_(residual.model()),
      angles_(3, 0.0) {
  const KinematicModel& model = residual.model();
  const int num_links = model.num_links();

  // rigid segments: a new one starts at every link entered through an estimated joint
  std::vector<int> raw_of_link(num_links, -1);
  std::vector<int> raw_base;
  for (int l = 0; l < num_links; ++l) {
    const Link& link = model.link(l);
    const bool starts = (l == 0) || (link.joint >= 0 && residual.EstimatedIndex(link.joint) >= 0);
    if (starts) {
      raw_of_link[l] = static_cast<int>(raw_base.size());
      raw_base.push_back(l);
    } else {
      raw_of_link[l] = raw_of_link[link.parent];
    }
  }

  // keep the segments that carry markers
  std::vector<int> raw_markers(raw_base.size(), 0);
  for (const BodyPoint& p : residual.markers()) ++raw_markers[raw_of_link[p.link]];
  std::vector<int> compact_of_raw(raw_base.size(), -1);
  for (size_t s = 0; s < raw_base.size(); ++s) {
    if (raw_markers[s] == 0) continue;
    compact_of_raw[s] = static_cast<int>(segments_.size());
    Segment seg;
    seg.base_link = raw_base[s];
    seg.num_markers = raw_markers[s];
    segments_.push_back(seg);
  }
  for (int i = 0; i < residual.num_markers(); ++i) {
    segment_of_marker_[i] = compact_of_raw[raw_of_link[residual.markers()[i].link]];
  }

  // each segment's nearest marker-bearing ancestor, and the estimated joints in between
  for (Segment& seg : segments_) {
    for (int l = model.link(seg.base_link).parent; l >= 0;) {
      const int raw = raw_of_link[l];
      if (compact_of_raw[raw] >= 0) {
        seg.parent = compact_of_raw[raw];
        break;
      }
      l = model.link(raw_base[raw]).parent;
    }
    if (seg.parent < 0) continue;
    segments_[seg.parent].children.push_back(static_cast<int>(&seg - segments_.data()));
    std::vector<Eigen::Vector3d> axis_n, axis_q;
    const auto& path = model.PathToLink(seg.base_link);
    const size_t prefix = model.PathToLink(segments_[seg.parent].base_link).size();
    for (size_t k = prefix; k < path.size(); ++k) {
      const int e = residual.EstimatedIndex(path[k].joint);
      if (e < 0) continue;  // held at 0: no rotation
      const Joint& joint = model.joint(path[k].joint);
      seg.joints.push_back({joint.body_axis, joint.n_B[joint.body_axis] * path[k].sign,
                            residual.lower()[6 + e], residual.upper()[6 + e]});
      seg.joint_unknowns.push_back(6 + e);
      axis_n.push_back(joint.n_B);
      axis_q.push_back(joint.q_B);
    }
    if (!axis_n.empty()) seg.shared_points = SharedPoints(axis_n, axis_q);
    // the analytic IK applies to 1-3 joints on distinct axes
    std::vector<double> probe(seg.joints.size(), 0.0);
    seg.solvable = !seg.joints.empty() && SolveBodyAxisJoints(seg.joints, Eigen::Matrix3d::Identity(), probe);
  }

  // where the root pose comes from: the torso, the pelvis, then the best-marked segment
  auto add_root = [&](int s) {
    if (s >= 0 && std::find(root_order_.begin(), root_order_.end(), s) == root_order_.end()) {
      root_order_.push_back(s);
    }
  };
  add_root(compact_of_raw[raw_of_link[0]]);
  add_root(compact_of_raw[raw_of_link[model.PartLink(BodyPart::kPelvis)]]);
  std::vector<int> by_markers(segments_.size());
  for (size_t s = 0; s < segments_.size(); ++s) by_markers[s] = static_cast<int>(s);
  std::stable_sort(by_markers.begin(), by_markers.end(),
                   [&](int a, int b) { return segments_[a].num_markers > segments_[b].num_markers; });
  for (int s : by_markers) add_root(s);
}

PoseInitializer::Summary PoseInitializer::Initialize(std::span<const int> used,
                                                     const Eigen::Ref<const Eigen::Matrix3Xd>& y_world,
                                                     const double* x_default, bool default_root_valid,
                                                     double* x) {
  const KinematicModel& model = residual_->model();
  const std::vector<BodyPoint>& markers = residual_->markers();
  Summary summary;

  // gather each segment's visible markers (at most kMaxFitPoints)
  for (Segment& seg : segments_) {
    seg.num_visible = 0;
    seg.fitted = false;
  }
  for (int i : used) ++segments_[segment_of_marker_[i]].num_visible;
  for (Segment& seg : segments_) {
    const int n = std::min(seg.num_visible, kMaxFitPoints);
    seg.src.resize(3, n);
    seg.dst.resize(3, n);
    seg.num_visible = 0;  // the fill cursor below
  }
  for (int i : used) {
    Segment& seg = segments_[segment_of_marker_[i]];
    if (seg.num_visible >= seg.src.cols()) continue;
    seg.src.col(seg.num_visible) = markers[i].p0_B;
    seg.dst.col(seg.num_visible) = y_world.col(i);
    ++seg.num_visible;
  }

  // Arun's fit of every segment with >= 3 markers spread in a plane
  for (Segment& seg : segments_) {
    seg.fitted_by_markers = FitPose(seg.src, seg.dst, &seg.R_world_seg, &seg.p_world_seg);
    seg.fitted = seg.fitted_by_markers;
  }

  // second pass: the others, with the joint points shared with neighbours fitted in the first
  for (Segment& seg : segments_) {
    if (seg.fitted) continue;
    auto add_shared = [&seg](const Segment& neighbour, const std::vector<Eigen::Vector3d>& points) {
      for (const Eigen::Vector3d& c : points) {
        const Eigen::Index k = seg.src.cols();
        if (k >= kMaxFitPoints) return;
        seg.src.conservativeResize(3, k + 1);
        seg.dst.conservativeResize(3, k + 1);
        seg.src.col(k) = c;
        seg.dst.col(k) = neighbour.R_world_seg * c + neighbour.p_world_seg;
      }
    };
    if (seg.parent >= 0 && segments_[seg.parent].fitted_by_markers) {
      add_shared(segments_[seg.parent], seg.shared_points);
    }
    for (int c : seg.children) {
      if (segments_[c].fitted_by_markers) add_shared(segments_[c], segments_[c].shared_points);
    }
    seg.fitted = FitPose(seg.src, seg.dst, &seg.R_world_seg, &seg.p_world_seg);
  }
  for (const Segment& seg : segments_) summary.segments_fitted += seg.fitted;

  // defaults, then the analytic IK between fitted neighbours
  const int nu = residual_->num_unknowns();
  std::copy(x_default, x_default + nu, x);
  for (const Segment& seg : segments_) {
    if (!seg.fitted || seg.parent < 0 || !seg.solvable || !segments_[seg.parent].fitted) continue;
    const Eigen::Matrix3d R_parent_seg = segments_[seg.parent].R_world_seg.transpose() * seg.R_world_seg;
    if (!SolveBodyAxisJoints(seg.joints, R_parent_seg, angles_)) continue;
    for (size_t a = 0; a < seg.joints.size(); ++a) x[seg.joint_unknowns[a]] = angles_[a];
    summary.joints_solved += static_cast<int>(seg.joints.size());
  }

  // link transforms E at these angles (root at the identity)
  theta_.setZero();
  for (int e = 0; e < residual_->num_estimated(); ++e) theta_[residual_->EstimatedJoint(e)] = x[6 + e];
  UpdateKinematics(model, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), theta_, ws_);

  // root pose g = T_segment * E_base^-1 from the first fitted segment in root order
  for (int s : root_order_) {
    const Segment& seg = segments_[s];
    if (!seg.fitted) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = seg.R_world_seg;
    T.translation() = seg.p_world_seg;
    const Eigen::Isometry3d g = T * ws_.E[seg.base_link].inverse();
    const Eigen::Vector3d r = VectorFromRotation(g.linear());
    for (int k = 0; k < 3; ++k) {
      x[k] = r[k];
      x[3 + k] = g.translation()[k];
    }
    summary.root_from_fit = true;
    return summary;
  }
  if (default_root_valid || used.empty()) return summary;

  // nothing fitted and no default: identity rotation, translation to the marker centroid
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  for (int i : used) offset += y_world.col(i) - PointInBody(ws_, markers[i]);
  offset /= static_cast<double>(used.size());
  for (int k = 0; k < 3; ++k) {
    x[k] = 0.0;
    x[3 + k] = offset[k];
  }
  return summary;
}

}  // namespace mimic
