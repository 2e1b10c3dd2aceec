#include "core/model/reference_pose.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace mimic {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

void SetShoulders(const KinematicModel& model, double abduction, Eigen::VectorXd& theta) {
  for (const char* name : {"l_shoulder_abd", "r_shoulder_abd"}) {
    const int j = model.JointIndex(name);
    if (j < 0) throw std::invalid_argument(std::string("reference pose: the model has no joint ") + name);
    theta[j] = abduction;
  }
}

}  // namespace

Eigen::VectorXd ReferencePose(const KinematicModel& model, const std::string& name_or_file) {
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(model.num_joints());
  if (name_or_file == "zero") return theta;
  if (name_or_file == "tpose") {
    SetShoulders(model, 90.0 * kDegToRad, theta);
    return theta;
  }
  if (name_or_file == "apose") {
    SetShoulders(model, 45.0 * kDegToRad, theta);
    return theta;
  }
  if (!std::filesystem::exists(name_or_file)) {
    throw std::invalid_argument("reference pose '" + name_or_file +
                                "': neither zero, tpose, apose nor an existing YAML file");
  }
  YAML::Node loaded;
  try {
    loaded = YAML::LoadFile(name_or_file);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(name_or_file + ": not a readable YAML file: " + e.what());
  }
  // read through a const node, of a map only: operator[] throws YAML::BadSubscript on a scalar
  const YAML::Node& root = loaded;
  if (!root.IsMap()) throw std::invalid_argument(name_or_file + ": expected a map with joints: {name: degrees}");
  const YAML::Node joints = root["joints"];
  if (!joints || !joints.IsMap()) throw std::invalid_argument(name_or_file + ": joints: missing (a map name: degrees)");
  for (const auto& kv : joints) {
    if (!kv.first.IsScalar()) throw std::invalid_argument(name_or_file + ": joints: a key that is a list or map, not a joint name");
    const std::string name = kv.first.Scalar();
    const int j = model.JointIndex(name);
    if (j < 0) throw std::invalid_argument(name_or_file + ": joints." + name + ": not a joint of the model");
    double deg;
    try {
      deg = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(name_or_file + ": joints." + name + ": not a number");
    }
    const double rad = deg * kDegToRad;
    const Joint& jt = model.joint(j);
    if (!std::isfinite(rad) || rad < jt.human_lower || rad > jt.human_upper) {
      throw std::invalid_argument(name_or_file + ": joints." + name + ": " + std::to_string(deg) +
                                  " deg is outside the human limits");
    }
    theta[j] = rad;
  }
  return theta;
}

}  // namespace mimic
