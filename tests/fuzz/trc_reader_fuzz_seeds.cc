// Writes small TRC files to seed the TRC reader fuzzer's corpus: tab- and blank-separated, every
// unit, CRLF line ends and a byte order mark, blank cells, short and long rows, a header that
// disagrees with the rows. Each is read back with the reader, so every seed is a file it accepts.
// Usage: trc_reader_fuzz_seeds DIR

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "core/capture/trc_reader.h"

namespace {

struct Layout {
  const char* name;
  int markers, frames;
  const char* units;  // "" leaves Units out
  char separator;     // '\t' or ' '
  bool crlf, bom, gaps;
};

std::string Trc(const Layout& l) {
  const std::string eol = l.crlf ? "\r\n" : "\n";
  const char s = l.separator;
  std::string t = l.bom ? "\xEF\xBB\xBF" : "";
  t += std::string("PathFileType") + s + "4" + s + "(X/Y/Z)" + s + l.name + ".trc" + eol;
  t += std::string("DataRate") + s + "CameraRate" + s + "NumFrames" + s + "NumMarkers" +
       (*l.units ? std::string(1, s) + "Units" : "") + s + "OrigDataRate" + s + "OrigDataStartFrame" + s +
       "OrigNumFrames" + eol;
  t += std::string("120") + s + "120" + s + std::to_string(l.frames) + s + std::to_string(l.markers) +
       (*l.units ? std::string(1, s) + l.units : "") + s + "120" + s + "1" + s + std::to_string(l.frames) + eol;
  t += std::string("Frame#") + s + "Time";
  for (int m = 0; m < l.markers; ++m) t += std::string(1, s) + "M" + std::to_string(m) + (s == '\t' ? "\t\t" : "");
  t += eol + s + s;
  for (int m = 1; m <= l.markers; ++m) {
    t += "X" + std::to_string(m) + s + "Y" + std::to_string(m) + s + "Z" + std::to_string(m) + s;
  }
  t += eol + eol;
  for (int f = 0; f < l.frames; ++f) {
    char cell[64];
    std::snprintf(cell, sizeof(cell), "%d%c%.6f", f + 1, s, f / 120.0);
    t += cell;
    for (int m = 0; m < l.markers; ++m) {
      if (l.gaps && s == '\t' && (f + m) % 3 == 1) {
        t += "\t\t\t";
        continue;
      }
      std::snprintf(cell, sizeof(cell), "%c%.3f%c%.3f%c%.3f", s, 100.0 * m, s, 1000.0 + std::sin(f), s, -50.0 + f);
      t += cell;
    }
    t += eol;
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
  const Layout layouts[] = {
      {"tabs_mm", 2, 3, "mm", '\t', false, false, true},  {"blanks_m", 3, 2, "m", ' ', false, false, false},
      {"crlf_bom_cm", 1, 4, "cm", '\t', true, true, true}, {"no_units", 4, 2, "", '\t', false, false, true},
      {"no_frames", 2, 0, "mm", '\t', false, false, false}, {"wide", 40, 2, "mm", '\t', false, false, true},
  };
  int written = 0;
  for (const Layout& l : layouts) {
    const std::string text = Trc(l);
    mimic::ReadTrcText(text, l.name);  // throws (and fails the set-up) for a seed the reader refuses
    std::ofstream(dir + "/seed_" + l.name + ".trc", std::ios::binary) << text;
    ++written;
  }
  std::printf("trc_reader_fuzz_seeds: wrote %d files to %s\n", written, dir.c_str());
  return 0;
}
