// libFuzzer target for the C3D reader: any input must give a CaptureFileError or a consistent
// MarkerTrial; anything else (a crash, a sanitizer report, another exception, an inconsistent
// trial) is a finding. Built and run by tests/fuzz/run_c3d_fuzzer.sh, not by ctest.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "core/capture/c3d_reader.h"

namespace {

/// Stops the run with a message: libFuzzer records the input as a crash.
[[noreturn]] void Finding(const char* what) {
  std::fprintf(stderr, "c3d_reader_fuzzer: %s\n", what);
  std::abort();
}

void CheckTrial(const mimic::MarkerTrial& t) {
  if (!(std::isfinite(t.rate_hz) && t.rate_hz > 0)) Finding("rate not finite and positive");
  if (!t.descriptions.empty() && t.descriptions.size() != t.labels.size()) {
    Finding("descriptions do not match labels");
  }
  for (const Eigen::Matrix3Xd& frame : t.frames) {
    if (frame.rows() != 3 || frame.cols() != t.num_markers()) Finding("frame shape");
    for (Eigen::Index m = 0; m < frame.cols(); ++m) {
      const bool finite = frame.col(m).allFinite();
      const bool missing = frame.col(m).array().isNaN().all();
      if (!finite && !missing) Finding("a marker partly NaN or infinite");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    CheckTrial(mimic::ReadC3dBuffer(std::span<const std::uint8_t>(data, size), "fuzz.c3d"));
  } catch (const mimic::CaptureFileError&) {
    // a clear error is a fine answer to a bad file
  }
  return 0;
}
