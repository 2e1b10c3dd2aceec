#pragma once
/// The first-frame estimate of paper Section 6, used before the NLLS refines it: on the first
/// frame, after a long gap, and when a solution diverged.
///
/// * Segments: links rigidly connected (by fixed joints or joints held at 0, such as the wrists)
///   form one rigid segment; the lower arm and the hand are one, so their markers are fitted
///   together. A segment's pose T = g(r, d) * E_base maps the markers' zero-configuration positions
///   p0_B to the world.
/// * Every segment with at least 3 visible, not collinear markers gets its pose by Arun's
///   least-squares fit (Eigen::umeyama without scaling).
/// * A segment with fewer is fitted from its visible markers plus joint points it shares with
///   neighbours fitted in the first pass (an addition to the paper): the common point of a 2-3
///   axis joint whose axes intersect (shoulders, hips, neck) or two points on a 1-axis joint's axis
///   (elbows, knees, ankles) stay fixed in both segments, so a fitted neighbour says where they are.
///   A shank with one marker hidden, between a fitted thigh and foot, is fitted from 2 markers and
///   4 axis points instead of being left at the default angles.
/// * The joint angles between a fitted segment and its nearest marker-bearing ancestor segment, if
///   fitted too, come from the analytic IK of those joints' 1-3 body axes (body_axis_ik.h), clamped
///   to the bounds; all other angles take the caller's defaults.
/// * The root pose g(r, d) follows from the torso's fit, else the pelvis's, else the fitted segment
///   with the most markers, through g = T_segment * E_base(theta)^-1; with no segment fitted it is
///   the caller's default root if given, else the identity rotation at the marker centroid.
/// Sized once; Initialize() allocates nothing.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/ik/body_axis_ik.h"
#include "core/ik/marker_residual.h"

namespace mimic {

class PoseInitializer {
 public:
  /// Takes the model, markers, estimated joints and bounds of `residual` (which must outlive it).
  explicit PoseInitializer(const MarkerResidual& residual);

  struct Summary {
    int segments_fitted = 0;   ///< segments posed by Arun's fit
    int joints_solved = 0;     ///< estimated joints set by the analytic IK
    bool root_from_fit = false;  ///< whether g(r, d) came from a fitted segment
  };

  /// Writes the initial unknowns x (num_unknowns). `used` and `y_world` (3 x num_markers) are the
  /// frame's valid markers, as MarkerResidual::SetMarkers takes them. `x_default` (num_unknowns)
  /// supplies the angles the analytic IK does not set and, when `default_root_valid`, the root pose
  /// used when no segment can be fitted.
  Summary Initialize(std::span<const int> used, const Eigen::Ref<const Eigen::Matrix3Xd>& y_world,
                     const double* x_default, bool default_root_valid, double* x);

  /// Number of marker-bearing rigid segments.
  int num_segments() const { return static_cast<int>(segments_.size()); }

 private:
  static constexpr int kMaxFitPoints = 32;  // markers per segment used in a fit (the first ones)
  using FitPoints = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxFitPoints>;

  struct Segment {
    int base_link = 0;
    int num_markers = 0;
    int parent = -1;                     // nearest marker-bearing ancestor segment, or -1
    std::vector<BodyAxisJoint> joints;   // estimated joints from the parent segment to this one
    std::vector<int> joint_unknowns;     // their indices in x
    bool solvable = false;               // 1-3 joints on distinct axes
    std::vector<Eigen::Vector3d> shared_points;  // points (B, zero configuration) fixed in this
                                                 // segment and in its parent segment
    std::vector<int> children;           // segments whose parent this is
    // this frame
    int num_visible = 0;
    FitPoints src, dst;                  // p0_B and measured positions of the visible markers
    bool fitted = false;                 // posed this frame (markers alone, or with shared points)
    bool fitted_by_markers = false;      // posed from its own markers (first pass)
    Eigen::Matrix3d R_world_seg = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_world_seg = Eigen::Vector3d::Zero();
  };

  const MarkerResidual* residual_;
  std::vector<Segment> segments_;
  std::vector<int> segment_of_marker_;   // (num_markers)
  std::vector<int> root_order_;          // segments to take the root pose from, best first
  Eigen::VectorXd theta_;                // (num_joints) scratch
  KinematicsWorkspace ws_;
  std::vector<double> angles_;           // (3) scratch for the analytic IK
};

}  // namespace mimic
