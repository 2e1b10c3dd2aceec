#include "core/fidelity/joint_series.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace mimic {

JointSeriesBuilder::JointSeriesBuilder(int num_joints) : num_joints_(num_joints) {
  if (num_joints <= 0) throw FidelityError("joint series: " + std::to_string(num_joints) + " joints, expected > 0");
}

void JointSeriesBuilder::Add(int64_t t_ns, std::span<const double> q) {
  ++added_;
  if (static_cast<int>(q.size()) < num_joints_) {
    throw FidelityError("joint series: a sample of " + std::to_string(q.size()) + " angles, expected " +
                        std::to_string(num_joints_));
  }
  for (int j = 0; j < num_joints_; ++j) {
    if (!std::isfinite(q[j])) {
      ++non_finite_;
      return;
    }
  }
  t_ns_.push_back(t_ns);
  q_.insert(q_.end(), q.begin(), q.begin() + num_joints_);
}

JointSeries JointSeriesBuilder::Build() {
  const size_t n = t_ns_.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  // stable: of samples with one time, the first added comes first and is kept
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t_ns_[a] < t_ns_[b]; });
  JointSeries s;
  s.t_ns.reserve(n);
  std::vector<size_t> kept;
  kept.reserve(n);
  for (size_t i : order) {
    if (!s.t_ns.empty() && s.t_ns.back() == t_ns_[i]) {
      ++duplicates_;
      continue;
    }
    s.t_ns.push_back(t_ns_[i]);
    kept.push_back(i);
  }
  s.q.resize(num_joints_, static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) {
    for (int j = 0; j < num_joints_; ++j) s.q(j, static_cast<Eigen::Index>(k)) = q_[kept[k] * num_joints_ + j];
  }
  t_ns_.clear();
  q_.clear();
  return s;
}

}  // namespace mimic
