#include "sim/planning/collision_checker.h"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <utility>

namespace mimic {
namespace {

// Whether a geom can collide with anything (MuJoCo's contype/conaffinity bits).
bool Collidable(const mjModel& m, int g) { return m.geom_contype[g] != 0 || m.geom_conaffinity[g] != 0; }

// The nearest ancestor of `body` with a collidable geom, skipping bodies without one; 0 (the world)
// when there is none.
int CollidableAncestor(const mjModel& m, const std::vector<bool>& has_shape, int body) {
  int b = m.body_parentid[body];
  while (b > 0 && !has_shape[b]) b = m.body_parentid[b];
  return b;
}

std::string BodyName(const mjModel& m, int body) {
  const char* name = mj_id2name(&m, mjOBJ_BODY, body);
  return name ? std::string(name) : "body" + std::to_string(body);
}

}  // namespace

CollisionChecker::CollisionChecker(const KinematicModel& kinematics)
    : CollisionChecker(kinematics, DbUrdfPath()) {}

CollisionChecker::CollisionChecker(const KinematicModel& kinematics, const std::string& model_path)
    : model_(LoadMujocoModel(model_path)),
      data_(mj_makeData(model_.get())),
      contacts_(mjMAXCONPAIR) {
  const mjModel& m = *model_;
  if (!data_) throw MujocoLoadError(model_path + ": MuJoCo could not allocate mjData");

  // qpos address of each joint of the posture vector, by name
  for (const Joint& joint : kinematics.joints()) {
    const int id = mj_name2id(&m, mjOBJ_JOINT, joint.name.c_str());
    if (id < 0) throw ModelError(model_path + ": the model has no joint '" + joint.name + "'");
    if (m.jnt_type[id] != mjJNT_HINGE)
      throw ModelError(model_path + ": joint '" + joint.name + "' is not a hinge joint");
    qpos_address_.push_back(m.jnt_qposadr[id]);
  }

  // bodies with a collidable geom; bodies that are not links of the kinematic model are obstacles
  std::vector<bool> has_shape(m.nbody, false);
  for (int g = 0; g < m.ngeom; ++g)
    if (Collidable(m, g)) has_shape[m.geom_bodyid[g]] = true;
  for (int b = 0; b < m.nbody; ++b)
    if (has_shape[b] && kinematics.LinkIndex(BodyName(m, b)) < 0) obstacle_bodies_.push_back(BodyName(m, b));

  // adjacent body pairs: a body and its nearest collidable ancestor
  std::set<std::pair<int, int>> adjacent;
  for (int b = 1; b < m.nbody; ++b) {
    if (!has_shape[b]) continue;
    const int a = CollidableAncestor(m, has_shape, b);
    if (a <= 0) continue;
    adjacent.insert({std::min(a, b), std::max(a, b)});
  }
  for (const auto& [a, b] : adjacent) excluded_body_pairs_.push_back({BodyName(m, a), BodyName(m, b)});

  // body pairs the model itself excludes (MJCF <exclude>): signature (body1 + 1) << 16 + body2 + 1
  std::set<std::pair<int, int>> model_excluded;
  for (int e = 0; e < m.nexclude; ++e) {
    const int sig = m.exclude_signature[e];
    const int b1 = (sig >> 16) - 1, b2 = (sig & 0xFFFF) - 1;
    model_excluded.insert({std::min(b1, b2), std::max(b1, b2)});
  }

  // the checked geom pairs, each ordered as mjCOLLISIONFUNC wants (lower geom type first)
  for (int g1 = 0; g1 < m.ngeom; ++g1) {
    for (int g2 = g1 + 1; g2 < m.ngeom; ++g2) {
      const int b1 = m.geom_bodyid[g1], b2 = m.geom_bodyid[g2];
      const std::pair<int, int> bodies{std::min(b1, b2), std::max(b1, b2)};
      if (b1 == b2 || m.body_weldid[b1] == m.body_weldid[b2]) continue;
      if (!(m.geom_contype[g1] & m.geom_conaffinity[g2]) && !(m.geom_contype[g2] & m.geom_conaffinity[g1])) continue;
      if (adjacent.count(bodies) || model_excluded.count(bodies)) continue;
      GeomPair pair{g1, g2, nullptr};
      if (m.geom_type[g1] > m.geom_type[g2]) std::swap(pair.g1, pair.g2);
      pair.collide = mjCOLLISIONFUNC[m.geom_type[pair.g1]][m.geom_type[pair.g2]];
      if (!pair.collide) continue;  // MuJoCo has no test for this pair of types (e.g. plane-plane)
      pairs_.push_back(pair);
    }
  }
}

void CollisionChecker::SetPosture(const double* q) {
  for (size_t j = 0; j < qpos_address_.size(); ++j) data_->qpos[qpos_address_[j]] = q[j];
  mj_kinematics(model_.get(), data_.get());
}

int CollisionChecker::Collide(const GeomPair& pair, double margin) {
  const mjModel& m = *model_;
  // bounding spheres first, as MuJoCo's broad phase does
  const mjtNum* p1 = data_->geom_xpos + 3 * pair.g1;
  const mjtNum* p2 = data_->geom_xpos + 3 * pair.g2;
  const double dx = p1[0] - p2[0], dy = p1[1] - p2[1], dz = p1[2] - p2[2];
  const double reach = m.geom_rbound[pair.g1] + m.geom_rbound[pair.g2] + margin;
  if (dx * dx + dy * dy + dz * dz > reach * reach) return 0;
  const int n = pair.collide(model_.get(), data_.get(), contacts_.data(), pair.g1, pair.g2, margin);
  // MuJoCo's narrow phase may report contacts up to the margin; keep those strictly within it
  int kept = 0;
  for (int k = 0; k < n; ++k)
    if (contacts_[k].dist < margin) contacts_[kept++] = contacts_[k];
  return kept;
}

bool CollisionChecker::IsFree(const double* q, double margin) {
  SetPosture(q);
  for (const GeomPair& pair : pairs_)
    if (Collide(pair, margin) > 0) return false;
  return true;
}

bool CollisionChecker::IsFree(const double* q, double margin, int* body1, int* body2) {
  SetPosture(q);
  *body1 = *body2 = -1;
  for (const GeomPair& pair : pairs_) {
    if (Collide(pair, margin) > 0) {
      *body1 = model_->geom_bodyid[pair.g1];
      *body2 = model_->geom_bodyid[pair.g2];
      return false;
    }
  }
  return true;
}

bool CollisionChecker::IsFree(const Eigen::Ref<const Eigen::VectorXd>& q, double margin) {
  if (q.size() != num_joints())
    throw std::invalid_argument("CollisionChecker: posture has " + std::to_string(q.size()) + " joint angles, expected " +
                                std::to_string(num_joints()));
  return IsFree(q.data(), margin);
}

std::vector<ShapeContact> CollisionChecker::Contacts(const Eigen::Ref<const Eigen::VectorXd>& q, double margin) {
  if (q.size() != num_joints())
    throw std::invalid_argument("CollisionChecker: posture has " + std::to_string(q.size()) + " joint angles, expected " +
                                std::to_string(num_joints()));
  const mjModel& m = *model_;
  SetPosture(q.data());
  std::vector<ShapeContact> found;
  for (const GeomPair& pair : pairs_) {
    const int n = Collide(pair, margin);
    if (n == 0) continue;
    // the deepest contact of this pair
    int deepest = 0;
    for (int k = 1; k < n; ++k)
      if (contacts_[k].dist < contacts_[deepest].dist) deepest = k;
    const mjContact& c = contacts_[deepest];
    // report the pair in body order
    int g1 = pair.g1, g2 = pair.g2;
    if (m.geom_bodyid[g1] > m.geom_bodyid[g2]) std::swap(g1, g2);
    ShapeContact contact;
    contact.body1 = BodyName(m, m.geom_bodyid[g1]);
    contact.body2 = BodyName(m, m.geom_bodyid[g2]);
    contact.geom1 = g1;
    contact.geom2 = g2;
    contact.distance = c.dist;
    contact.p_pelvis_contact = Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
    found.push_back(std::move(contact));
  }
  std::sort(found.begin(), found.end(),
            [](const ShapeContact& a, const ShapeContact& b) { return a.distance < b.distance; });
  return found;
}

double CollisionChecker::Clearance(const Eigen::Ref<const Eigen::VectorXd>& q, double cap) {
  const std::vector<ShapeContact> near = Contacts(q, cap);
  return near.empty() ? cap : near.front().distance;
}

}  // namespace mimic
