#include "core/markerset/marker_set.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_map>

#include <yaml-cpp/yaml.h>

#include "core/markerset/glob.h"
#include "core/resources/resource_path.h"

namespace mimic {
namespace {

/// Fewer markers than this on a part and Arun's SVD fit of its pose is impossible (paper Sec. 4, 6).
constexpr int kMinMarkersForFit = 3;

constexpr std::string_view kKnownFields[] = {"name",     "description", "parts",  "shoulders",   "optional",
                                             "weights",  "off",         "aliases", "ignore",     "strip_prefix"};

std::string Join(const std::vector<std::string>& items, std::string_view separator = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i].empty() ? "(blank)" : items[i];
  }
  return out;
}

std::string Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(first, last - first + 1));
}

/// The text after the last ':' of a label, or the label itself.
std::string_view AfterPrefix(std::string_view label) {
  const auto colon = label.rfind(':');
  return colon == std::string_view::npos ? label : label.substr(colon + 1);
}

std::string FileStem(const std::string& source) {
  return std::filesystem::path(source).stem().string();
}

/// `text` with control characters written as \xNN: names from a file go into messages, and a NUL
/// would end what() there.
std::string Printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

/// Marker name -> marker index, built once as the parts are read: every later lookup of a name
/// (shoulders, optional, weights, off, aliases) is then O(1), not a scan of all markers (which
/// made a few-kilobyte file of a thousand markers take tens of milliseconds).
using NameIndex = std::unordered_map<std::string, int>;

/// The index of marker `name`, or -1.
int Lookup(const NameIndex& index, const std::string& name) {
  const auto it = index.find(name);
  return it == index.end() ? -1 : it->second;
}

/// Builds messages "<source>: <field>: <text>".
class Reporter {
 public:
  explicit Reporter(const std::string& source) : source_(source) {}
  [[noreturn]] void Fail(const std::string& field, const std::string& text) const {
    throw MarkerSetError(source_ + ": " + Printable(field) + ": " + Printable(text));
  }
  std::string Warning(const std::string& field, const std::string& text) const {
    return source_ + ": " + Printable(field) + ": " + Printable(text);
  }

 private:
  const std::string& source_;
};

std::string ScalarOrFail(const YAML::Node& node, const Reporter& report, const std::string& field,
                         const std::string& what) {
  if (!node.IsScalar()) report.Fail(field, "expected " + what + ", not a list or map");
  return node.Scalar();
}

/// A marker name as the file gives it: a non-empty scalar without blanks or ':'.
std::string MarkerNameOrFail(const YAML::Node& node, const Reporter& report,
                             const std::string& field) {
  const std::string name = ScalarOrFail(node, report, field, "a marker name");
  if (name.empty()) report.Fail(field, "empty marker name");
  if (name.find_first_of(" \t\r\n") != std::string::npos) {
    report.Fail(field, "marker name '" + name + "' contains blanks");
  }
  if (name.find(':') != std::string::npos) {
    report.Fail(field, "marker name '" + name + "' contains ':' (prefixes are stripped at ':')");
  }
  return name;
}

std::string AllPartNames() {
  std::vector<std::string> names;
  for (BodyPart part : AllBodyParts()) names.emplace_back(BodyPartName(part));
  return Join(names);
}

void ParseParts(const YAML::Node& parts, const Reporter& report, MarkerSet& set, NameIndex& index) {
  if (!parts) report.Fail("parts", "missing (body part -> list of markers)");
  if (!parts.IsMap()) report.Fail("parts", "expected a map of body part -> list of markers");
  std::vector<std::string> part_field(kNumBodyParts);
  for (const auto& entry : parts) {
    const std::string key = ScalarOrFail(entry.first, report, "parts", "a body part name");
    const std::string field = "parts." + key;
    const auto part = BodyPartFromName(key);
    if (!part) report.Fail(field, "unknown body part '" + key + "' (known: " + AllPartNames() + ")");
    const int p = static_cast<int>(*part);
    if (!part_field[p].empty()) report.Fail(field, "body part listed twice");
    part_field[p] = field;
    const YAML::Node& list = entry.second;
    if (!list.IsSequence()) report.Fail(field, "expected a list of marker names");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string item_field = field + "[" + std::to_string(i) + "]";
      const std::string name = MarkerNameOrFail(list[i], report, item_field);
      const auto [found, inserted] = index.emplace(name, set.num_markers());
      if (!inserted) {
        const BodyPart other = set.marker_parts[found->second];
        if (other == *part) report.Fail(item_field, "marker '" + name + "' listed twice");
        report.Fail(item_field, "marker '" + name + "' is already in parts." +
                                    std::string(BodyPartName(other)));
      }
      set.part_markers[p].push_back(set.num_markers());
      set.markers.push_back(name);
      set.marker_parts.push_back(*part);
    }
  }
  // parts Arun's method cannot fit (a warning: the part may be tracked through its neighbours)
  for (BodyPart part : AllBodyParts()) {
    const auto& list = set.part_markers[static_cast<int>(part)];
    if (static_cast<int>(list.size()) >= kMinMarkersForFit) continue;
    const std::string field = "parts." + std::string(BodyPartName(part));
    std::vector<std::string> names;
    for (int m : list) names.push_back(set.markers[m]);
    const std::string what = list.empty() ? std::string("no markers")
                                          : std::to_string(list.size()) + " marker" +
                                                (list.size() == 1 ? "" : "s") + " (" + Join(names) +
                                                ")";
    set.warnings.push_back(report.Warning(
        field, what + ": fewer than " + std::to_string(kMinMarkersForFit) +
                   ", so Arun's fit of this part's pose is impossible"));
  }
}

void ParseShoulders(const YAML::Node& shoulders, const Reporter& report, MarkerSet& set,
                    const NameIndex& index) {
  if (!shoulders) {
    report.Fail("shoulders", "missing: the left and right shoulder markers of Eq. 4-6 "
                             "(shoulders: {left: NAME, right: NAME})");
  }
  if (!shoulders.IsMap()) report.Fail("shoulders", "expected a map {left: NAME, right: NAME}");
  std::set<std::string> seen;
  for (const auto& entry : shoulders) {
    const std::string key = ScalarOrFail(entry.first, report, "shoulders", "'left' or 'right'");
    if (key != "left" && key != "right") {
      report.Fail("shoulders." + key, "unknown field (expected 'left' and 'right')");
    }
    if (!seen.insert(key).second) report.Fail("shoulders." + key, "listed twice");
  }
  int* const slots[2] = {&set.left_shoulder, &set.right_shoulder};
  const char* const keys[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    const std::string field = std::string("shoulders.") + keys[s];
    const YAML::Node node = shoulders[keys[s]];
    if (!node) report.Fail(field, "missing");
    const std::string name = MarkerNameOrFail(node, report, field);
    const int m = Lookup(index, name);
    if (m < 0) {
      report.Fail(field, "'" + name + "' is not a marker of the set (list it under parts.torso)");
    }
    if (set.marker_parts[m] != BodyPart::kTorso) {
      const std::string part(BodyPartName(set.marker_parts[m]));
      report.Fail(field, "'" + name + "' is on " + part +
                             ", but the shoulder markers of Eq. 4-6 must be on the torso");
    }
    *slots[s] = m;
  }
  if (set.left_shoulder == set.right_shoulder) {
    report.Fail("shoulders", "left and right are the same marker '" +
                                 set.markers[set.left_shoulder] + "'");
  }
}

void ParseAliases(const YAML::Node& aliases, const Reporter& report, MarkerSet& set,
                  const NameIndex& index) {
  if (!aliases) return;
  if (!aliases.IsMap()) report.Fail("aliases", "expected a map of other spelling -> marker name");
  std::set<std::string> labels;
  for (const auto& entry : aliases) {
    const std::string label = MarkerNameOrFail(entry.first, report, "aliases");
    const std::string field = "aliases." + label;
    const std::string target = MarkerNameOrFail(entry.second, report, field);
    if (Lookup(index, label) >= 0) report.Fail(field, "'" + label + "' is itself a marker of the set");
    if (Lookup(index, target) < 0) report.Fail(field, "target '" + target + "' is not a marker of the set");
    if (!labels.insert(label).second) report.Fail(field, "alias listed twice");
    set.aliases.push_back({label, target});
  }
}

void ParseOptional(const YAML::Node& optional, const Reporter& report, MarkerSet& set,
                   const NameIndex& index) {
  set.optional.assign(set.num_markers(), false);
  if (!optional) return;
  if (!optional.IsSequence()) report.Fail("optional", "expected a list of marker names");
  for (std::size_t i = 0; i < optional.size(); ++i) {
    const std::string field = "optional[" + std::to_string(i) + "]";
    const std::string name = MarkerNameOrFail(optional[i], report, field);
    const int m = Lookup(index, name);
    if (m < 0) report.Fail(field, "'" + name + "' is not a marker of the set");
    if (set.optional[m]) report.Fail(field, "marker '" + name + "' listed twice");
    set.optional[m] = true;
  }
}

/// A weight as the file or a command line gives it: a finite number > 0, or nothing.
std::optional<double> ParseWeight(std::string_view text) {
  double w = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), w);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(w) || w <= 0.0) return std::nullopt;
  return w;
}

void ParseWeights(const YAML::Node& weights, const Reporter& report, MarkerSet& set,
                  const NameIndex& index) {
  set.weight.assign(set.num_markers(), 1.0);
  if (!weights) return;
  if (!weights.IsMap()) report.Fail("weights", "expected a map of marker name -> weight");
  std::set<std::string> seen;
  for (const auto& entry : weights) {
    const std::string name = MarkerNameOrFail(entry.first, report, "weights");
    const std::string field = "weights." + name;
    const int m = Lookup(index, name);
    if (m < 0) report.Fail(field, "'" + name + "' is not a marker of the set");
    if (!seen.insert(name).second) report.Fail(field, "listed twice");
    const std::string value = ScalarOrFail(entry.second, report, field, "a weight");
    const std::optional<double> w = ParseWeight(value);
    if (!w) report.Fail(field, "weight '" + value + "' is not a number > 0 (switch a marker off with off: [NAME])");
    set.weight[m] = *w;
  }
}

void ParseOff(const YAML::Node& off, const Reporter& report, MarkerSet& set, const NameIndex& index) {
  set.off.assign(set.num_markers(), false);
  if (!off) return;
  if (!off.IsSequence()) report.Fail("off", "expected a list of marker names");
  for (std::size_t i = 0; i < off.size(); ++i) {
    const std::string field = "off[" + std::to_string(i) + "]";
    const std::string name = MarkerNameOrFail(off[i], report, field);
    const int m = Lookup(index, name);
    if (m < 0) report.Fail(field, "'" + name + "' is not a marker of the set");
    if (set.off[m]) report.Fail(field, "marker '" + name + "' listed twice");
    if (m == set.left_shoulder || m == set.right_shoulder) {
      report.Fail(field, "'" + name + "' is a shoulder marker: the body frame of Eq. 4-6 needs it");
    }
    set.off[m] = true;
  }
}

void ParseIgnore(const YAML::Node& ignore, const Reporter& report, MarkerSet& set) {
  if (!ignore) return;
  if (!ignore.IsSequence()) report.Fail("ignore", "expected a list of glob patterns");
  for (std::size_t i = 0; i < ignore.size(); ++i) {
    const std::string field = "ignore[" + std::to_string(i) + "]";
    const std::string pattern = ScalarOrFail(ignore[i], report, field, "a glob pattern");
    const std::string error = GlobError(pattern);
    if (!error.empty()) report.Fail(field, "pattern '" + pattern + "': " + error);
    // a pattern that also matches markers is shadowed by them: harmless, but likely a slip
    std::vector<std::string> shadowed;
    for (const std::string& m : set.markers) {
      if (GlobMatch(pattern, m)) shadowed.push_back(m);
    }
    for (const MarkerAlias& a : set.aliases) {
      if (GlobMatch(pattern, a.label)) shadowed.push_back(a.label);
    }
    if (!shadowed.empty()) {
      set.warnings.push_back(report.Warning(
          field, "pattern '" + pattern + "' also matches marker names (" + Join(shadowed) +
                     "); markers take precedence"));
    }
    set.ignore.push_back(pattern);
  }
}

}  // namespace

int MarkerSet::MarkerIndex(std::string_view label) const {
  for (int i = 0; i < num_markers(); ++i) {
    if (markers[i] == label) return i;
  }
  for (const MarkerAlias& alias : aliases) {
    if (alias.label == label) return MarkerIndex(alias.marker);
  }
  return -1;
}

bool MarkerSet::IsIgnored(std::string_view label) const {
  const std::string_view stripped = AfterPrefix(label);
  for (const std::string& pattern : ignore) {
    if (GlobMatch(pattern, label)) return true;
    if (strip_prefix && GlobMatch(pattern, stripped)) return true;
  }
  return false;
}

MarkerSet ParseMarkerSet(const std::string& yaml_text, const std::string& source) {
  const Reporter report(source);
  YAML::Node loaded;
  try {
    loaded = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw MarkerSetError(source + ": YAML: " + e.what());
  }
  // read through a const node: yaml-cpp's non-const operator[] may add missing keys
  const YAML::Node& root = loaded;
  if (!root.IsMap()) throw MarkerSetError(source + ": expected a YAML map at the top level");
  // yaml-cpp keeps duplicate keys; only the first would be read, so refuse them
  std::set<std::string> seen;
  for (const auto& entry : root) {
    const std::string key = ScalarOrFail(entry.first, report, "(top level)", "a field name");
    if (std::find(std::begin(kKnownFields), std::end(kKnownFields), key) == std::end(kKnownFields)) {
      std::vector<std::string> known(std::begin(kKnownFields), std::end(kKnownFields));
      report.Fail(key, "unknown field (known: " + Join(known) + ")");
    }
    if (!seen.insert(key).second) report.Fail(key, "field listed twice");
  }

  MarkerSet set;
  set.source = source;
  set.name = root["name"] ? ScalarOrFail(root["name"], report, "name", "a name") : FileStem(source);
  if (set.name.empty()) report.Fail("name", "empty");
  if (root["description"]) {
    set.description = ScalarOrFail(root["description"], report, "description", "text");
  }
  NameIndex index;
  ParseParts(root["parts"], report, set, index);
  ParseShoulders(root["shoulders"], report, set, index);
  ParseOptional(root["optional"], report, set, index);
  ParseWeights(root["weights"], report, set, index);
  ParseOff(root["off"], report, set, index);
  ParseAliases(root["aliases"], report, set, index);
  ParseIgnore(root["ignore"], report, set);
  if (const YAML::Node node = root["strip_prefix"]) {
    const std::string value = ScalarOrFail(node, report, "strip_prefix", "true or false");
    bool strip = true;
    if (!YAML::convert<bool>::decode(node, strip)) {
      report.Fail("strip_prefix", "expected true or false, not '" + value + "'");
    }
    set.strip_prefix = strip;
  }
  return set;
}

void ApplyMarkerOverride(MarkerSet& set, const std::string& spec) {
  const std::string where = "marker override '" + spec + "'";
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
    throw MarkerSetError(where + ": expected NAME=off, NAME=on or NAME=WEIGHT");
  }
  const std::string name = Trim(spec.substr(0, eq)), value = Trim(spec.substr(eq + 1));
  const int m = set.MarkerIndex(name);
  if (m < 0) {
    throw MarkerSetError(where + ": '" + name + "' is not a marker of the set " + set.name + " (" + set.source +
                         "; its markers: " + Join(set.markers) + ")");
  }
  if (set.weight.size() != set.markers.size()) set.weight.assign(set.num_markers(), 1.0);
  if (set.off.size() != set.markers.size()) set.off.assign(set.num_markers(), false);
  if (value == "off") {
    if (m == set.left_shoulder || m == set.right_shoulder) {
      throw MarkerSetError(where + ": " + set.markers[m] + " is a shoulder marker: the body frame of Eq. 4-6 needs it");
    }
    set.off[m] = true;
  } else if (value == "on") {
    set.off[m] = false;
  } else {
    const std::optional<double> w = ParseWeight(value);
    if (!w) throw MarkerSetError(where + ": '" + value + "' is not off, on or a weight > 0");
    set.weight[m] = *w;
    set.off[m] = false;
  }
}

std::vector<std::string> OffMarkers(const MarkerSet& set) {
  std::vector<std::string> out;
  for (int m = 0; m < set.num_markers(); ++m) {
    if (m < static_cast<int>(set.off.size()) && set.off[m]) out.push_back(set.markers[m]);
  }
  return out;
}

std::string ShippedMarkerSetDirectory() { return ResourcePath("core/markersets"); }

std::vector<std::string> ShippedMarkerSets() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(ShippedMarkerSetDirectory(), ec)) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

namespace {
bool IsBareName(const std::string& path_or_name) {
  const std::string ext = std::filesystem::path(path_or_name).extension().string();
  return path_or_name.find('/') == std::string::npos && ext != ".yaml" && ext != ".yml";
}
}  // namespace

std::string MarkerSetPath(const std::string& path_or_name) {
  if (!IsBareName(path_or_name)) return path_or_name;
  return ShippedMarkerSetDirectory() + "/" + path_or_name + ".yaml";
}

MarkerSet LoadMarkerSet(const std::string& path_or_name) {
  if (path_or_name.empty()) throw MarkerSetError("marker set: empty name or path");
  const std::string path = MarkerSetPath(path_or_name);
  std::error_code ec;
  if (IsBareName(path_or_name) && !std::filesystem::exists(path, ec)) {
    throw MarkerSetError("unknown marker set '" + path_or_name + "' (no " + path +
                         "); shipped sets: " + Join(ShippedMarkerSets()) +
                         "; or give the path of a .yaml file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MarkerSetError(path + ": cannot open marker set file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw MarkerSetError(path + ": error reading marker set file");
  return ParseMarkerSet(text.str(), path);
}

std::string_view LabelKindName(LabelKind kind) {
  switch (kind) {
    case LabelKind::kMarker: return "marker";
    case LabelKind::kDuplicate: return "duplicate";
    case LabelKind::kIgnored: return "ignored";
    case LabelKind::kUnmatched: return "unmatched";
  }
  return "?";
}

int MarkerMapping::num_matched() const {
  return static_cast<int>(std::count_if(marker_column.begin(), marker_column.end(),
                                        [](int c) { return c >= 0; }));
}

int MarkerMapping::num_matched(const MarkerSet& set, BodyPart part) const {
  int n = 0;
  for (int m : set.part_markers[static_cast<int>(part)]) {
    if (m < static_cast<int>(marker_column.size()) && marker_column[m] >= 0) ++n;
  }
  return n;
}

bool MarkerMapping::has_shoulders(const MarkerSet& set) const {
  const auto seen = [&](int m) {
    return m >= 0 && m < static_cast<int>(marker_column.size()) && marker_column[m] >= 0;
  };
  return seen(set.left_shoulder) && seen(set.right_shoulder);
}

std::vector<int> PartColumns(const MarkerSet& set, const MarkerMapping& mapping, std::initializer_list<BodyPart> parts) {
  std::vector<int> columns;
  for (int m = 0; m < set.num_markers(); ++m) {
    if (m < static_cast<int>(set.off.size()) && set.off[m]) continue;
    if (m >= static_cast<int>(mapping.marker_column.size()) || mapping.marker_column[m] < 0) continue;
    if (std::find(parts.begin(), parts.end(), set.marker_parts[m]) != parts.end()) columns.push_back(mapping.marker_column[m]);
  }
  return columns;
}

MarkerMapping MatchLabels(const MarkerSet& set, const std::vector<std::string>& labels) {
  MarkerMapping mapping;
  mapping.marker_column.assign(set.num_markers(), -1);
  mapping.labels.resize(labels.size());
  const std::string set_name = "marker set '" + set.name + "' (" + set.source + ")";

  // MarkerIndex of every name it knows, built once: a label is then found in O(1), not by a scan
  // of markers and aliases per label (quadratic in a set of a thousand markers)
  std::unordered_map<std::string_view, int> marker_of;
  for (int m = 0; m < set.num_markers(); ++m) marker_of.emplace(set.markers[m], m);
  for (const MarkerAlias& alias : set.aliases) {
    if (marker_of.count(alias.label) != 0) continue;  // a marker, or an earlier alias, comes first
    // what MarkerIndex(alias.marker) gives: a marker or an alias already entered, else the scan
    const auto target = marker_of.find(alias.marker);
    marker_of.emplace(alias.label, target != marker_of.end() ? target->second : set.MarkerIndex(alias.marker));
  }
  const auto marker_index = [&](std::string_view name) {
    const auto it = marker_of.find(name);
    return it == marker_of.end() ? -1 : it->second;
  };

  // each label: a marker (directly or after its prefix), else ignored, else unmatched
  std::vector<std::string> unmatched;
  for (std::size_t c = 0; c < labels.size(); ++c) {
    const std::string label = Trim(labels[c]);
    int marker = marker_index(label);
    if (marker < 0 && set.strip_prefix) marker = marker_index(AfterPrefix(label));
    LabelMatch& match = mapping.labels[c];
    if (marker >= 0) {
      match.marker = marker;
      int& column = mapping.marker_column[marker];
      if (column < 0) {
        match.kind = LabelKind::kMarker;
        column = static_cast<int>(c);
      } else {
        match.kind = LabelKind::kDuplicate;
        mapping.warnings.push_back("label '" + label + "' (column " + std::to_string(c) +
                                   ") is a second label for marker " + set.markers[marker] +
                                   "; column " + std::to_string(column) + " ('" +
                                   Trim(labels[column]) + "') is used");
      }
    } else if (set.IsIgnored(label)) {
      match.kind = LabelKind::kIgnored;
    } else {
      match.kind = LabelKind::kUnmatched;
      unmatched.push_back(label);
    }
  }
  if (!unmatched.empty()) {
    mapping.warnings.push_back(std::to_string(unmatched.size()) + " label" +
                               (unmatched.size() == 1 ? "" : "s") + " match no marker of " +
                               set_name + " and no ignore pattern: " + Join(unmatched));
  }

  // markers of the set the trial lacks (optional ones are expected to be absent at times)
  std::vector<std::string> absent;
  for (int m = 0; m < set.num_markers(); ++m) {
    const bool optional = m < static_cast<int>(set.optional.size()) && set.optional[m];
    if (mapping.marker_column[m] < 0 && !optional) absent.push_back(set.markers[m]);
  }
  if (!absent.empty()) {
    mapping.warnings.push_back(std::to_string(absent.size()) + " marker" +
                               (absent.size() == 1 ? "" : "s") + " of " + set_name +
                               " not in the trial: " + Join(absent));
  }

  // parts this trial leaves unfittable (those the set itself leaves so are in set.warnings)
  for (BodyPart part : AllBodyParts()) {
    const int in_set = static_cast<int>(set.part_markers[static_cast<int>(part)].size());
    const int in_trial = mapping.num_matched(set, part);
    if (in_trial < kMinMarkersForFit && in_trial < in_set) {
      mapping.warnings.push_back("body part " + std::string(BodyPartName(part)) + " has " +
                                 std::to_string(in_trial) + " of its " + std::to_string(in_set) +
                                 " markers in the trial: Arun's fit needs " +
                                 std::to_string(kMinMarkersForFit));
    }
  }

  // the shoulder pair defines the body frame (Eq. 4-6)
  const std::pair<int, const char*> shoulders[] = {{set.left_shoulder, "left"},
                                                   {set.right_shoulder, "right"}};
  for (const auto& [m, side] : shoulders) {
    if (m >= 0 && mapping.marker_column[m] < 0) {
      mapping.warnings.push_back(std::string(side) + " shoulder marker " + set.markers[m] +
                                 " is not in the trial: the body frame of Eq. 4-6 cannot be built");
    }
  }
  return mapping;
}

}  // namespace mimic
