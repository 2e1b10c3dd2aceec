#pragma once
// Test helper: an independent check of joint-space paths with MuJoCo's own collision pipeline
// (mj_fwdPosition: broad phase, narrow phase, MuJoCo's filters), dropping contacts between the
// adjacent body pairs listed here by name (the documented exclusion list of CollisionChecker, not
// the list the checker derives). Paths are sampled so that no joint moves more than 1 deg between
// samples, and every sample must be within DB's limits with no penetration.
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/kinematics/kinematic_model.h"
#include "sim/mujoco_model.h"

namespace mimic::testing {

constexpr double kDenseStep = 3.14159265358979323846 / 180.0;  // 1 deg (rad)

// The 14 adjacent body pairs of DB that are never checked (CollisionChecker's file comment).
inline const std::vector<std::pair<std::string, std::string>>& DbExcludedBodyPairs() {
  static const std::vector<std::pair<std::string, std::string>> pairs = {
      {"pelvis", "torso"},           {"torso", "head"},
      {"torso", "l_upper_arm"},      {"l_upper_arm", "l_lower_arm"},
      {"l_lower_arm", "l_hand"},     {"torso", "r_upper_arm"},
      {"r_upper_arm", "r_lower_arm"}, {"r_lower_arm", "r_hand"},
      {"pelvis", "l_upper_leg"},     {"l_upper_leg", "l_lower_leg"},
      {"l_lower_leg", "l_foot"},     {"pelvis", "r_upper_leg"},
      {"r_upper_leg", "r_lower_leg"}, {"r_lower_leg", "r_foot"},
  };
  return pairs;
}

class DenseChecker {
 public:
  explicit DenseChecker(const KinematicModel& db, const std::string& model_path = DbUrdfPath())
      : db_(db), m_(LoadMujocoModel(model_path)), d_(mj_makeData(m_.get())) {
    for (const Joint& j : db.joints()) qadr_.push_back(m_->jnt_qposadr[mj_name2id(m_.get(), mjOBJ_JOINT, j.name.c_str())]);
    for (const auto& [a, b] : DbExcludedBodyPairs()) {
      const int ia = mj_name2id(m_.get(), mjOBJ_BODY, a.c_str()), ib = mj_name2id(m_.get(), mjOBJ_BODY, b.c_str());
      excluded_.insert({std::min(ia, ib), std::max(ia, ib)});
    }
  }

  // The penetrating, non-excluded body pairs at q ("a-b" names), from MuJoCo's collision pipeline.
  std::set<std::string> Collisions(const Eigen::VectorXd& q) {
    for (size_t j = 0; j < qadr_.size(); ++j) d_->qpos[qadr_[j]] = q[j];
    mj_fwdPosition(m_.get(), d_.get());
    std::set<std::string> found;
    for (int c = 0; c < d_->ncon; ++c) {
      const mjContact& con = d_->contact[c];
      if (!(con.dist < 0.0)) continue;
      int b1 = m_->geom_bodyid[con.geom1], b2 = m_->geom_bodyid[con.geom2];
      if (b1 > b2) std::swap(b1, b2);
      if (excluded_.count({b1, b2})) continue;
      found.insert(std::string(mj_id2name(m_.get(), mjOBJ_BODY, b1)) + "-" + mj_id2name(m_.get(), mjOBJ_BODY, b2));
    }
    return found;
  }

  // Samples of the piecewise-linear path through `waypoints`, no joint moving more than 1 deg
  // between consecutive samples (both ends of every segment included).
  static std::vector<Eigen::VectorXd> DenseSamples(const std::vector<Eigen::VectorXd>& waypoints) {
    std::vector<Eigen::VectorXd> out{waypoints.front()};
    for (size_t i = 0; i + 1 < waypoints.size(); ++i) {
      const Eigen::VectorXd dq = waypoints[i + 1] - waypoints[i];
      const int n = std::max(1, static_cast<int>(std::ceil(dq.cwiseAbs().maxCoeff() / kDenseStep)));
      for (int k = 1; k <= n; ++k) out.push_back(waypoints[i] + (static_cast<double>(k) / n) * dq);
    }
    return out;
  }

  // "" when every dense sample of the path is within DB's limits and free of penetration;
  // otherwise the first problem.
  std::string CheckPath(const std::vector<Eigen::VectorXd>& waypoints) {
    const std::vector<Eigen::VectorXd> samples = DenseSamples(waypoints);
    for (size_t s = 0; s < samples.size(); ++s) {
      const Eigen::VectorXd& q = samples[s];
      for (int j = 0; j < db_.num_joints(); ++j)
        if (q[j] < db_.joint(j).lower || q[j] > db_.joint(j).upper)
          return "sample " + std::to_string(s) + ": " + db_.joint(j).name + " outside its limits";
      const std::set<std::string> hits = Collisions(q);
      if (!hits.empty()) return "sample " + std::to_string(s) + ": contact " + *hits.begin();
    }
    return "";
  }

  const mjModel& model() const { return *m_; }

 private:
  const KinematicModel& db_;
  MjModelPtr m_;
  MjDataPtr d_;
  std::vector<int> qadr_;
  std::set<std::pair<int, int>> excluded_;
};

// DB posture with the named joints set (degrees), all others 0.
inline Eigen::VectorXd Posture(const KinematicModel& db, const std::vector<std::pair<std::string, double>>& deg) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(db.num_joints());
  for (const auto& [name, value] : deg) q[db.JointIndex(name)] = value * 3.14159265358979323846 / 180.0;
  return q;
}

}  // namespace mimic::testing
