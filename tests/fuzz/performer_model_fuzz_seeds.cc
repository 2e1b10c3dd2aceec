// Writes small files to seed the performer-model and reference-pose fuzzer's corpus: performer
// models saved by SavePerformerModel (DB's structure, three markers per part, with and without
// the optional sections), each loaded back, and reference poses. Usage: performer_model_fuzz_seeds DIR

#include <cstdio>
#include <fstream>
#include <string>

#include "core/model/performer_model.h"
#include "core/model/reference_pose.h"

namespace {

mimic::PerformerModel Model(const mimic::KinematicModel& db, bool optional_sections) {
  mimic::PerformerModel model;
  model.name = "seed";
  model.kinematics = db;
  for (const mimic::BodyPart p : mimic::AllBodyParts()) {
    for (int i = 0; i < 3; ++i) {
      model.markers.push_back({std::string(mimic::BodyPartName(p)) + "_" + std::to_string(i), p,
                               Eigen::Vector3d(0.01 * i, 0.02 - 0.01 * i, 0.005 * i)});
    }
  }
  model.source = {.zero_file = "zero.c3d", .zero_first = 1, .zero_last = 100, .reference_pose = "tpose",
                  .markerset = "synthetic"};
  if (optional_sections) {
    model.source.rom_file = "rom.c3d";
    model.source.rom_first = 5;
    model.source.rom_last = 900;
    model.source.reused_model = "earlier.yaml";
    model.chains["l_arm"] = {.frames_used = 800, .frames_skipped = 3, .rms_residual = 0.004, .iterations = 12,
                             .termination = "CONVERGENCE"};
    model.solver_report = "seed";
    model.X_world_B_zero.translation() << 0.1, 0.2, 1.4;
  }
  return model;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  int written = 0;
  for (const bool optional_sections : {false, true}) {
    const std::string path = dir + "/seed_model" + (optional_sections ? "_full" : "") + ".yaml";
    mimic::SavePerformerModel(Model(db, optional_sections), path);
    mimic::LoadPerformerModel(path, db);  // throws (and fails the set-up) for a seed it refuses
    ++written;
  }
  const char* const poses[] = {"joints: {l_shoulder_abd: 90, r_shoulder_abd: 90}\n",
                               "joints:\n  l_shoulder_abd: 45\n  r_shoulder_abd: 45.5\n"};
  for (int i = 0; i < 2; ++i) {
    const std::string path = dir + "/seed_pose_" + std::to_string(i) + ".yaml";
    std::ofstream(path, std::ios::binary) << poses[i];
    mimic::ReferencePose(db, path);
    ++written;
  }
  std::printf("performer_model_fuzz_seeds: wrote %d files to %s\n", written, dir.c_str());
  return 0;
}
