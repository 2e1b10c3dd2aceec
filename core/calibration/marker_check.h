#pragma once
/// Markers whose label cannot be right: before the chain fits (paper Section 4), every marker of a
/// trial is compared with its neighbours (the markers on its own body part and on the parts one
/// joint away). Soft tissue and joint motion change such distances by centimetres; a marker that is
/// in a frame more than kGrossDisplacement farther from every visible neighbour than in the
/// reference trial is mislabelled, swapped or a ghost in that frame.

#include <string>
#include <vector>

#include "core/calibration/zero_configuration.h"

namespace mimic {

/// (m) how much farther from every neighbour than in the reference a marker must be to be wrong.
inline constexpr double kGrossDisplacement = 0.25;

/// What the check found for one marker.
struct MarkerOutlier {
  int marker = -1;           ///< index into the LabelledMarkers
  int frames_bad = 0;        ///< frames in which it is grossly displaced
  int frames_seen = 0;       ///< frames in which it and a neighbour are seen
  std::vector<int> bad_frames;  ///< the frames (0-based) in which it is grossly displaced
  std::string neighbour;     ///< the neighbour it is closest to in the reference
  double reference_distance = 0.0;  ///< (m) to that neighbour in the reference
  double median_distance = 0.0;     ///< (m) to that neighbour over the bad frames
  /// "L.Bicep: 600 of 600 frames more than 0.25 m farther from each neighbour than in the reference
  /// (1.46 m from L.Elbow, 0.09 m in the reference)"
  std::string Describe(const LabelledMarkers& markers) const;
};

/// The markers of frames [first, last] of `trial` that are grossly displaced in at least one frame,
/// in marker order. `zero` gives the reference positions (markers not seen there are not checked,
/// nor used as neighbours).
std::vector<MarkerOutlier> FindMarkerOutliers(const MarkerTrial& trial, int first, int last,
                                              const LabelledMarkers& markers, const ZeroConfiguration& zero);

/// `markers` without the markers listed in `drop` (indices), the shoulder indices renumbered.
LabelledMarkers WithoutMarkers(const LabelledMarkers& markers, const std::vector<int>& drop);

}  // namespace mimic
