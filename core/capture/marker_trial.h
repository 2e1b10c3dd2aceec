#pragma once
/// A recorded marker trial in memory: what the C3D and TRC readers return and the writers take.
///
/// Positions are metres (converted at the file boundary) in the file's world frame (TRC files may be
/// rotated into mimic's z-up world on reading). A marker not seen in a frame is NaN in all three
/// coordinates; NDI's BAD_FLOAT and C3D's negative residuals become NaN when read.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mimic {

struct MarkerTrial {
  std::string source;               ///< the file it came from (for messages)
  std::vector<std::string> labels;  ///< marker labels as the file spells them (blanks trimmed)
  std::vector<std::string> descriptions;  ///< per-label descriptions, if any (may be empty)
  double rate_hz = 0.0;             ///< frame rate
  int first_frame = 1;              ///< the file's number for frame 0
  std::string units_in_file;        ///< "mm", "m", ... as stated in the file ("" when absent)
  std::string manufacturer;         ///< vendor / software, if the file says
  std::string processor;            ///< C3D: "intel", "dec" or "mips"; TRC: "text"
  std::string storage;              ///< C3D: "float" or "int16"; TRC: "text"
  int analog_samples_per_frame = 0; ///< C3D analog samples per point frame (skipped when reading)
  std::vector<std::string> warnings;  ///< non-fatal problems found while reading

  /// (3 x num_markers) per frame, metres; NaN where the marker was not seen.
  std::vector<Eigen::Matrix3Xd> frames;

  int num_frames() const { return static_cast<int>(frames.size()); }
  int num_markers() const { return static_cast<int>(labels.size()); }
  /// Duration from the first to one past the last frame, seconds.
  double duration() const { return rate_hz > 0 ? num_frames() / rate_hz : 0.0; }
  /// Whether marker m is seen in frame f.
  bool visible(int f, int m) const { return std::isfinite(frames[f](0, m)); }
  /// Index of the marker labelled exactly `label`, or -1.
  int MarkerIndex(const std::string& label) const {
    for (int i = 0; i < num_markers(); ++i) {
      if (labels[i] == label) return i;
    }
    return -1;
  }
  /// Index of the first marker whose label is `name`, or is `name` behind a subject prefix
  /// ("male:LSHO" for LSHO: the text after the last ':'); -1 when none.
  int MarkerIndexByName(const std::string& name) const {
    for (int i = 0; i < num_markers(); ++i) {
      const std::string& l = labels[i];
      const size_t colon = l.rfind(':');
      if (l == name || (colon != std::string::npos && l.compare(colon + 1, std::string::npos, name) == 0)) return i;
    }
    return -1;
  }
};

/// The value of a coordinate for a marker not seen.
inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

/// Thrown by readers and writers for a file that cannot be read or written; the message names the
/// file and the problem (and, for C3D, the section or parameter).
class CaptureFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mimic
