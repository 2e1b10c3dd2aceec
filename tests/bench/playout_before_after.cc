// One playout (sim/plant/target_interpolator, whichever version it is compiled with) on a command
// stream written by `playout_benchmark --write_stream=FILE`, measured as playout_benchmark measures
// it (tests/bench/playout_measure.h). Built and run by tests/bench/playout_before_after.sh, once
// against the playout before 88e541b (from the repository's history) and once against the current
// one; not part of the CMake build.
//
//   playout_before_after STREAM LABEL [--blend-ms MS] [--lag-ms MS]
//
// The flags set the current playout's blend and lag (TargetInterpolatorConfig; mimic-plant's
// --playout-blend-ms and --playout-lag-ms); the playout before 88e541b had neither and refuses them.
// Prints playout_measure.h's report and a summary line:
//   summary: LABEL|max jerk|its joint|p99.9 jerk|max jerk away from limits|max velocity step|its joint|
//            p99.9 step|RMS lag 0|best RMS|best lag
// (rad/s^3, rad/s, deg, ms).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/plant/target_interpolator.h"
#include "tests/bench/playout_measure.h"

namespace mimic {
namespace {

// MS (a number of milliseconds in (0, 1000]) for `flag`, as s.
double Milliseconds(const char* flag, const char* text) {
  char* end = nullptr;
  const double ms = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(ms >= 0.0 && ms <= 1000.0)) {
    throw std::invalid_argument(std::string(flag) + ": expected milliseconds in [0, 1000], got '" + text + "'");
  }
  return ms * 1e-3;
}

// The flags into `config` (either version's TargetInterpolatorConfig); returns the settings in words.
template <class Config>
std::string Configure(Config& config, int argc, char** argv) {
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--blend-ms") {
      if constexpr (requires { config.blend; }) {
        config.blend = Milliseconds(argv[i], argv[i + 1]);
      } else {
        throw std::invalid_argument("--blend-ms: this playout has no blend");
      }
    } else if (flag == "--lag-ms") {
      if constexpr (requires { config.lag; }) {
        config.lag = Milliseconds(argv[i], argv[i + 1]);
      } else {
        throw std::invalid_argument("--lag-ms: this playout has no lag setting");
      }
    } else {
      throw std::invalid_argument("unknown flag '" + flag + "'");
    }
  }
  char text[160];
  if constexpr (requires { config.blend; }) {
    std::snprintf(text, sizeof text, "lag %.1f ms, blend %.1f ms", config.lag * 1e3, config.blend * 1e3);
  } else {
    std::snprintf(text, sizeof text, "margin %.2f ms, resync %.2f ms", config.margin * 1e3, config.resync * 1e3);
  }
  return text;
}

int Main(int argc, char** argv) {
  if (argc < 3 || argc % 2 == 0) {
    std::fprintf(stderr, "usage: %s STREAM LABEL [--blend-ms MS] [--lag-ms MS]\n", argv[0]);
    return 2;
  }
  TargetInterpolatorConfig config;
  const std::string settings = Configure(config, argc, argv);
  const playout::Stream s = playout::ReadStream(argv[1]);
  playout::Run run;
  std::vector<int64_t> vertex;
  playout::Play<TargetInterpolator>(s, config, run, vertex);
  const std::string what = std::string(argv[2]) + " (" + settings + ")";
  const playout::Figures f = playout::Report(what.c_str(), s, run);
  std::printf("summary: %s|%.0f|%s|%.0f|%.0f|%.4f|%s|%.4f|%.3f|%.3f|%.1f\n", argv[2], f.max_jerk,
              f.max_jerk_joint.c_str(), f.jerk_999, f.max_jerk_unguarded, f.max_vel_step, f.max_vel_step_joint.c_str(), f.vel_step_999, f.rms0 * playout::kDeg,
              f.best_rms * playout::kDeg, f.best_lag * 1e3);
  return 0;
}

}  // namespace
}  // namespace mimic

int main(int argc, char** argv) {
  try {
    return mimic::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "playout_before_after: %s\n", e.what());
    return 1;
  }
}
