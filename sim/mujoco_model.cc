#include "sim/mujoco_model.h"
#include "core/resources/resource_path.h"

#include <array>
#include <fstream>

namespace mimic {

MjModelPtr LoadMujocoModel(const std::string& path) {
  if (!std::ifstream(path)) throw MujocoLoadError(path + ": cannot open the model file");
  std::array<char, 1024> error{};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
  if (!m) throw MujocoLoadError(path + ": MuJoCo could not load the model: " + error.data());
  return MjModelPtr(m);
}

std::string DbUrdfPath() { return ResourcePath("sim/db/db.urdf"); }

MjModelPtr LoadDbMujocoModel() { return LoadMujocoModel(DbUrdfPath()); }

}  // namespace mimic
