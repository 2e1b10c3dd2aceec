// Writes small C3D files to seed the C3D reader fuzzer's corpus: every processor type and
// storage, long labels (LABELS2), descriptions, first frame 0, gaps. Usage: c3d_reader_fuzz_seeds DIR

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "core/capture/c3d_writer.h"

namespace {

mimic::MarkerTrial Trial(int markers, int frames, int first_frame, bool descriptions) {
  mimic::MarkerTrial t;
  t.rate_hz = 100.0;
  t.first_frame = first_frame;
  for (int m = 0; m < markers; ++m) {
    std::string label = "MARKER_";
    label += std::to_string(m);
    t.labels.push_back(label);
    if (descriptions) t.descriptions.push_back("marker " + label);
  }
  for (int f = 0; f < frames; ++f) {
    Eigen::Matrix3Xd frame(3, markers);
    for (int m = 0; m < markers; ++m) {
      frame.col(m) = Eigen::Vector3d(0.1 * m, std::sin(0.1 * f), 1.0 + 0.01 * f);
      if ((f + m) % 7 == 3) frame.col(m).setConstant(mimic::kMissing);
    }
    t.frames.push_back(frame);
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const mimic::MarkerTrial trials[] = {Trial(3, 4, 1, false), Trial(5, 2, 0, true),
                                       Trial(260, 1, 7, false)};
  int written = 0;
  for (int i = 0; i < 3; ++i) {
    for (mimic::C3dProcessor processor :
         {mimic::C3dProcessor::kIntel, mimic::C3dProcessor::kDec, mimic::C3dProcessor::kMips}) {
      for (mimic::C3dStorage storage : {mimic::C3dStorage::kFloat, mimic::C3dStorage::kInt16}) {
        const std::string path = dir + "/seed_" + std::to_string(i) + "_" +
                                 mimic::ProcessorName(processor) + "_" +
                                 mimic::StorageName(storage) + ".c3d";
        mimic::WriteC3d(trials[i], path, {.processor = processor, .storage = storage});
        ++written;
      }
    }
  }
  std::printf("c3d_reader_fuzz_seeds: wrote %d files to %s\n", written, dir.c_str());
  return 0;
}
