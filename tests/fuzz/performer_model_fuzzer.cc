// libFuzzer target for the YAML loaders of user files under core/model: the performer model
// (LoadPerformerModel) and the reference pose (ReferencePose with a file). Each input is one file
// (held in a memfd, so no disk is touched), given to the model loader when it holds the model's
// version key and to the pose loader otherwise. Any input must give the loader's
// documented error (PerformerModelError; std::invalid_argument for the pose) whose message names
// the file, or a consistent result: a model with uniquely named markers at finite positions,
// finite part frames with rotations, finite axis points and human limits in order; a pose of one
// finite angle per joint inside its human limits. Anything else (a crash, a sanitizer report,
// another exception such as YAML::Exception) is a finding. Built and run by
// tests/fuzz/run_fuzzer.sh model, not by ctest.

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/model/performer_model.h"
#include "core/model/reference_pose.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

using mimic::fuzz::Finding;

constexpr double kRotationTolerance = 1e-9;

void CheckModel(const mimic::PerformerModel& model, const mimic::KinematicModel& db) {
  if (model.markers.empty()) Finding("a model without markers");
  std::set<std::string> names;
  for (const mimic::ModelMarker& m : model.markers) {
    if (!names.insert(m.name).second) Finding("a marker named twice");
    if (!m.y_part.allFinite()) Finding("a marker position not finite");
  }
  const mimic::KinematicModel& k = model.kinematics;
  if (k.num_joints() != db.num_joints() || k.num_links() != db.num_links()) Finding("not DB's structure");
  for (const mimic::BodyPart p : mimic::AllBodyParts()) {
    const Eigen::Isometry3d& G = k.G(p);
    if (!G.matrix().allFinite()) Finding("a part frame not finite");
    if (!(G.linear().transpose() * G.linear()).isIdentity(kRotationTolerance)) Finding("a part frame not a rotation");
  }
  if (!model.X_world_B_zero.matrix().allFinite()) Finding("body_frame_in_zero_trial not finite");
  for (const mimic::Joint& j : k.joints()) {
    if (!j.q_B.allFinite()) Finding("an axis point not finite");
    if (!(std::isfinite(j.human_lower) && std::isfinite(j.human_upper) && j.human_lower < j.human_upper)) {
      Finding("human limits not finite and in order");
    }
  }
  for (const auto& [name, chain] : model.chains) {
    if (!std::isfinite(chain.rms_residual)) Finding("a chain residual not finite");
  }
}

void CheckPose(const Eigen::VectorXd& theta, const mimic::KinematicModel& db) {
  if (theta.size() != db.num_joints()) Finding("a pose of the wrong size");
  for (int j = 0; j < db.num_joints(); ++j) {
    if (!(std::isfinite(theta[j]) && theta[j] >= db.joint(j).human_lower && theta[j] <= db.joint(j).human_upper)) {
      Finding("a pose angle not finite or outside the human limits");
    }
  }
}

/// The one memfd the inputs are written to, and its path.
struct InputFile {
  int fd = memfd_create("fuzz.yaml", 0);
  std::string path = "/proc/self/fd/" + std::to_string(fd);

  void Write(const std::uint8_t* data, std::size_t size) const {
    if (fd < 0 || ftruncate(fd, 0) != 0) Finding("cannot reset the memfd");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) Finding("cannot write the memfd");
      done += static_cast<std::size_t>(n);
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const mimic::KinematicModel db = mimic::KinematicModel::Db();
  static const InputFile file;
  file.Write(data, size);
  // a file with the model's version key goes to the model loader, any other to the pose loader
  // (each YAML parse is most of an execution's cost)
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (text.find("mimic_performer_model") != std::string_view::npos) {
    try {
      CheckModel(mimic::LoadPerformerModel(file.path, db), db);
    } catch (const mimic::PerformerModelError& e) {
      mimic::fuzz::CheckMessage(e.what(), file.path);  // a clear error is a fine answer to a bad file
    }
  } else {
    try {
      CheckPose(mimic::ReferencePose(db, file.path), db);
    } catch (const std::invalid_argument& e) {
      mimic::fuzz::CheckMessage(e.what(), file.path);
    }
  }
  return 0;
}
