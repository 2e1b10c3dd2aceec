// libFuzzer target for the marker-set YAML loader: any input must give a MarkerSetError whose
// message names the source, or a consistent MarkerSet (per-marker vectors of one length, every
// marker on exactly one part, unique names, the shoulders two different torso markers that are on,
// weights finite and > 0, aliases onto markers); matching the set's own names, prefixed names and
// a stray label must then give a mapping of the right sizes. Anything else (a crash, a sanitizer
// report, another exception such as YAML::Exception) is a finding. Built and run by
// tests/fuzz/run_fuzzer.sh markerset, not by ctest.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "core/markerset/marker_set.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

using mimic::fuzz::Finding;

void CheckSet(const mimic::MarkerSet& set) {
  const std::size_t n = set.markers.size();
  if (set.marker_parts.size() != n || set.optional.size() != n || set.weight.size() != n || set.off.size() != n) {
    Finding("per-marker vectors of different lengths");
  }
  if (set.name.empty()) Finding("empty name");
  if (std::set<std::string>(set.markers.begin(), set.markers.end()).size() != n) Finding("a marker twice");
  std::size_t on_parts = 0;
  for (int p = 0; p < mimic::kNumBodyParts; ++p) {
    for (int m : set.part_markers[p]) {
      if (m < 0 || static_cast<std::size_t>(m) >= n) Finding("part marker index out of range");
      if (static_cast<int>(set.marker_parts[m]) != p) Finding("part_markers disagrees with marker_parts");
      ++on_parts;
    }
  }
  if (on_parts != n) Finding("a marker on no part or on two");
  for (const int s : {set.left_shoulder, set.right_shoulder}) {
    if (s < 0 || static_cast<std::size_t>(s) >= n) Finding("shoulder index out of range");
    if (set.marker_parts[s] != mimic::BodyPart::kTorso) Finding("shoulder not on the torso");
    if (set.off[s]) Finding("shoulder off");
  }
  if (set.left_shoulder == set.right_shoulder) Finding("one marker for both shoulders");
  for (double w : set.weight) {
    if (!(std::isfinite(w) && w > 0)) Finding("weight not finite and positive");
  }
  for (const mimic::MarkerAlias& a : set.aliases) {
    if (set.MarkerIndex(a.marker) < 0) Finding("alias onto no marker");
    if (set.MarkerIndex(a.label) < 0) Finding("alias label does not find its marker");
  }
  if (set.source != "fuzz.yaml") Finding("source");
}

void CheckMatching(const mimic::MarkerSet& set) {
  std::vector<std::string> labels;
  for (const std::string& m : set.markers) {
    labels.push_back(m);
    labels.push_back("subject:" + m);
  }
  for (const mimic::MarkerAlias& a : set.aliases) labels.push_back(a.label);
  labels.push_back("*12");
  const mimic::MarkerMapping mapping = mimic::MatchLabels(set, labels);
  if (mapping.marker_column.size() != set.markers.size() || mapping.labels.size() != labels.size()) {
    Finding("mapping sizes");
  }
  for (std::size_t m = 0; m < set.markers.size(); ++m) {
    const int c = mapping.marker_column[m];
    if (c < 0 || static_cast<std::size_t>(c) >= labels.size()) Finding("a marker of the set not matched by its name");
    if (mapping.labels[c].kind != mimic::LabelKind::kMarker || mapping.labels[c].marker != static_cast<int>(m)) {
      Finding("marker_column and labels disagree");
    }
  }
  if (!mapping.has_shoulders(set)) Finding("shoulders not matched");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const mimic::MarkerSet set = mimic::ParseMarkerSet(text, "fuzz.yaml");
    CheckSet(set);
    CheckMatching(set);
  } catch (const mimic::MarkerSetError& e) {
    mimic::fuzz::CheckMessage(e.what(), "fuzz.yaml");  // a clear error is a fine answer to a bad file
  }
  return 0;
}
