#pragma once
/// Marker sets: which body part each marker of a lab's marker protocol sits on, the shoulder pair
/// that defines the body frame (paper Eq. 4-6), other spellings of marker names, and the labels that
/// are not markers at all (model outputs a capture system stores as points).
///
/// A marker set is a YAML file (shipped ones under core/markersets/):
///
///     name: cmu                    # optional; defaults to the file name without .yaml
///     description: "..."           # optional, free text
///     parts:                       # required: body part (BodyPartName) -> its markers
///       head: [LFHD, RFHD, LBHD, RBHD]
///       torso: [C7, T10, CLAV, STRN, RBAC, LSHO, RSHO]
///       ...
///     shoulders: {left: LSHO, right: RSHO}   # required: both markers of the torso
///     aliases:                     # optional: other spelling -> marker name
///       LFRA: LFRM
///     optional: [LUPA, RUPA]       # optional: markers trials often lack (no absence warning)
///     weights: {RFHD: 0.5}         # optional: marker -> weight w > 0 of its residual (default 1)
///     off: [RBAC]                  # optional: markers left out of calibration and IK
///     ignore: ['*Angles', 'PEL[OALP]', '\*[0-9]*']   # optional: glob patterns (see glob.h)
///     strip_prefix: true           # optional, default true: "male:LSHO" matches LSHO
///
/// A marker's weight w scales its squared residual (w |h - y|^2) in the calibration's chain fits
/// (paper Section 4) and in the per-frame IK (Eq. 9); a marker that is off is treated as absent from
/// every trial. A trial may override both (ApplyMarkerOverride, the tools' --marker NAME=off|on|W).
///
/// Marker names are case-sensitive, non-empty, without blanks and without ':'. A label of a trial
/// is matched (MatchLabels) in this order: its name as a marker or alias; the text after its last
/// ':' as a marker or alias (when strip_prefix); an ignore pattern (against the whole label and the
/// text after ':'); otherwise it is unmatched. Markers therefore win over ignore patterns.

#include <array>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/kinematics/body_part.h"

namespace mimic {

/// Thrown for a marker set that cannot be read or is invalid. The message starts with the file (or
/// the source name given to ParseMarkerSet) and names the YAML field, e.g.
/// "core/markersets/x.yaml: parts.l_upper_arm[1]: marker 'LELB' is already in parts.l_lower_arm".
class MarkerSetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Another spelling of a marker name.
struct MarkerAlias {
  std::string label;   ///< the other spelling, as it appears in files
  std::string marker;  ///< the marker of the set it stands for
};

/// A validated marker set, as LoadMarkerSet / ParseMarkerSet build it. Indices ("marker i") are
/// into `markers`, in the order the file lists them (parts in file order, markers in list order).
struct MarkerSet {
  std::string name;         ///< e.g. "cmu"
  std::string source;       ///< the file it was read from (for messages)
  std::string description;  ///< free text from the file ("" when absent)
  std::vector<std::string> markers;    ///< marker names (num_markers)
  std::vector<BodyPart> marker_parts;  ///< body part of each marker (num_markers)
  std::array<std::vector<int>, kNumBodyParts> part_markers;  ///< markers of each part, by BodyPart
  int left_shoulder = -1;   ///< marker index of the left shoulder marker (on the torso)
  int right_shoulder = -1;  ///< marker index of the right shoulder marker (on the torso)
  std::vector<bool> optional;        ///< per marker: whether a trial may lack it without warning
  std::vector<double> weight;        ///< per marker: weight w > 0 of its residual (1 unless set)
  std::vector<bool> off;             ///< per marker: left out of calibration and IK
  std::vector<MarkerAlias> aliases;  ///< other spellings, in file order
  std::vector<std::string> ignore;   ///< glob patterns of labels that are not markers
  bool strip_prefix = true;          ///< whether "subject:NAME" labels match NAME
  /// Non-fatal findings of the validation, each naming the file and field: body parts with fewer
  /// than 3 markers (Arun's fit of that part is impossible), ignore patterns that also match
  /// marker names.
  std::vector<std::string> warnings;

  int num_markers() const { return static_cast<int>(markers.size()); }
  /// The marker named `name` exactly, or by an alias; -1 when none.
  int MarkerIndex(std::string_view name) const;
  /// Whether `label` (whole, or the text after its last ':' when strip_prefix) matches an ignore
  /// pattern. Does not look at marker names.
  bool IsIgnored(std::string_view label) const;
};

/// Parses and validates a marker set from YAML text; `source` names it in messages (a path, or
/// e.g. "<inline>") and, without a `name:` field, gives its name (its file stem). Throws
/// MarkerSetError for: YAML syntax errors; an unknown top-level field; a missing or non-map `parts`;
/// an unknown body part or one listed twice; a marker list that is not a list of names; an empty
/// or malformed marker name; a marker in two parts (or twice in one); a missing `shoulders` field
/// or one of its markers missing, not in the set, not on the torso, or both the same; an alias that
/// is itself a marker, whose target is not a marker, or listed twice; an optional marker that is not
/// a marker of the set or is listed twice; a weight for a marker not in the set, listed twice, or not
/// a finite number > 0; an off marker not in the set, listed twice, or a shoulder marker (Eq. 4-6
/// needs both); a malformed ignore pattern; a non-boolean strip_prefix. Body parts with fewer than 3 markers go to `warnings`.
MarkerSet ParseMarkerSet(const std::string& yaml_text, const std::string& source);

/// Reads and validates a marker set. `path_or_name` is a path to a YAML file, or the bare name of a
/// shipped set ("cmu", "plug_in_gait", "synthetic": no '/' and no .yaml/.yml suffix), which is
/// looked up in ShippedMarkerSetDirectory(). Throws MarkerSetError as ParseMarkerSet does, and for
/// an unreadable file or an unknown shipped name (the message lists the shipped names).
MarkerSet LoadMarkerSet(const std::string& path_or_name);

/// Applies one per-trial override `spec` to `set`: "NAME=off" switches the marker off, "NAME=on" on
/// again, "NAME=W" (a finite number > 0) sets its weight and switches it on. NAME is a marker of
/// the set or an alias. Throws MarkerSetError naming the spec for a malformed spec, an unknown
/// marker (the message lists the set's markers), a bad weight, or a shoulder marker switched off.
void ApplyMarkerOverride(MarkerSet& set, const std::string& spec);

/// The markers of `set` that are off, in set order.
std::vector<std::string> OffMarkers(const MarkerSet& set);

/// The file LoadMarkerSet reads for `path_or_name` (whether or not it exists).
std::string MarkerSetPath(const std::string& path_or_name);

/// The folder of the shipped marker sets: ResourcePath("core/markersets") (core/resources).
std::string ShippedMarkerSetDirectory();

/// Names of the shipped marker sets (file stems of *.yaml there), sorted.
std::vector<std::string> ShippedMarkerSets();

/// What a trial label turned out to be.
enum class LabelKind {
  kMarker,     ///< a marker of the set (directly, by alias, or after stripping a prefix)
  kDuplicate,  ///< a marker of the set already matched by an earlier label (that one is used)
  kIgnored,    ///< matches an ignore pattern
  kUnmatched,  ///< none of the above
};

/// The name of a LabelKind ("marker", "duplicate", "ignored", "unmatched").
std::string_view LabelKindName(LabelKind kind);

/// How one trial label was matched.
struct LabelMatch {
  LabelKind kind = LabelKind::kUnmatched;
  int marker = -1;  ///< marker index for kMarker and kDuplicate, else -1
};

/// The correspondence between a marker set and the labels (columns) of one trial.
struct MarkerMapping {
  std::vector<int> marker_column;   ///< per marker of the set: trial column, or -1 (num_markers)
  std::vector<LabelMatch> labels;   ///< per trial label (num_labels)
  /// Problems for this trial: labels that match nothing (listed), non-optional markers of the set
  /// the trial lacks, duplicate labels, body parts left with fewer than 3 markers, a missing
  /// shoulder marker.
  std::vector<std::string> warnings;

  /// Number of markers of the set found in the trial.
  int num_matched() const;
  /// Number of the part's markers found in the trial.
  int num_matched(const MarkerSet& set, BodyPart part) const;
  /// Whether both shoulder markers are in the trial.
  bool has_shoulders(const MarkerSet& set) const;
};

/// The trial columns of the markers of `set` on `parts` that the trial has and that are not off.
std::vector<int> PartColumns(const MarkerSet& set, const MarkerMapping& mapping, std::initializer_list<BodyPart> parts);

/// Matches trial labels (e.g. MarkerTrial::labels) to the markers of `set` as described at the top
/// of this file. Blanks around labels are ignored. Never throws for any label list.
MarkerMapping MatchLabels(const MarkerSet& set, const std::vector<std::string>& labels);

}  // namespace mimic
