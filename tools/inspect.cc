// mimic-inspect: what a capture file (C3D or TRC) holds: vendor, processor type, storage, rate,
// frames, units, labels matched to a marker set's body parts, and per-marker gap statistics.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "core/capture/capture_file.h"
#include "core/markerset/marker_set.h"

namespace {

constexpr const char* kUsage = R"(usage: mimic-inspect FILE [--markerset NAME|PATH] [--trc-y-up]

Prints what a capture file (C3D or TRC) holds: vendor, processor type, storage, rate, frames,
duration, units, the warnings of reading it; each label with the marker and body part it matches
in a marker set, and the file's up axis found from them (head and shoulders above the feet); and
per label the percentage of frames it is missing, its number of gaps and its longest gap (frames
and seconds).

  --markerset NAME|PATH  marker set (shipped: cmu, opensim, plug_in_gait, synthetic; or a YAML file).
                         Default: the shipped set that matches the most labels, if any.
  --trc-y-up             TRC input is Y up (OpenSim): rotate into mimic's z-up world
  -h, --help             this text

Exit status: 0 when the file was read, 1 when it or the marker set could not be, 2 for bad usage.
)";

/// Command-line configuration; every field is set by one flag.
struct InspectConfig {
  std::string file;       ///< the capture file (positional)
  std::string markerset;  ///< --markerset; "" chooses among the shipped sets
  bool trc_y_up = false;  ///< --trc-y-up
};

/// Thrown for bad usage (exit status 2).
struct UsageError {
  std::string message;
};

InspectConfig ParseArgs(int argc, char** argv) {
  InspectConfig config;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--markerset") {
      if (i + 1 >= argc) throw UsageError{"--markerset needs a name or a path"};
      config.markerset = argv[++i];
      if (config.markerset.empty()) throw UsageError{"--markerset needs a name or a path"};
    } else if (arg.rfind("--markerset=", 0) == 0) {
      config.markerset = arg.substr(std::string("--markerset=").size());
      if (config.markerset.empty()) throw UsageError{"--markerset needs a name or a path"};
    } else if (arg == "--trc-y-up") {
      config.trc_y_up = true;
    } else if (!arg.empty() && arg[0] == '-') {
      throw UsageError{"unknown option '" + arg + "'"};
    } else if (config.file.empty()) {
      config.file = arg;
    } else {
      throw UsageError{"one FILE only (got '" + config.file + "' and '" + arg + "')"};
    }
  }
  if (config.file.empty()) throw UsageError{"no FILE given"};
  return config;
}

/// Missing-data statistics of one trial column.
struct GapStats {
  int missing = 0;      ///< frames without the marker
  int gaps = 0;         ///< maximal runs of missing frames
  int longest = 0;      ///< frames in the longest run
};

GapStats ColumnGaps(const mimic::MarkerTrial& trial, int column) {
  GapStats stats;
  int run = 0;
  for (int f = 0; f < trial.num_frames(); ++f) {
    if (trial.visible(f, column)) {
      run = 0;
      continue;
    }
    ++stats.missing;
    if (run++ == 0) ++stats.gaps;
    stats.longest = std::max(stats.longest, run);
  }
  return stats;
}

std::string Or(const std::string& text, const std::string& fallback) {
  return text.empty() ? fallback : text;
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

/// The shipped marker set that matches the most labels of `trial`, or none when none matches any.
std::optional<mimic::MarkerSet> BestShippedMarkerSet(const mimic::MarkerTrial& trial) {
  std::optional<mimic::MarkerSet> best;
  int best_matched = 0;
  for (const std::string& name : mimic::ShippedMarkerSets()) {
    mimic::MarkerSet set = mimic::LoadMarkerSet(name);
    const int matched = mimic::MatchLabels(set, trial.labels).num_matched();
    if (matched > best_matched) {
      best_matched = matched;
      best = std::move(set);
    }
  }
  return best;
}

void PrintTrial(const InspectConfig& config, const mimic::MarkerTrial& trial) {
  const bool trc = trial.processor == "text";
  std::cout << "file:       " << config.file << "\n"
            << "format:     " << (trc ? "TRC" : "C3D") << "\n"
            << "vendor:     " << Or(trial.manufacturer, "(not stated)") << "\n"
            << "processor:  " << Or(trial.processor, "(unknown)") << "\n"
            << "storage:    " << Or(trial.storage, "(unknown)") << "\n";
  if (!trc) std::cout << "analog:     " << trial.analog_samples_per_frame << " samples per frame\n";
  std::cout << "rate:       " << Format("%g", trial.rate_hz) << " Hz\n"
            << "frames:     " << trial.num_frames();
  if (trial.num_frames() > 0) {
    std::cout << " (numbered " << trial.first_frame << ".."
              << trial.first_frame + trial.num_frames() - 1 << " in the file)";
  }
  std::cout << "\n"
            << "duration:   " << Format("%.3f", trial.duration()) << " s\n"
            << "units:      " << Or(trial.units_in_file, "(not stated)")
            << " in the file (metres inside mimic)\n"
            << "labels:     " << trial.num_markers() << "\n";
  if (!trial.warnings.empty()) {
    std::cout << "\nwarnings from reading the file:\n";
    for (const std::string& w : trial.warnings) std::cout << "  " << w << "\n";
  }
}

void PrintMarkerSet(const mimic::MarkerSet& set, const mimic::MarkerMapping& mapping,
                    const std::string& how) {
  std::cout << "\nmarker set: " << set.name << " (" << set.source << ")\n"
            << "            " << how << "\n"
            << "            " << mapping.num_matched() << " of " << set.num_markers()
            << " markers found\n";
  std::cout << "body parts (markers found / in the set):\n ";
  for (mimic::BodyPart part : mimic::AllBodyParts()) {
    std::cout << " " << mimic::BodyPartName(part) << " " << mapping.num_matched(set, part) << "/"
              << set.part_markers[static_cast<int>(part)].size();
  }
  std::cout << "\nshoulder pair (Eq. 4-6): " << set.markers[set.left_shoulder] << ", "
            << set.markers[set.right_shoulder]
            << (mapping.has_shoulders(set) ? " (both found)" : " (NOT both found)") << "\n";
  if (!set.warnings.empty() || !mapping.warnings.empty()) {
    std::cout << "warnings:\n";
    for (const std::string& w : set.warnings) std::cout << "  " << w << "\n";
    for (const std::string& w : mapping.warnings) std::cout << "  " << w << "\n";
  }
}

void PrintLabels(const mimic::MarkerTrial& trial, const mimic::MarkerSet* set,
                 const mimic::MarkerMapping* mapping) {
  std::size_t width = 5;
  for (const std::string& label : trial.labels) width = std::max(width, label.size());
  const int w = static_cast<int>(width);
  std::cout << "\n";
  std::printf("%4s  %-*s", "col", w, "label");
  if (set) std::printf("  %-9s  %-8s  %-11s", "match", "marker", "body part");
  std::printf("  %9s  %5s  %19s\n", "missing", "gaps", "longest gap");

  int total_missing = 0;
  for (int c = 0; c < trial.num_markers(); ++c) {
    std::printf("%4d  %-*s", c, w, trial.labels[c].c_str());
    if (set) {
      const mimic::LabelMatch& match = mapping->labels[c];
      const bool is_marker = match.marker >= 0;
      const std::string marker = is_marker ? set->markers[match.marker] : "-";
      const std::string part =
          is_marker ? std::string(mimic::BodyPartName(set->marker_parts[match.marker])) : "-";
      std::printf("  %-9s  %-8s  %-11s", std::string(mimic::LabelKindName(match.kind)).c_str(),
                  marker.c_str(), part.c_str());
    }
    const GapStats gaps = ColumnGaps(trial, c);
    total_missing += gaps.missing;
    const double percent = trial.num_frames() > 0 ? 100.0 * gaps.missing / trial.num_frames() : 0.0;
    const double seconds = trial.rate_hz > 0 ? gaps.longest / trial.rate_hz : 0.0;
    std::printf("  %7.1f %%  %5d  %6d fr %8.3f s\n", percent, gaps.gaps, gaps.longest, seconds);
  }
  const double samples = static_cast<double>(trial.num_frames()) * trial.num_markers();
  std::printf("\nmissing overall: %.1f %% of %.0f samples\n",
              samples > 0 ? 100.0 * total_missing / samples : 0.0, samples);
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    }
  }
  InspectConfig config;
  try {
    config = ParseArgs(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "mimic-inspect: " << e.message << "\n\n" << kUsage;
    return 2;
  }
  try {
    // the marker set first: a bad one fails before anything is printed
    std::optional<mimic::MarkerSet> set;
    std::string how = "as asked";
    if (!config.markerset.empty()) set = mimic::LoadMarkerSet(config.markerset);
    const mimic::MarkerTrial trial =
        mimic::ReadCaptureFile(config.file, mimic::TrcOptions{.y_up_to_z_up = config.trc_y_up});
    if (config.markerset.empty()) {
      set = BestShippedMarkerSet(trial);
      how = "chosen as the shipped set matching the most labels (--markerset picks another)";
    }

    PrintTrial(config, trial);
    if (set) {
      const mimic::MarkerMapping mapping = mimic::MatchLabels(*set, trial.labels);
      PrintMarkerSet(*set, mapping, how);
      if (config.trc_y_up) {
        std::cout << "up axis: +y (given; rotated into mimic's z-up world)\n";
      } else {
        // which file axis points up: the head and shoulder markers above the feet
        using BP = mimic::BodyPart;
        try {
          const mimic::UpAxis up = mimic::DetectUpAxis(trial, mimic::PartColumns(*set, mapping, {BP::kHead, BP::kTorso}),
                                                       mimic::PartColumns(*set, mapping, {BP::kLeftFoot, BP::kRightFoot}));
          std::cout << "up axis: detected " << up.Describe()
                    << (up.axis == "+z" ? "" : "; calibrate and convert rotate it into mimic's z-up world") << "\n";
        } catch (const mimic::CaptureFileError& e) {
          std::cout << "up axis: not detected (" << e.what() << ")\n";
        }
      }
      PrintLabels(trial, &*set, &mapping);
    } else {
      std::cout << "\nmarker set: none (no shipped set matches any label; --markerset picks one)\n";
      PrintLabels(trial, nullptr, nullptr);
    }
  } catch (const std::exception& e) {
    // CaptureFileError and MarkerSetError name the file and the problem
    std::cerr << "mimic-inspect: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
