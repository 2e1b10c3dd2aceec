// libFuzzer target for the TRC reader: any input must give a CaptureFileError naming the source or
// a consistent MarkerTrial (a positive rate, one frame of 3 x labels per data row, each marker
// finite or missing, "text" storage); anything else (a crash, a sanitizer report, another
// exception) is a finding. The last input byte's low bit picks TrcOptions::y_up_to_z_up. Built and
// run by tests/fuzz/run_fuzzer.sh trc, not by ctest.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/capture/trc_reader.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const mimic::TrcOptions options{.y_up_to_z_up = size > 0 && (data[size - 1] & 1) != 0};
  try {
    const mimic::MarkerTrial trial = mimic::ReadTrcText(text, "fuzz.trc", options);
    mimic::fuzz::CheckTrial(trial);
    if (trial.source != "fuzz.trc" || trial.storage != "text") mimic::fuzz::Finding("source or storage");
    for (const std::string& label : trial.labels) {
      if (label.empty()) mimic::fuzz::Finding("an empty label");
    }
  } catch (const mimic::CaptureFileError& e) {
    mimic::fuzz::CheckMessage(e.what(), "fuzz.trc");  // a clear error is a fine answer to a bad file
  }
  return 0;
}
