#pragma once
/// What human bodies are like, for judging and seeding a calibration: segment lengths as fractions
/// of stature, and the hip joint centres predicted from the pelvis markers.
///
/// Sources:
/// - Segment lengths: D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed.
///   (Wiley, 2009), Fig. 4.1 (after Drillis and Contini, 1966): with H the stature, upper arm
///   (shoulder-elbow) 0.186 H, forearm (elbow-wrist) 0.146 H, thigh (hip-knee) 0.245 H, leg
///   (knee-ankle) 0.246 H, shoulder width 0.259 H, shoulder height 0.818 H.
/// - Hip joint centres: Harrington, Zavatsky, Lawson, Yuan, Theologis, "Prediction of the hip joint
///   centre in adults, children, and patients with cerebral palsy based on magnetic resonance
///   imaging", J. Biomech. 40 (2007) 595-602, the regression on pelvis width PW (distance between
///   the anterior superior iliac spines) and depth PD (mid-ASIS to mid-PSIS), from the mid-ASIS
///   point in the pelvis frame: posterior 0.24 PD + 9.9 mm, inferior 0.30 PW + 10.9 mm, lateral
///   0.33 PW + 7.3 mm. The distance between the two centres is then 0.66 PW + 14.6 mm.

#include <array>
#include <optional>

#include <Eigen/Core>

#include "core/calibration/zero_configuration.h"

namespace mimic {

/// Winter's segment lengths (fractions of stature H, see the file comment).
inline constexpr double kUpperArmPerStature = 0.186;
inline constexpr double kForearmPerStature = 0.146;
inline constexpr double kThighPerStature = 0.245;
inline constexpr double kShankPerStature = 0.246;
inline constexpr double kShoulderWidthPerStature = 0.259;
inline constexpr double kShoulderHeightPerStature = 0.818;

/// Pelvis landmarks in B at the reference pose (m).
struct PelvisLandmarks {
  Eigen::Vector3d left_asis, right_asis;  ///< the anterior pair (ASIS, or the front waist markers)
  Eigen::Vector3d mid_psis;               ///< the mean of the posterior markers (PSIS, sacrum)
  double width() const { return (left_asis - right_asis).norm(); }  ///< PW (m)
  double depth() const { return (0.5 * (left_asis + right_asis) - mid_psis).norm(); }  ///< PD (m)
};

/// The pelvis landmarks of a reference trial: of the pelvis markers seen, those in front of their
/// centroid (B's x) are anterior, the others posterior; the anterior marker farthest left (B's +y)
/// and farthest right are the ASIS pair. Nothing when there are not two anterior markers, one on
/// each side of the centroid, and one posterior marker.
std::optional<PelvisLandmarks> FindPelvisLandmarks(const ZeroConfiguration& zero, const LabelledMarkers& markers);

/// Harrington's hip joint centres (B, m), index 0 left and 1 right. The pelvis frame: lateral from
/// the right to the left ASIS, anterior from mid-PSIS to mid-ASIS made orthogonal to it, up their
/// cross product.
std::array<Eigen::Vector3d, 2> HarringtonHipCentres(const PelvisLandmarks& pelvis);

/// A plane in B (m): the points p with normal . (p - point) = 0; normal is a unit vector.
struct MidPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  /// The reflection of p (B, m) about the plane.
  Eigen::Vector3d Reflect(const Eigen::Vector3d& p) const { return p - 2.0 * normal.dot(p - point) * normal; }
};

/// The pelvis's mid-sagittal plane at the reference pose (B, m): where the ROM's mirrored hips
/// (AxisEstimationOptions::symmetric) are mirrored. B's x-z plane lies midway between the shoulder
/// markers (Eq. 4-6), and a performer need not stand with the pelvis centred under them, nor level
/// or square to them (a trunk shifted sideways, weight on one leg, a pelvis tilted sideways or
/// turned, markers placed off-centre), so the plane is measured on the pelvis: through the midpoint
/// of Harrington's hip centres, normal to the line between them (the anterior superior iliac
/// spines' line), when the pelvis markers give the landmarks; else parallel to B's x-z plane
/// through the pelvis markers' centroid; B's x-z plane without 3 pelvis markers.
MidPlane PelvisMidPlane(const ZeroConfiguration& zero, const LabelledMarkers& markers);

/// Harrington's distance between the hip joint centres for a pelvis width PW (m): 0.66 PW + 14.6 mm.
double HarringtonHipWidth(double pelvis_width);

/// The range (deg, 5th to 95th percentile) of hip abduction-adduction in frames [first, last] of
/// `rom`, index 0 left and 1 right: the frontal-plane angle (about the pelvis's forward axis) of the
/// thigh markers about the hip centre `hip_B[side]` (B at the reference pose), in the pelvis frame
/// of each frame (Arun's fit of the pelvis markers' reference positions), less its reference value,
/// averaged over the thigh markers seen. 0 for a side without a usable frame. The functional
/// (motion-based) location of the hip centre's lateral coordinate needs this range: Piazza et al.,
/// "Assessment of the functional method of hip joint center location subject to reduced range of
/// hip motion", J. Biomech. 37 (2004) 349-356, found its error growing fast as the range shrinks.
std::array<double, 2> HipAbductionRange(const MarkerTrial& rom, int first, int last, const ZeroConfiguration& zero,
                                        const LabelledMarkers& markers, const std::array<Eigen::Vector3d, 2>& hip_B);

/// The performer's stature (m) estimated from the reference trial: the shoulder markers' height
/// above the floor (the foot markers' height less `marker_above_floor`) over Winter's 0.818. Nothing
/// when no foot marker is seen.
std::optional<double> EstimateStature(const ZeroConfiguration& zero, const LabelledMarkers& markers,
                                      double marker_above_floor = 0.05);

}  // namespace mimic
