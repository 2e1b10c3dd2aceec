// Writes small marker sets to seed the marker-set loader fuzzer's corpus: the fewest fields, every
// optional field, flow and block styles, quoting, anchors and aliases of YAML. Each is parsed back
// with the loader, so every seed is a set it accepts (the shipped sets under core/markersets are
// added by the run script). Usage: marker_set_fuzz_seeds DIR

#include <cstdio>
#include <fstream>
#include <string>

#include "core/markerset/marker_set.h"

namespace {

struct Seed {
  const char* name;
  const char* text;
};

constexpr Seed kSeeds[] = {
    {"minimal", "parts:\n  torso: [LSHO, RSHO, C7]\nshoulders: {left: LSHO, right: RSHO}\n"},
    {"every_field",
     "name: every\n"
     "description: \"all the optional fields\"\n"
     "parts:\n"
     "  head: [LFHD, RFHD, BHD]\n"
     "  torso: [C7, STRN, LSHO, RSHO]\n"
     "  pelvis: [LASI, RASI, SACR]\n"
     "  l_hand: [LFIN]\n"
     "shoulders: {left: LSHO, right: RSHO}\n"
     "aliases:\n"
     "  LFRONT: LFHD\n"
     "  'R.FHD': RFHD\n"
     "optional: [BHD, LFIN]\n"
     "weights: {LFHD: 0.5, SACR: 2}\n"
     "off: [STRN]\n"
     "ignore: ['*Angles', 'PEL[OALP]', '\\*[0-9]*', 'C?M']\n"
     "strip_prefix: false\n"},
    {"block_lists",
     "name: block\n"
     "parts:\n"
     "  torso:\n"
     "    - LSHO\n"
     "    - RSHO\n"
     "    - CLAV\n"
     "  l_upper_leg:\n"
     "    - LTHI\n"
     "    - LKNE\n"
     "    - LTHF\n"
     "shoulders:\n"
     "  left: LSHO\n"
     "  right: RSHO\n"
     "strip_prefix: yes\n"},
    {"anchors",
     "parts: &p\n  torso: [&l LSHO, &r RSHO, T10]\n  r_foot: [RHEE, RTOE, RMT5]\n"
     "shoulders: {left: *l, right: *r}\nweights: {T10: 1.5e0}\n"},
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  int written = 0;
  for (const Seed& s : kSeeds) {
    mimic::ParseMarkerSet(s.text, s.name);  // throws (and fails the set-up) for a seed it refuses
    std::ofstream(dir + "/seed_" + s.name + ".yaml", std::ios::binary) << s.text;
    ++written;
  }
  std::printf("marker_set_fuzz_seeds: wrote %d files to %s\n", written, dir.c_str());
  return 0;
}
