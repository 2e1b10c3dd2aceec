#pragma once
/// Loading DB (a URDF) into MuJoCo 2.2, with ownership and clear errors.

#include <memory>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

namespace mimic {

/// Thrown when MuJoCo cannot load a model; the message names the file and MuJoCo's reason.
class MujocoLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// Loads a URDF or MJCF file with mj_loadXML. The URDF root link (DB's pelvis) is fixed to the world.
/// Throws MujocoLoadError naming `path` and MuJoCo's message.
MjModelPtr LoadMujocoModel(const std::string& path);

/// The DB model of this source tree (sim/db/db.urdf).
MjModelPtr LoadDbMujocoModel();

/// The path of the DB URDF of this source tree.
std::string DbUrdfPath();

}  // namespace mimic
