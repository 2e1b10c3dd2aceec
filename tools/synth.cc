// mimic-synth: writes the synthetic performer's trials (C3D) and their truth, mimic's bundled
// default clip. The build runs it into build/data/synthetic/.
#include <filesystem>
#include <iostream>
#include <string>

#include "core/capture/c3d_writer.h"
#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"
#include "core/resources/resource_path.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-synth --out DIR [--dance-seconds S] [--rom-seconds S] [--rate HZ]
                   [--performer SEED] [--capped-rom]
       mimic-synth --help

Writes the synthetic performer (DB's structure scaled to a 1.74 m person, 46 markers) and its
trials into DIR:
  zero.c3d, tpose.c3d   3 s standing in DB's zero pose / in a T-pose, swaying about the ankles
  rom.c3d               range of motion: head, torso, each arm, each leg in turn, then all; the
                        shoulders to 180 deg flexion and abduction (--capped-rom: 120 and 75 deg)
  dance.c3d             an expressive dance-like sequence (default 64 s), the default clip
  truth.yaml            the true performer model (the format mimic-calibrate writes)
  truth.urdf            the true model as a URDF
  *_truth.csv           per trial: frame, time, root pose, the 30 joint angles
Marker positions are exact (no noise, no occlusion): the replayer adds those.
--performer SEED (> 0) writes a random performer instead: height 1.55-1.95 m, every segment
+-10 % on each side independently, every mocap axis up to 15 mm off its link origin, limb markers
3-6 cm off the bone.
)";

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  double dance_seconds = 64.0, rom_seconds = 20.0, rate = 120.0;
  uint64_t performer = 0;
  bool capped_rom = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto number = [&]() {
      if (i + 1 >= argc) {
        std::cerr << "mimic-synth: " << a << " needs a value\n";
        std::exit(2);
      }
      const double v = std::atof(argv[++i]);
      if (!(v > 0)) {
        std::cerr << "mimic-synth: " << a << " must be positive\n";
        std::exit(2);
      }
      return v;
    };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--dance-seconds") {
      dance_seconds = number();
    } else if (a == "--rom-seconds") {
      rom_seconds = number();
    } else if (a == "--rate") {
      rate = number();
    } else if (a == "--performer") {
      performer = static_cast<uint64_t>(number());
    } else if (a == "--capped-rom") {
      capped_rom = true;
    } else {
      std::cerr << "mimic-synth: unknown option '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  if (out.empty()) {
    std::cerr << "mimic-synth: --out is required\n" << kUsage;
    return 2;
  }
  try {
    std::filesystem::create_directories(out);
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    const mimic::PerformerModel truth = mimic::MakeSyntheticPerformer(
        db, performer == 0 ? mimic::PerformerShape{} : mimic::RandomPerformerShape(db, performer));
    struct Spec {
      const char* name;
      mimic::SyntheticMotion motion;
      double seconds;
      const char* pose;
      uint64_t seed;
    };
    const Spec specs[] = {{"zero", mimic::SyntheticMotion::kZero, 3.0, "zero", 1},
                          {"tpose", mimic::SyntheticMotion::kZero, 3.0, "tpose", 2},
                          {"rom", mimic::SyntheticMotion::kRom, rom_seconds, "zero", 3},
                          {"dance", mimic::SyntheticMotion::kDance, dance_seconds, "zero", 4}};
    for (const Spec& s : specs) {
      mimic::SyntheticTrialOptions o;
      o.motion = s.motion;
      o.seconds = s.seconds;
      o.rate_hz = rate;
      o.reference_pose = mimic::ReferencePose(db, s.pose);
      o.seed = s.seed;
      o.full_range = !capped_rom;
      mimic::SyntheticTrial trial = mimic::MakeSyntheticTrial(truth, o);
      const std::string c3d = out + "/" + s.name + ".c3d";
      trial.markers.source = c3d;
      mimic::WriteC3d(trial.markers, c3d);
      mimic::WriteTruthCsv(trial, truth.kinematics, out + "/" + s.name + "_truth.csv");
      std::cerr << "wrote " << c3d << " (" << trial.markers.num_frames() << " frames, "
                << trial.markers.num_markers() << " markers, " << rate << " Hz)\n";
    }
    mimic::SavePerformerModel(truth, out + "/truth.yaml");
    mimic::WritePerformerUrdf(truth, mimic::ResourcePath("sim/db/db.urdf"), out + "/truth.urdf");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-synth: " << e.what() << "\n";
    return 1;
  }
}
