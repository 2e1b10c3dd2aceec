#include "core/timing/optotrak_timing.h"

#include <sstream>
#include <stdexcept>
#include <string>

namespace mimic {
namespace {

constexpr double kCertusMarkerFrequency = 4600.0;  // Hz
constexpr double k3020MarkerFrequency = 3500.0;    // Hz
constexpr int kCertusMaxMarkers = 512;  // NDI's figure for the Certus strober chain
constexpr int k3020MaxMarkers = 256;
/// Marker periods of a frame's strobe cycle beyond one per marker (the N + 2 rule).
constexpr int kExtraStrobePeriods = 2;
/// Relative slack when comparing a requested rate with its maximum (rates computed elsewhere,
/// e.g. 4600.0 / 34, must pass).
constexpr double kRateSlack = 1e-12;

std::string FormatNumber(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

}  // namespace

std::string_view OptotrakSystemName(OptotrakSystem system) {
  switch (system) {
    case OptotrakSystem::kCertus: return "certus";
    case OptotrakSystem::k3020: return "3020";
  }
  return "?";
}

std::optional<OptotrakSystem> OptotrakSystemFromName(std::string_view name) {
  for (OptotrakSystem s : {OptotrakSystem::kCertus, OptotrakSystem::k3020}) {
    if (OptotrakSystemName(s) == name) return s;
  }
  return std::nullopt;
}

double MaxMarkerFrequency(OptotrakSystem system) {
  return system == OptotrakSystem::k3020 ? k3020MarkerFrequency : kCertusMarkerFrequency;
}

int MaxMarkers(OptotrakSystem system) {
  return system == OptotrakSystem::k3020 ? k3020MaxMarkers : kCertusMaxMarkers;
}

double MaxFrameRate(double marker_frequency, int num_markers) {
  if (num_markers < 1 || !(marker_frequency > 0.0)) return 0.0;
  return marker_frequency / (num_markers + kExtraStrobePeriods);
}

OptotrakTiming OptotrakTiming::Make(OptotrakSystem system, int num_markers, double frame_rate,
                                    double marker_frequency) {
  const std::string name(OptotrakSystemName(system));
  if (num_markers < 1 || num_markers > MaxMarkers(system)) {
    throw std::invalid_argument("OPTOTRAK " + name + ": num_markers must be 1.." +
                                std::to_string(MaxMarkers(system)) + " (got " +
                                std::to_string(num_markers) + ")");
  }
  const double max_marker_frequency = MaxMarkerFrequency(system);
  if (!std::isfinite(marker_frequency) || marker_frequency < 0.0 ||
      marker_frequency > max_marker_frequency * (1.0 + kRateSlack)) {
    throw std::invalid_argument("OPTOTRAK " + name + ": marker_frequency must be in (0, " +
                                FormatNumber(max_marker_frequency) + "] Hz, or 0 for the maximum (got " +
                                FormatNumber(marker_frequency) + ")");
  }
  OptotrakTiming timing;
  timing.system = system;
  timing.num_markers = num_markers;
  timing.marker_frequency = marker_frequency > 0.0 ? marker_frequency : max_marker_frequency;
  const double max_frame_rate = MaxFrameRate(timing.marker_frequency, num_markers);
  if (!std::isfinite(frame_rate) || frame_rate < 0.0 ||
      frame_rate > max_frame_rate * (1.0 + kRateSlack)) {
    throw std::invalid_argument(
        "OPTOTRAK " + name + ": frame_rate must be in (0, " + FormatNumber(max_frame_rate) +
        "] Hz (marker_frequency / (num_markers + 2) for " + std::to_string(num_markers) +
        " markers), or 0 for the maximum (got " + FormatNumber(frame_rate) + ")");
  }
  timing.frame_rate = frame_rate > 0.0 ? frame_rate : max_frame_rate;
  return timing;
}

}  // namespace mimic
