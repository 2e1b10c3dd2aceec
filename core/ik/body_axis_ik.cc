#include "core/ik/body_axis_ik.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/kinematics/twist.h"

namespace mimic {
namespace {

// How far angle a lies outside [lower, upper].
double Violation(double a, double lower, double upper) {
  return a < lower ? lower - a : (a > upper ? a - upper : 0.0);
}

// a, or a shifted by a multiple of 2 pi, whichever lies nearest [lower, upper]; of equally near
// ones, the one nearest `reference` when given.
double NearestToBounds(double a, double lower, double upper, const double* reference) {
  double best = a;
  for (double shift : {-2.0 * M_PI, 2.0 * M_PI}) {
    const double v = Violation(a + shift, lower, upper), v_best = Violation(best, lower, upper);
    if (v < v_best || (reference != nullptr && v == v_best && std::abs(a + shift - *reference) < std::abs(best - *reference))) {
      best = a + shift;
    }
  }
  return best;
}

}  // namespace

bool SolveBodyAxisJoints(std::span<const BodyAxisJoint> joints, const Eigen::Matrix3d& R,
                         std::span<double> theta, std::span<const double> reference, double lock_cosine) {
  const int n = static_cast<int>(joints.size());
  if (n < 1 || n > 3 || theta.size() < joints.size()) return false;
  const bool has_reference = reference.size() >= joints.size();
  for (int a = 0; a < n; ++a) {
    if (joints[a].axis < 0 || joints[a].axis > 2) return false;
    for (int b = 0; b < a; ++b) {
      if (joints[a].axis == joints[b].axis) return false;
    }
  }

  // candidate body-axis angles phi (rotation R_a(phi) per joint)
  std::array<std::array<double, 3>, 2> phi{};
  int num_candidates = 1;
  if (n == 1) {
    // rotation about axis i that best fits R: atan2 of the antisymmetric over the symmetric part
    const int i = joints[0].axis, j = (i + 1) % 3, k = (i + 2) % 3;
    phi[0][0] = std::atan2(R(k, j) - R(j, k), R(j, j) + R(k, k));
  } else {
    // Tait-Bryan angles of R = R_i(alpha) R_j(beta) R_k(gamma); k is the third axis when n = 2,
    // and then alpha and beta depend on column k of R only (gamma is dropped)
    const int i = joints[0].axis, j = joints[1].axis;
    const int k = (n == 3) ? joints[2].axis : 3 - i - j;
    const double eps = (j == (i + 1) % 3) ? 1.0 : -1.0;  // +1 for an even permutation (i, j, k)
    const double beta = std::asin(std::clamp(eps * R(i, k), -1.0, 1.0));
    const double alpha = std::atan2(-eps * R(j, k), R(k, k));
    const double gamma = std::atan2(-eps * R(i, j), R(i, i));
    phi[0] = {alpha, beta, gamma};
    // the other solution: R_i(alpha + pi) R_j(pi - beta) R_k(gamma + pi) is the same rotation
    phi[1] = {alpha + M_PI, M_PI - beta, gamma + M_PI};
    num_candidates = 2;
    if (n == 3 && has_reference && std::abs(std::cos(beta)) < lock_cosine) {
      // gimbal lock: R_j(beta) turns axis k onto axis i (lock = +1) or against it (-1), so only
      // alpha + lock * gamma is determined; the family (alpha + t, gamma - lock * t) splits it,
      // t chosen to bring both joint angles nearest the reference
      const Eigen::Matrix3d R_j = AxisRotation(Eigen::Vector3d::Unit(j), beta);
      const double lock = (R_j * Eigen::Vector3d::Unit(k))[i] > 0.0 ? 1.0 : -1.0;
      const double s1 = joints[0].sign, s3 = joints[2].sign;
      for (int c = 0; c < 2; ++c) {
        // in joint angles: theta_1 - ref_1 = d1 + s1 t and theta_3 - ref_3 = d3 - s3 lock t, whose
        // combination d = d1 + s1 s3 lock d3 is fixed (mod 2 pi); the nearest split halves it
        const double d1 = std::remainder(s1 * phi[c][0] - reference[0], 2.0 * M_PI);
        const double d3 = std::remainder(s3 * phi[c][2] - reference[2], 2.0 * M_PI);
        const double d = std::remainder(d1 + s1 * s3 * lock * d3, 2.0 * M_PI);
        phi[c][0] = s1 * (reference[0] + 0.5 * d);
        phi[c][2] = s3 * (reference[2] + 0.5 * s1 * s3 * lock * d);
      }
    }
  }

  // joint angles theta = s * phi, nearest the bounds; pick the candidate that violates them least,
  // and of two that violate them equally, the one nearest the reference
  std::array<double, 3> best{};
  double best_violation = HUGE_VAL, best_distance = HUGE_VAL;
  for (int c = 0; c < num_candidates; ++c) {
    std::array<double, 3> t{};
    double violation = 0.0, distance = 0.0;
    for (int a = 0; a < n; ++a) {
      const double wrapped = std::remainder(joints[a].sign * phi[c][a], 2.0 * M_PI);
      t[a] = NearestToBounds(wrapped, joints[a].lower, joints[a].upper, has_reference ? &reference[a] : nullptr);
      violation += Violation(t[a], joints[a].lower, joints[a].upper);
      if (has_reference) distance += (t[a] - reference[a]) * (t[a] - reference[a]);
    }
    constexpr double kSameViolation = 1e-12;
    const bool better = violation < best_violation - kSameViolation ||
                        (violation <= best_violation + kSameViolation && distance < best_distance);
    if (better) {
      best_violation = violation;
      best_distance = distance;
      best = t;
    }
  }
  for (int a = 0; a < n; ++a) theta[a] = std::clamp(best[a], joints[a].lower, joints[a].upper);
  return true;
}

}  // namespace mimic
