#include "core/kinematics/kinematic_model.h"
#include "core/resources/resource_path.h"

#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

namespace mimic {
namespace {

constexpr double kAxisTolerance = 1e-6;  // |n - e_k| allowed for "parallel to a body axis"
constexpr double kDegToRad = M_PI / 180.0;

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The names of the <joint> elements directly under <robot>, in file order (urdfdom keeps joints in a
// map and loses it).
std::vector<std::string> JointOrder(const std::string& xml, const std::string& source) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw ModelError(source + ": not well-formed XML: " + (doc.ErrorStr() ? doc.ErrorStr() : "?"));
  }
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) throw ModelError(source + ": no <robot> element");
  std::vector<std::string> names;
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    if (name) names.emplace_back(name);
  }
  return names;
}

struct LimitsEntry {
  double human_lower, human_upper, acceleration;
  bool mocap;
};

std::map<std::string, LimitsEntry> ReadLimits(const std::string& path) {
  std::map<std::string, LimitsEntry> out;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ModelError(path + ": cannot read the limits file: " + e.what());
  }
  const YAML::Node joints = root["joints"];
  if (!joints || !joints.IsMap()) throw ModelError(path + ": no 'joints' map");
  for (const auto& kv : joints) {
    const std::string name = kv.first.as<std::string>();
    const YAML::Node& e = kv.second;
    try {
      const YAML::Node h = e["human"];
      if (!h || !h.IsSequence() || h.size() != 2) {
        throw ModelError(path + ": joints." + name + ".human: expected [lower, upper] in degrees");
      }
      LimitsEntry entry{h[0].as<double>() * kDegToRad, h[1].as<double>() * kDegToRad,
                        e["db_acceleration"] ? e["db_acceleration"].as<double>() : 0.0,
                        e["mocap"] ? e["mocap"].as<bool>() : true};
      if (!(entry.human_lower < entry.human_upper)) {
        throw ModelError(path + ": joints." + name + ".human: lower limit is not below upper limit");
      }
      if (entry.acceleration < 0.0) {
        throw ModelError(path + ": joints." + name + ".db_acceleration: negative");
      }
      out[name] = entry;
    } catch (const YAML::Exception& ex) {
      throw ModelError(path + ": joints." + name + ": " + ex.what());
    }
  }
  return out;
}

}  // namespace

std::array<int, 2> Joint::free_axes() const {
  switch (body_axis) {
    case 0: return {1, 2};
    case 1: return {0, 2};
    default: return {0, 1};
  }
}

KinematicModel KinematicModel::FromUrdfFile(const std::string& urdf_path, const std::string& limits_yaml) {
  return FromUrdfString(ReadFile(urdf_path), urdf_path, limits_yaml);
}

KinematicModel KinematicModel::Db() {
  return FromUrdfFile(ResourcePath("sim/db/db.urdf"),
                      ResourcePath("sim/db/limits.yaml"));
}

KinematicModel KinematicModel::FromUrdfString(const std::string& urdf_xml, const std::string& source,
                                              const std::string& limits_yaml) {
  const std::vector<std::string> order = JointOrder(urdf_xml, source);
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw ModelError(source + ": urdfdom could not parse the URDF (see its message above)");
  if (!urdf->getRoot()) throw ModelError(source + ": the URDF has no root link");

  // Joint types: only revolute and fixed are part of DB's structure.
  for (const auto& [name, j] : urdf->joints_) {
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::FIXED) {
      static const char* kTypes[] = {"unknown", "revolute", "continuous", "prismatic",
                                     "floating", "planar", "fixed"};
      const int t = static_cast<int>(j->type);
      throw ModelError(source + ": joint '" + name + "' is of type '" +
                       (t >= 0 && t <= 6 ? kTypes[t] : "?") + "'; only revolute and fixed joints are supported");
    }
    if (j->type == urdf::Joint::REVOLUTE && !j->limits) {
      throw ModelError(source + ": joint '" + name + "' has no <limit>");
    }
  }

  // Link frames at zero configuration, relative to the URDF root, walking the URDF tree.
  std::map<std::string, Eigen::Isometry3d> X_root_link;
  std::deque<urdf::LinkConstSharedPtr> todo{urdf->getRoot()};
  X_root_link[urdf->getRoot()->name] = Eigen::Isometry3d::Identity();
  while (!todo.empty()) {
    const urdf::LinkConstSharedPtr l = todo.front();
    todo.pop_front();
    for (const auto& cj : l->child_joints) {
      X_root_link[cj->child_link_name] = X_root_link[l->name] * ToIsometry(cj->parent_to_joint_origin_transform);
      todo.push_back(urdf->getLink(cj->child_link_name));
    }
  }
  const auto torso_it = X_root_link.find(std::string(BodyPartName(BodyPart::kTorso)));
  if (torso_it == X_root_link.end()) throw ModelError(source + ": no link named 'torso' (the body frame B)");
  const Eigen::Isometry3d X_B_root = torso_it->second.inverse();

  KinematicModel model;

  // Joints in file order, expressed in B.
  std::map<std::string, LimitsEntry> limits;
  if (!limits_yaml.empty()) limits = ReadLimits(limits_yaml);
  std::map<std::string, int> joint_index;
  for (const std::string& name : order) {
    const urdf::JointConstSharedPtr j = urdf->getJoint(name);
    if (!j || j->type != urdf::Joint::REVOLUTE) continue;
    const Eigen::Isometry3d X_B_child = X_B_root * X_root_link.at(j->child_link_name);
    Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
    if (axis.norm() < 1e-9) throw ModelError(source + ": joint '" + name + "' has a zero axis");
    Joint out;
    out.name = name;
    out.n_B = (X_B_child.linear() * axis.normalized());
    int k;
    out.n_B.cwiseAbs().maxCoeff(&k);
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = out.n_B[k] > 0 ? 1.0 : -1.0;
    if ((out.n_B - e).norm() > kAxisTolerance) {
      std::ostringstream msg;
      msg << source << ": joint '" << name << "': axis (" << out.n_B.transpose()
          << ") in the body frame is not parallel to a body axis (x, y or z) at zero configuration";
      throw ModelError(msg.str());
    }
    out.n_B = e;
    out.body_axis = k;
    out.q_B = X_B_child.translation();
    out.q_B[k] = 0.0;  // the coordinate along the axis drops out (Eq. 8)
    out.lower = j->limits->lower;
    out.upper = j->limits->upper;
    out.velocity = j->limits->velocity;
    out.effort = j->limits->effort;
    if (!(out.lower < out.upper)) {
      throw ModelError(source + ": joint '" + name + "': lower limit is not below upper limit");
    }
    out.human_lower = out.lower;
    out.human_upper = out.upper;
    if (!limits_yaml.empty()) {
      const auto it = limits.find(name);
      if (it == limits.end()) throw ModelError(limits_yaml + ": joint '" + name + "' is missing");
      out.human_lower = it->second.human_lower;
      out.human_upper = it->second.human_upper;
      out.acceleration = it->second.acceleration;
      out.mocap = it->second.mocap;
    }
    joint_index[name] = static_cast<int>(model.joints_.size());
    model.joints_.push_back(out);
  }
  for (const auto& [name, entry] : limits) {
    if (!joint_index.count(name)) throw ModelError(limits_yaml + ": joint '" + name + "' is not in " + source);
  }

  // Re-root the tree at the torso: breadth-first over links, crossing joints either way.
  std::map<std::string, int> link_index;
  std::deque<std::pair<std::string, int>> queue{{"torso", -1}};
  std::map<std::string, bool> seen{{"torso", true}};
  while (!queue.empty()) {
    auto [name, parent] = queue.front();
    queue.pop_front();
    Link link;
    link.name = name;
    link.parent = parent;
    link.X_B_link0 = X_B_root * X_root_link.at(name);
    link.part = BodyPartFromName(name);
    const urdf::LinkConstSharedPtr ul = urdf->getLink(name);
    if (parent >= 0) {
      const std::string& pname = model.links_[parent].name;
      // The joint between parent and this link, in either URDF direction.
      urdf::JointConstSharedPtr j = ul->parent_joint;
      if (j && j->parent_link_name == pname) {
        link.joint_sign = 1.0;
      } else {
        j = urdf->getLink(pname)->parent_joint;
        link.joint_sign = -1.0;
      }
      link.joint = (j->type == urdf::Joint::REVOLUTE) ? joint_index.at(j->name) : -1;
    }
    const int index = static_cast<int>(model.links_.size());
    link_index[name] = index;
    model.links_.push_back(link);
    // Neighbours: URDF children and the URDF parent.
    std::vector<std::string> next;
    for (const auto& cj : ul->child_joints) next.push_back(cj->child_link_name);
    if (ul->parent_joint) next.push_back(ul->parent_joint->parent_link_name);
    for (const std::string& n : next) {
      if (!seen[n]) {
        seen[n] = true;
        queue.emplace_back(n, index);
      }
    }
  }
  model.root_link_ = link_index.at(urdf->getRoot()->name);

  // Paths from the torso to every link.
  model.paths_.resize(model.links_.size());
  for (size_t i = 1; i < model.links_.size(); ++i) {
    const Link& l = model.links_[i];
    model.paths_[i] = model.paths_[l.parent];
    if (l.joint >= 0) model.paths_[i].push_back({l.joint, l.joint_sign});
  }

  // Body parts.
  for (BodyPart p : AllBodyParts()) {
    const auto it = link_index.find(std::string(BodyPartName(p)));
    if (it == link_index.end()) {
      throw ModelError(source + ": no link named '" + std::string(BodyPartName(p)) + "' (a body part of Eq. 3)");
    }
    model.part_link_[static_cast<int>(p)] = it->second;
  }
  return model;
}

int KinematicModel::JointIndex(const std::string& name) const {
  for (int i = 0; i < num_joints(); ++i) {
    if (joints_[i].name == name) return i;
  }
  return -1;
}

int KinematicModel::LinkIndex(const std::string& name) const {
  for (int i = 0; i < num_links(); ++i) {
    if (links_[i].name == name) return i;
  }
  return -1;
}

std::vector<int> KinematicModel::ChainJoints(Chain chain) const {
  // Joints on the path to the chain's distal parts that are not on the path to its parent part.
  const auto& parent_path = PathToPart(ChainParent(chain));
  std::vector<int> out;
  for (BodyPart p : ChainParts(chain)) {
    for (const ChainStep& s : PathToPart(p)) {
      bool in_parent = false;
      for (const ChainStep& ps : parent_path) in_parent |= (ps.joint == s.joint);
      bool have = false;
      for (int j : out) have |= (j == s.joint);
      if (!in_parent && !have) out.push_back(s.joint);
    }
  }
  return out;
}

void KinematicModel::SetAxisPoint(int j, const Eigen::Vector3d& q_B) {
  joints_[j].q_B = q_B;
  joints_[j].q_B[joints_[j].body_axis] = 0.0;
}

void KinematicModel::SetPartFrame(BodyPart part, const Eigen::Isometry3d& X_B_part) {
  links_[PartLink(part)].X_B_link0 = X_B_part;
}

void KinematicModel::SetHumanLimits(int j, double lower, double upper) {
  joints_[j].human_lower = lower;
  joints_[j].human_upper = upper;
}

}  // namespace mimic
