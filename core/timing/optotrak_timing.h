#pragma once
/// The timing of an NDI OPTOTRAK (DESIGN section 6): active IR markers are strobed one at a time,
/// so the frame rate falls with the marker count and marker i of a frame is sampled i marker
/// periods after the frame starts. Also NDI's value for a marker not seen (BAD_FLOAT).

#include <bit>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace mimic {

/// An OPTOTRAK model.
enum class OptotrakSystem {
  kCertus,  ///< Optotrak Certus: marker frequency up to 4600 Hz, up to 512 markers
  k3020,    ///< OPTOTRAK 3020: marker frequency up to 3500 Hz, up to 256 markers
};

/// "certus" or "3020".
std::string_view OptotrakSystemName(OptotrakSystem system);
/// The system named `name` as OptotrakSystemName spells it, or nullopt.
std::optional<OptotrakSystem> OptotrakSystemFromName(std::string_view name);

/// The system's highest marker (strobe) frequency, Hz: 4600 (Certus), 3500 (3020).
double MaxMarkerFrequency(OptotrakSystem system);
/// The most markers the system strobes in one frame: 512 (Certus), 256 (3020).
int MaxMarkers(OptotrakSystem system);

/// The highest frame rate for `num_markers` markers at `marker_frequency` (Hz): the strobe cycle of
/// a frame takes N + 2 marker periods, so f_frame <= f_marker / (N + 2). E.g. 32 markers on a
/// Certus at 4600 Hz: 135.29 Hz. Returns 0 for num_markers < 1 or marker_frequency <= 0.
double MaxFrameRate(double marker_frequency, int num_markers);

/// A validated timing configuration. Frame k starts at k / frame_rate (seconds from frame 0);
/// marker i (0-based strobe order) of frame k is sampled at k / frame_rate + i / marker_frequency.
struct OptotrakTiming {
  OptotrakSystem system = OptotrakSystem::kCertus;
  int num_markers = 0;            ///< markers strobed per frame
  double marker_frequency = 0.0;  ///< Hz
  double frame_rate = 0.0;        ///< Hz, at most MaxFrameRate(marker_frequency, num_markers)

  /// Builds a timing for `num_markers` markers on `system`. `marker_frequency` 0 takes the system's
  /// maximum; `frame_rate` 0 takes the maximum for that marker frequency and count. Throws
  /// std::invalid_argument naming the parameter for: num_markers < 1 or above MaxMarkers; a
  /// marker_frequency that is negative, not finite or above the system's maximum; a frame_rate that
  /// is negative, not finite or above f_marker / (N + 2).
  static OptotrakTiming Make(OptotrakSystem system, int num_markers, double frame_rate = 0.0,
                             double marker_frequency = 0.0);

  /// Seconds between frame starts.
  double frame_period() const { return 1.0 / frame_rate; }
  /// Seconds from the start of a frame to the sampling of marker i (i / marker_frequency).
  double StrobeOffset(int marker) const { return marker / marker_frequency; }
  /// Seconds from frame 0's start to frame k's start.
  double FrameTime(std::int64_t frame) const { return static_cast<double>(frame) / frame_rate; }
  /// Seconds from frame 0's start to the sampling of marker i in frame k.
  double SampleTime(std::int64_t frame, int marker) const {
    return FrameTime(frame) + StrobeOffset(marker);
  }
};

/// NDI's value for a coordinate of a marker not seen: the float with bit pattern 0xEEEEEEEE
/// (-3.697314e28).
inline constexpr std::uint32_t kNdiBadFloatBits = 0xEEEEEEEEu;
inline constexpr float kNdiBadFloat = std::bit_cast<float>(kNdiBadFloatBits);
/// Any coordinate below this counts as missing (NDI's convention).
inline constexpr float kNdiMissingBelow = -3.0e28f;

/// Whether an NDI coordinate means "not seen": below kNdiMissingBelow, or not finite.
inline bool IsNdiMissing(float value) { return !std::isfinite(value) || value < kNdiMissingBelow; }

/// A coordinate as NDI reports it: the value as float, or kNdiBadFloat when the value is NaN,
/// infinite, or does not fit a float. Unit-agnostic (NDI files and streams use millimetres; convert
/// before encoding).
inline float EncodeNdiValue(double value) {
  const float f = static_cast<float>(value);
  return std::isfinite(f) && !(f < kNdiMissingBelow) ? f : kNdiBadFloat;
}

/// An NDI coordinate as mimic holds it: the value, or NaN when it means "not seen".
inline double DecodeNdiValue(float value) {
  return IsNdiMissing(value) ? std::nan("") : static_cast<double>(value);
}

}  // namespace mimic
