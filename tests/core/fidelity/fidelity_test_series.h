#pragma once
/// Synthetic performer and robot series with known answers for the fidelity tests: every joint
/// moves as a_j sin(2 pi f_j t + phi_j), an analytic function, so the robot can be the performer's
/// motion at any delay, exactly (not through the interpolation under test). Header-only.

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/fidelity/joint_series.h"

namespace mimic::fidelity_test {

inline constexpr int kJoints = 30;
inline constexpr int64_t kNsPerS = 1'000'000'000;

/// The performer's motion: q_j(t) = a_j sin(2 pi f_j t + phi_j), a in [0.3, 0.8] rad, f in
/// [0.3, 1.5] Hz.
struct Motion {
  std::vector<double> a, f, phi;
  explicit Motion(uint32_t seed = 5) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> amp(0.3, 0.8), freq(0.3, 1.5), phase(0.0, 2 * M_PI);
    for (int j = 0; j < kJoints; ++j) {
      a.push_back(amp(rng));
      f.push_back(freq(rng));
      phi.push_back(phase(rng));
    }
  }
  double At(int j, double t) const { return a[j] * std::sin(2 * M_PI * f[j] * t + phi[j]); }
  Eigen::VectorXd At(double t) const {
    Eigen::VectorXd q(kJoints);
    for (int j = 0; j < kJoints; ++j) q[j] = At(j, t);
    return q;
  }
};

/// Sample times from t0 to t1 (s) at `rate_hz`, each moved by up to +-jitter of a period (ns).
inline std::vector<int64_t> Times(double t0, double t1, double rate_hz, double jitter = 0.0, uint32_t seed = 3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<int64_t> t;
  for (int64_t k = 0;; ++k) {
    const double s = t0 + k / rate_hz;
    if (s > t1) break;
    t.push_back(static_cast<int64_t>(std::llround((s + u(rng) / rate_hz) * 1e9)));
  }
  return t;
}

/// A series of `q(t)` at the times `t_ns`.
inline JointSeries Sample(const std::vector<int64_t>& t_ns, const std::function<Eigen::VectorXd(double)>& q) {
  JointSeries s;
  s.t_ns = t_ns;
  s.q.resize(kJoints, static_cast<Eigen::Index>(t_ns.size()));
  for (size_t k = 0; k < t_ns.size(); ++k) s.q.col(static_cast<Eigen::Index>(k)) = q(static_cast<double>(t_ns[k]) * 1e-9);
  return s;
}

}  // namespace mimic::fidelity_test
