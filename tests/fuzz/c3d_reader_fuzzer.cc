// libFuzzer target for the C3D reader: any input must give a CaptureFileError or a consistent
// MarkerTrial; anything else (a crash, a sanitizer report, another exception, an inconsistent
// trial) is a finding. Built and run by tests/fuzz/run_fuzzer.sh c3d, not by ctest.

#include <cstddef>
#include <cstdint>
#include <span>

#include "core/capture/c3d_reader.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    mimic::fuzz::CheckTrial(mimic::ReadC3dBuffer(std::span<const std::uint8_t>(data, size), "fuzz.c3d"));
  } catch (const mimic::CaptureFileError& e) {
    mimic::fuzz::CheckMessage(e.what(), "fuzz.c3d");  // a clear error is a fine answer to a bad file
  }
  return 0;
}
