#pragma once
// What the fuzz targets share: how a finding stops the run, and the consistency of a MarkerTrial
// (what the C3D and TRC readers return).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "core/capture/marker_trial.h"

namespace mimic::fuzz {

/// Stops the run with a message: libFuzzer records the input as a crash.
[[noreturn]] inline void Finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

/// A reader's or loader's error message must name the source and say something after it.
inline void CheckMessage(std::string_view message, std::string_view source) {
  if (message.size() <= source.size() + 2 || message.substr(0, source.size()) != source) {
    std::fprintf(stderr, "fuzz finding: message '%.*s' does not start with '%.*s: '\n",
                 static_cast<int>(message.size()), message.data(), static_cast<int>(source.size()),
                 source.data());
    std::abort();
  }
}

/// A trial a reader returned: a finite positive rate, descriptions per label (or none), every frame
/// 3 x num_markers, each marker finite or all NaN (missing).
inline void CheckTrial(const MarkerTrial& t) {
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

}  // namespace mimic::fuzz
