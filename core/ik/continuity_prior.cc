#include "core/ik/continuity_prior.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "core/kinematics/twist.h"

namespace mimic {
namespace {

// The largest hold carried from a frame to the next: its row weighs at most 999 K sigma^2.
constexpr double kMaxCarriedHold = 0.999;
// A carried hold below this is dropped (its row would weigh under 0.1 % of the markers' curvature
// along v): a few release times after the lock the problem is the paper's again, exactly.
constexpr double kMinCarriedHold = 1e-3;

}  // namespace

std::vector<ThreeAxisJoint> FindThreeAxisJoints(const KinematicModel& model) {
  std::vector<ThreeAxisJoint> out;
  for (int l = 0; l < model.num_links(); ++l) {
    if (!model.link(l).part || model.link(l).parent < 0) continue;
    // walk up to the nearest body-part link, collecting the joints crossed
    std::vector<int> joints;
    int k = l;
    bool all_estimated = true;
    for (;;) {
      const Link& link = model.link(k);
      if (link.joint >= 0) {
        joints.push_back(link.joint);
        all_estimated &= model.joint(link.joint).mocap;
      }
      k = link.parent;
      if (k < 0 || model.link(k).part) break;
    }
    if (k < 0 || joints.size() != 3 || !all_estimated) continue;
    std::reverse(joints.begin(), joints.end());
    out.push_back({{joints[0], joints[1], joints[2]}});
  }
  return out;
}

ContinuityPrior::ContinuityPrior(MarkerResidual& residual, const std::vector<ThreeAxisJoint>& joints,
                                 double gain, double conditioning)
    : residual_(&residual),
      gain_(gain),
      conditioning_(conditioning),
      // orthogonal consecutive axes: sigma^2 = 1 - |sin beta|, so |cos beta| = sqrt(2 sigma^2 - sigma^4)
      lock_cosine_(std::sqrt(std::max(0.0, 2.0 * conditioning * conditioning - std::pow(conditioning, 4)))) {
  if (!(gain >= 0.0) || !std::isfinite(gain)) throw IkConfigError("ContinuityPrior: the gain must be >= 0");
  if (!(conditioning > 0.0 && conditioning < 1.0)) {
    throw IkConfigError("ContinuityPrior: the conditioning must be in (0, 1)");
  }
  if (residual.num_linear_priors() != static_cast<int>(joints.size())) {
    throw IkConfigError("ContinuityPrior: the residual has " + std::to_string(residual.num_linear_priors()) +
                        " linear prior rows for " + std::to_string(joints.size()) + " 3-axis joints");
  }
  const KinematicModel& model = residual.model();
  for (const ThreeAxisJoint& t : joints) {
    Group g;
    // the crossing signs, from the path to the distal link of the last joint
    int distal = -1;
    for (int l = 0; l < model.num_links(); ++l) {
      if (model.link(l).joint == t.joints[2]) distal = l;
    }
    if (distal < 0) throw IkConfigError("ContinuityPrior: joint " + model.joint(t.joints[2]).name + " has no link");
    for (int a = 0; a < 3; ++a) {
      const int j = t.joints[a];
      const int e = residual.EstimatedIndex(j);
      if (e < 0) throw IkConfigError("ContinuityPrior: joint " + model.joint(j).name + " is not estimated");
      double sign = 0.0;
      for (const ChainStep& s : model.PathToLink(distal)) {
        if (s.joint == j) sign = s.sign;
      }
      if (sign == 0.0) throw IkConfigError("ContinuityPrior: joint " + model.joint(j).name + " is not on the chain");
      const Joint& joint = model.joint(j);
      g.unknowns[a] = 6 + e;
      g.axes[a] = {joint.body_axis, joint.n_B[joint.body_axis] * sign, residual.lower()[6 + e], residual.upper()[6 + e]};
    }
    // the markers beyond the joint, by their squared distance from its centre (the middle axis's
    // point nearest the first axis's: where DB's three axes meet)
    const Joint& first = model.joint(t.joints[0]);
    const Joint& middle = model.joint(t.joints[1]);
    const Eigen::Vector3d w = middle.q_B - first.q_B;
    const Eigen::Vector3d c = middle.q_B - middle.n_B * middle.n_B.dot(w - first.n_B * first.n_B.dot(w));
    g.r2.assign(residual.num_markers(), 0.0);
    for (int i = 0; i < residual.num_markers(); ++i) {
      for (const ChainStep& s : model.PathToLink(residual.markers()[i].link)) {
        if (s.joint == t.joints[0]) g.r2[i] = (residual.markers()[i].p0_B - c).squaredNorm();
      }
    }
    groups_.push_back(std::move(g));
  }
  hold_.assign(groups_.size(), 0.0);
  hold_accepted_.assign(groups_.size(), 0.0);
}

double ContinuityPrior::Conditioning(int gi, const double* x, Eigen::Vector3d* v) const {
  const Group& g = groups_[gi];
  // A = [s_1 n_1, s_2 n_2, s_3 n_3], the axes in the proximal part's frame
  Eigen::Matrix3d A;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int a = 0; a < 3; ++a) {
    const BodyAxisJoint& j = g.axes[a];
    A.col(a) = j.sign * (R * Eigen::Vector3d::Unit(j.axis));
    R = R * AxisRotation(Eigen::Vector3d::Unit(j.axis), j.sign * x[g.unknowns[a]]);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(A.transpose() * A);  // ascending eigenvalues sigma^2
  if (v != nullptr) *v = eig.eigenvectors().col(0);
  return std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
}

int ContinuityPrior::Apply(const double* x_reference, double carry) {
  carry = std::clamp(carry, 0.0, 1.0);
  int applied = 0;
  for (int gi = 0; gi < num_joints(); ++gi) {
    const Group& g = groups_[gi];
    hold_[gi] = 0.0;
    if (gain_ <= 0.0) continue;
    Eigen::Vector3d v;
    const double sigma = Conditioning(gi, x_reference, &v);
    const double sigma2 = sigma * sigma;
    // the hold of the conditioning near the lock, and the one carried from the last accepted frame
    const double damping = sigma < conditioning_ ? gain_ * (conditioning_ * conditioning_ - sigma2) : 0.0;
    const double hold_sigma = damping > 0.0 ? damping / (damping + sigma2) : 0.0;
    double hold_carried = std::min(carry * hold_accepted_[gi], kMaxCarriedHold);
    if (hold_carried < kMinCarriedHold) hold_carried = 0.0;
    hold_[gi] = std::max(hold_sigma, hold_carried);
    if (hold_[gi] <= 0.0) continue;
    double K = 0.0;
    for (int i : residual_->used()) K += g.r2[i];
    if (K <= 0.0) continue;
    // s^2 = gain K (epsilon^2 - sigma^2) near the lock, K sigma^2 h / (1 - h) where the carried
    // hold is the larger
    const double s2 = hold_sigma >= hold_carried ? K * damping : K * sigma2 * hold_carried / (1.0 - hold_carried);
    const Eigen::Vector3d reference(x_reference[g.unknowns[0]], x_reference[g.unknowns[1]], x_reference[g.unknowns[2]]);
    residual_->SetLinearPrior(gi, g.unknowns, std::sqrt(s2) * v, reference);
    ++applied;
  }
  return applied;
}

void ContinuityPrior::Accept() { hold_accepted_ = hold_; }

void ContinuityPrior::Reset() {
  std::fill(hold_.begin(), hold_.end(), 0.0);
  std::fill(hold_accepted_.begin(), hold_accepted_.end(), 0.0);
}

void ContinuityPrior::NearestBranch(const double* x_reference, double* x) {
  for (const Group& g : groups_) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    for (int a = 0; a < 3; ++a) R = R * AxisRotation(Eigen::Vector3d::Unit(g.axes[a].axis), g.axes[a].sign * x[g.unknowns[a]]);
    const std::array<double, 3> reference = {x_reference[g.unknowns[0]], x_reference[g.unknowns[1]],
                                             x_reference[g.unknowns[2]]};
    std::array<double, 3> theta{};
    if (!SolveBodyAxisJoints(g.axes, R, theta, reference, lock_cosine_)) continue;
    for (int a = 0; a < 3; ++a) x[g.unknowns[a]] = theta[a];
  }
}

}  // namespace mimic
