#include "core/ik/body_axis_ik.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace mimic {
namespace {

// How far angle a lies outside [lower, upper].
double Violation(double a, double lower, double upper) {
  return a < lower ? lower - a : (a > upper ? a - upper : 0.0);
}

// a, or a shifted by a multiple of 2 pi, whichever lies nearest [lower, upper].
double NearestToBounds(double a, double lower, double upper) {
  double best = a;
  for (double shift : {-2.0 * M_PI, 2.0 * M_PI}) {
    if (Violation(a + shift, lower, upper) < Violation(best, lower, upper)) best = a + shift;
  }
  return best;
}

}  // namespace

bool SolveBodyAxisJoints(std::span<const BodyAxisJoint> joints, const Eigen::Matrix3d& R,
                         std::span<double> theta) {
  const int n = static_cast<int>(joints.size());
  if (n < 1 || n > 3 || theta.size() < joints.size()) return false;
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
  }

  // joint angles theta = s * phi, nearest the bounds; pick the candidate that violates them least
  std::array<double, 3> best{};
  double best_violation = HUGE_VAL;
  for (int c = 0; c < num_candidates; ++c) {
    std::array<double, 3> t{};
    double violation = 0.0;
    for (int a = 0; a < n; ++a) {
      const double wrapped = std::remainder(joints[a].sign * phi[c][a], 2.0 * M_PI);
      t[a] = NearestToBounds(wrapped, joints[a].lower, joints[a].upper);
      violation += Violation(t[a], joints[a].lower, joints[a].upper);
    }
    if (violation < best_violation) {
      best_violation = violation;
      best = t;
    }
  }
  for (int a = 0; a < n; ++a) theta[a] = std::clamp(best[a], joints[a].lower, joints[a].upper);
  return true;
}

}  // namespace mimic
