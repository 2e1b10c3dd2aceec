#include "core/calibration/marker_check.h"

#include <algorithm>
#include <array>
#include <cstdio>

namespace mimic {
namespace {

// Whether parts a and b are the same part or one joint apart (parent and child along a chain).
bool Adjacent(BodyPart a, BodyPart b) {
  if (a == b) return true;
  for (int c = 0; c < kNumChains; ++c) {
    const Chain chain = static_cast<Chain>(c);
    BodyPart previous = ChainParent(chain);
    for (BodyPart p : ChainParts(chain)) {
      if ((previous == a && p == b) || (previous == b && p == a)) return true;
      previous = p;
    }
  }
  return false;
}

}  // namespace

std::string MarkerOutlier::Describe(const LabelledMarkers& markers) const {
  char text[320];
  std::snprintf(text, sizeof(text),
                "%s: %d of %d frames more than %.2f m farther from each neighbour than in the reference "
                "(%.2f m from %s, %.2f m in the reference)",
                markers.names[marker].c_str(), frames_bad, frames_seen, kGrossDisplacement, median_distance,
                neighbour.c_str(), reference_distance);
  return text;
}

std::vector<MarkerOutlier> FindMarkerOutliers(const MarkerTrial& trial, int first, int last,
                                              const LabelledMarkers& markers, const ZeroConfiguration& zero) {
  const int n = markers.size();
  std::vector<MarkerOutlier> out;
  for (int i = 0; i < n; ++i) {
    if (!zero.seen[i] || markers.columns[i] < 0) continue;
    std::vector<int> neighbours;
    int nearest = -1;
    for (int j = 0; j < n; ++j) {
      if (j == i || !zero.seen[j] || markers.columns[j] < 0 || !Adjacent(markers.parts[i], markers.parts[j])) continue;
      neighbours.push_back(j);
      if (nearest < 0 || (zero.p_ref_B[j] - zero.p_ref_B[i]).norm() < (zero.p_ref_B[nearest] - zero.p_ref_B[i]).norm()) {
        nearest = j;
      }
    }
    if (neighbours.empty()) continue;
    MarkerOutlier o;
    o.marker = i;
    o.neighbour = markers.names[nearest];
    o.reference_distance = (zero.p_ref_B[nearest] - zero.p_ref_B[i]).norm();
    std::vector<double> to_nearest;
    for (int f = std::max(0, first); f <= std::min(last, trial.num_frames() - 1); ++f) {
      const Eigen::Vector3d y = markers.Position(trial, f, i);
      if (!y.allFinite()) continue;
      // grossly displaced: farther than the reference plus the margin from every neighbour seen
      bool any = false, close = false;
      for (int j : neighbours) {
        const Eigen::Vector3d yj = markers.Position(trial, f, j);
        if (!yj.allFinite()) continue;
        any = true;
        if ((y - yj).norm() <= (zero.p_ref_B[i] - zero.p_ref_B[j]).norm() + kGrossDisplacement) {
          close = true;
          break;
        }
      }
      if (!any) continue;
      ++o.frames_seen;
      if (close) continue;
      ++o.frames_bad;
      o.bad_frames.push_back(f);
      const Eigen::Vector3d yn = markers.Position(trial, f, nearest);
      if (yn.allFinite()) to_nearest.push_back((y - yn).norm());
    }
    if (o.frames_bad == 0) continue;
    if (!to_nearest.empty()) {
      std::nth_element(to_nearest.begin(), to_nearest.begin() + to_nearest.size() / 2, to_nearest.end());
      o.median_distance = to_nearest[to_nearest.size() / 2];
    }
    out.push_back(o);
  }
  return out;
}

LabelledMarkers WithoutMarkers(const LabelledMarkers& markers, const std::vector<int>& drop) {
  LabelledMarkers out;
  for (int i = 0; i < markers.size(); ++i) {
    if (std::find(drop.begin(), drop.end(), i) != drop.end()) continue;
    if (i == markers.left_shoulder) out.left_shoulder = out.size();
    if (i == markers.right_shoulder) out.right_shoulder = out.size();
    out.names.push_back(markers.names[i]);
    out.parts.push_back(markers.parts[i]);
    out.columns.push_back(markers.columns[i]);
    if (!markers.weights.empty()) out.weights.push_back(markers.weights[i]);
  }
  return out;
}

}  // namespace mimic
