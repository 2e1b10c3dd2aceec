#include "core/markerset/marker_set.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace mimic {
namespace {

std::vector<std::string> Split(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string word; in >> word;) out.push_back(word);
  return out;
}

/// A small valid set, to which each validation test adds one fault.
constexpr const char* kValidYaml = R"(
parts:
  head: [LFHD, RFHD, BHD]
  torso: [C7, STRN, LSHO, RSHO]
  pelvis: [LASI, RASI, SACR]
shoulders: {left: LSHO, right: RSHO}
)";

/// The message ParseMarkerSet throws for `yaml`, or "" when it does not throw.
std::string ErrorOf(const std::string& yaml, const std::string& source = "test.yaml") {
  try {
    ParseMarkerSet(yaml, source);
  } catch (const MarkerSetError& e) {
    return e.what();
  }
  return "";
}

bool AnyContains(const std::vector<std::string>& messages, const std::string& a,
                 const std::string& b = "") {
  for (const std::string& m : messages) {
    if (m.find(a) != std::string::npos && m.find(b) != std::string::npos) return true;
  }
  return false;
}

// ---- the shipped sets ----

TEST(ShippedMarkerSets, AllFourAreShipped) {
  const std::vector<std::string> names = ShippedMarkerSets();
  for (const char* expected : {"cmu", "opensim", "plug_in_gait", "synthetic"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

TEST(ShippedMarkerSets, EveryShippedSetLoadsWithShouldersOnTheTorso) {
  for (const std::string& name : ShippedMarkerSets()) {
    SCOPED_TRACE(name);
    const MarkerSet set = LoadMarkerSet(name);
    EXPECT_EQ(set.name, name);
    EXPECT_EQ(set.source, MarkerSetPath(name));
    ASSERT_GE(set.left_shoulder, 0);
    ASSERT_GE(set.right_shoulder, 0);
    EXPECT_EQ(set.marker_parts[set.left_shoulder], BodyPart::kTorso);
    EXPECT_EQ(set.marker_parts[set.right_shoulder], BodyPart::kTorso);
    EXPECT_EQ(set.markers.size(), set.marker_parts.size());
    EXPECT_EQ(set.markers.size(), set.optional.size());
    // no ignore pattern of a shipped set swallows one of its own markers
    EXPECT_FALSE(AnyContains(set.warnings, "also matches marker names")) << set.warnings[0];
    // every marker is in exactly its part's list
    int listed = 0;
    for (BodyPart part : AllBodyParts()) {
      for (int m : set.part_markers[static_cast<int>(part)]) {
        EXPECT_EQ(set.marker_parts[m], part);
        ++listed;
      }
    }
    EXPECT_EQ(listed, set.num_markers());
  }
}

TEST(ShippedMarkerSets, SyntheticIsExactlyThePerformersSet) {
  const MarkerSet set = LoadMarkerSet("synthetic");
  const std::vector<std::pair<BodyPart, std::string>> expected = {
      {BodyPart::kHead, "LFHD RFHD BHD"},          {BodyPart::kTorso, "C7 STRN LSHO RSHO"},
      {BodyPart::kPelvis, "LASI RASI SACR"},       {BodyPart::kLeftUpperArm, "LUPA LUPP LELB"},
      {BodyPart::kLeftLowerArm, "LFRM LWRA LWRB"}, {BodyPart::kLeftHand, "LFIN LHND LTHM"},
      {BodyPart::kRightUpperArm, "RUPA RUPP RELB"}, {BodyPart::kRightLowerArm, "RFRM RWRA RWRB"},
      {BodyPart::kRightHand, "RFIN RHND RTHM"},    {BodyPart::kLeftUpperLeg, "LTHI LTHF LKNE"},
      {BodyPart::kLeftLowerLeg, "LSHN LTIB LANK"}, {BodyPart::kLeftFoot, "LHEE LTOE LMT5"},
      {BodyPart::kRightUpperLeg, "RTHI RTHF RKNE"}, {BodyPart::kRightLowerLeg, "RSHN RTIB RANK"},
      {BodyPart::kRightFoot, "RHEE RTOE RMT5"}};
  EXPECT_EQ(set.num_markers(), 46);
  for (const auto& [part, names] : expected) {
    std::vector<std::string> got;
    for (int m : set.part_markers[static_cast<int>(part)]) got.push_back(set.markers[m]);
    EXPECT_EQ(got, Split(names)) << BodyPartName(part);
  }
  EXPECT_EQ(set.markers[set.left_shoulder], "LSHO");
  EXPECT_EQ(set.markers[set.right_shoulder], "RSHO");
  EXPECT_TRUE(set.warnings.empty()) << set.warnings[0];  // >= 3 markers on every part
}

TEST(ShippedMarkerSets, CmuAssignsMarkersToTheirBones) {
  const MarkerSet set = LoadMarkerSet("cmu");
  EXPECT_EQ(set.num_markers(), 41);
  const std::vector<std::pair<std::string, BodyPart>> expected = {
      {"LFHD", BodyPart::kHead},          {"RBHD", BodyPart::kHead},
      {"C7", BodyPart::kTorso},           {"T10", BodyPart::kTorso},
      {"CLAV", BodyPart::kTorso},         {"STRN", BodyPart::kTorso},
      {"RBAC", BodyPart::kTorso},         {"LSHO", BodyPart::kTorso},
      {"RSHO", BodyPart::kTorso},         {"LUPA", BodyPart::kLeftUpperArm},
      {"LELB", BodyPart::kLeftUpperArm},  {"RELB", BodyPart::kRightUpperArm},
      {"LFRM", BodyPart::kLeftLowerArm},  {"LWRA", BodyPart::kLeftLowerArm},
      {"RWRB", BodyPart::kRightLowerArm}, {"LFIN", BodyPart::kLeftHand},
      {"RFIN", BodyPart::kRightHand},     {"LFWT", BodyPart::kPelvis},
      {"RBWT", BodyPart::kPelvis},        {"LTHI", BodyPart::kLeftUpperLeg},
      {"RKNE", BodyPart::kRightUpperLeg}, {"LSHN", BodyPart::kLeftLowerLeg},
      {"RANK", BodyPart::kRightLowerLeg}, {"LHEE", BodyPart::kLeftFoot},
      {"RTOE", BodyPart::kRightFoot},     {"RMT5", BodyPart::kRightFoot}};
  for (const auto& [name, part] : expected) {
    const int m = set.MarkerIndex(name);
    ASSERT_GE(m, 0) << name;
    EXPECT_EQ(set.marker_parts[m], part) << name;
  }
  // the parts with only one or two markers are reported
  EXPECT_TRUE(AnyContains(set.warnings, "parts.l_hand", "1 marker (LFIN)"));
  EXPECT_TRUE(AnyContains(set.warnings, "parts.r_upper_leg", "2 markers (RTHI, RKNE)"));
  EXPECT_FALSE(AnyContains(set.warnings, "parts.l_foot"));
}

TEST(ShippedMarkerSets, PlugInGaitIgnoresModelOutputsButNotMarkers) {
  const MarkerSet set = LoadMarkerSet("plug_in_gait");
  for (const char* label : {"LHipAngles", "LAbsAnkleAngle", "PELO", "LFEA", "RTIP", "LTOL",
                            "HEDO", "TRXP", "LCLA", "RHUL", "LRAO", "RHNP", "CentreOfMassFloor",
                            "LNormalisedGRF", "RKneeMoment", "LWaistPower", "LHipForce", "*113"}) {
    EXPECT_TRUE(set.IsIgnored(label)) << label;
  }
  for (const char* marker : {"LTIB", "LTOE", "RASI", "CLAV", "RFIN", "LFRM"}) {
    EXPECT_FALSE(set.IsIgnored(marker)) << marker;
    EXPECT_GE(set.MarkerIndex(marker), 0) << marker;
  }
  EXPECT_EQ(set.MarkerIndex("LFRA"), set.MarkerIndex("LFRM"));  // alias
}

// ---- validation messages ----

TEST(MarkerSetValidation, AValidSetParses) {
  const MarkerSet set = ParseMarkerSet(kValidYaml, "dir/small.yaml");
  EXPECT_EQ(set.name, "small");  // from the file stem
  EXPECT_EQ(set.num_markers(), 10);
  EXPECT_EQ(set.markers[set.left_shoulder], "LSHO");
}

TEST(MarkerSetValidation, UnknownBodyPartNamesFileFieldAndKnownParts) {
  const std::string e = ErrorOf(std::string(kValidYaml) + "\nparts_x: 1\n");
  EXPECT_NE(e.find("test.yaml: parts_x: unknown field"), std::string::npos) << e;
  const std::string yaml = R"(
parts:
  torso: [C7, STRN, LSHO, RSHO]
  left_forearm: [A, B, C]
shoulders: {left: LSHO, right: RSHO}
)";
  const std::string part = ErrorOf(yaml);
  EXPECT_NE(part.find("test.yaml: parts.left_forearm: unknown body part 'left_forearm'"),
            std::string::npos)
      << part;
  EXPECT_NE(part.find("l_lower_arm"), std::string::npos) << part;  // lists the known names
}

TEST(MarkerSetValidation, MarkerInTwoParts) {
  const std::string yaml = R"(
parts:
  torso: [C7, STRN, LSHO, RSHO]
  l_upper_arm: [LUPA, LELB]
  l_lower_arm: [LELB, LWRA]
shoulders: {left: LSHO, right: RSHO}
)";
  const std::string e = ErrorOf(yaml);
  EXPECT_NE(e.find("test.yaml: parts.l_lower_arm[0]: marker 'LELB' is already in parts.l_upper_arm"),
            std::string::npos)
      << e;
  const std::string twice = ErrorOf(R"(
parts: {torso: [C7, LSHO, RSHO, C7]}
shoulders: {left: LSHO, right: RSHO}
)");
  EXPECT_NE(twice.find("parts.torso[3]: marker 'C7' listed twice"), std::string::npos) << twice;
}

TEST(MarkerSetValidation, NoShoulderPair) {
  const std::string missing = ErrorOf(R"(
parts: {torso: [C7, STRN, LSHO, RSHO]}
)");
  EXPECT_NE(missing.find("test.yaml: shoulders: missing"), std::string::npos) << missing;
  const std::string one = ErrorOf(R"(
parts: {torso: [C7, STRN, LSHO, RSHO]}
shoulders: {left: LSHO}
)");
  EXPECT_NE(one.find("shoulders.right: missing"), std::string::npos) << one;
  const std::string same = ErrorOf(R"(
parts: {torso: [C7, STRN, LSHO, RSHO]}
shoulders: {left: LSHO, right: LSHO}
)");
  EXPECT_NE(same.find("shoulders: left and right are the same marker 'LSHO'"), std::string::npos)
      << same;
  const std::string unknown = ErrorOf(R"(
parts: {torso: [C7, STRN, LSHO, RSHO]}
shoulders: {left: LSHO, right: RSHX}
)");
  EXPECT_NE(unknown.find("shoulders.right: 'RSHX' is not a marker of the set"), std::string::npos)
      << unknown;
}

TEST(MarkerSetValidation, ShoulderMarkerNotOnTheTorso) {
  const std::string e = ErrorOf(R"(
parts:
  torso: [C7, STRN, T10]
  l_upper_arm: [LSHO, LUPA, LELB]
  r_upper_arm: [RSHO, RUPA, RELB]
shoulders: {left: LSHO, right: RSHO}
)");
  EXPECT_NE(e.find("test.yaml: shoulders.left: 'LSHO' is on l_upper_arm"), std::string::npos) << e;
  EXPECT_NE(e.find("must be on the torso"), std::string::npos) << e;
}

TEST(MarkerSetValidation, FewerThanThreeMarkersIsAWarningNamingThePart) {
  const MarkerSet set = ParseMarkerSet(R"(
parts:
  torso: [C7, STRN, LSHO, RSHO]
  l_hand: [LFIN]
  r_hand: [RFIN, RTHM]
shoulders: {left: LSHO, right: RSHO}
)",
                                       "hands.yaml");
  EXPECT_TRUE(AnyContains(set.warnings, "hands.yaml: parts.l_hand: 1 marker (LFIN)", "Arun"));
  EXPECT_TRUE(AnyContains(set.warnings, "hands.yaml: parts.r_hand: 2 markers (RFIN, RTHM)"));
  EXPECT_TRUE(AnyContains(set.warnings, "hands.yaml: parts.pelvis: no markers"));
  EXPECT_FALSE(AnyContains(set.warnings, "parts.torso"));
  // 15 parts, only the torso has 3 or more
  EXPECT_EQ(set.warnings.size(), 14u);
}

TEST(MarkerSetValidation, MalformedFieldsAreNamed) {
  const auto expect = [](const std::string& yaml, const std::string& fragment) {
    const std::string e = ErrorOf(yaml);
    EXPECT_NE(e.find(fragment), std::string::npos) << "wanted '" << fragment << "', got '" << e << "'";
  };
  const std::string shoulders = "shoulders: {left: LSHO, right: RSHO}\n";
  expect("- a\n- b\n", "test.yaml: expected a YAML map at the top level");
  expect("parts: [a, b]\n" + shoulders, "test.yaml: parts: expected a map");
  expect(shoulders, "test.yaml: parts: missing");
  expect("parts: {torso: LSHO}\n" + shoulders, "parts.torso: expected a list of marker names");
  expect("parts: {torso: [LSHO, RSHO, 'A B']}\n" + shoulders,
         "parts.torso[2]: marker name 'A B' contains blanks");
  expect("parts: {torso: [LSHO, RSHO, 'm:X']}\n" + shoulders, "parts.torso[2]: marker name 'm:X'");
  expect("parts: {torso: [LSHO, RSHO, '']}\n" + shoulders, "parts.torso[2]: empty marker name");
  expect("parts: {torso: [LSHO, RSHO, [X]]}\n" + shoulders, "parts.torso[2]: expected a marker name");
  expect("parts: {torso: [LSHO, RSHO]}\nparts: {head: [A]}\n" + shoulders,
         "test.yaml: parts: field listed twice");
  expect("parts: {torso: [LSHO, RSHO], torso: [C7]}\n" + shoulders,
         "test.yaml: parts.torso: body part listed twice");
  expect("parts: {torso: [LSHO, RSHO]}\nshoulders: {left: LSHO, right: RSHO, left: RSHO}\n",
         "shoulders.left: listed twice");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "aliases: {LSHO: RSHO}\n",
         "aliases.LSHO: 'LSHO' is itself a marker of the set");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "aliases: {LSH: LSHX}\n",
         "aliases.LSH: target 'LSHX' is not a marker of the set");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "aliases: [LSH]\n",
         "aliases: expected a map");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "ignore: ['*x', '[ab']\n",
         "test.yaml: ignore[1]: pattern '[ab': unterminated '['");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "ignore: '*x'\n",
         "ignore: expected a list of glob patterns");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "optional: [XX]\n",
         "optional[0]: 'XX' is not a marker of the set");
  expect("parts: {torso: [LSHO, RSHO]}\n" + shoulders + "strip_prefix: maybe\n",
         "strip_prefix: expected true or false, not 'maybe'");
  expect("parts: {torso: [LSHO, RSHO]}\nshoulders: {left: LSHO, right: RSHO, mid: C7}\n",
         "shoulders.mid: unknown field");
  expect("parts: {torso: [LSHO, RSHO\n", "test.yaml: YAML:");
}

TEST(MarkerSetValidation, IgnorePatternShadowedByAMarkerIsAWarning) {
  const MarkerSet clean =
      ParseMarkerSet(std::string(kValidYaml) + "ignore: ['*0', 'PELO']\n", "s.yaml");
  EXPECT_FALSE(AnyContains(clean.warnings, "also matches marker names"));
  const MarkerSet shadow =
      ParseMarkerSet(std::string(kValidYaml) + "ignore: ['*HD', 'PELO']\n", "s.yaml");
  EXPECT_TRUE(AnyContains(shadow.warnings,
                          "s.yaml: ignore[0]: pattern '*HD' also matches marker names "
                          "(LFHD, RFHD, BHD)"));
  EXPECT_FALSE(AnyContains(shadow.warnings, "ignore[1]"));
}

// ---- loading from files ----

class MarkerSetFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("mimic_marker_set_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(MarkerSetFile, LoadsAPathAndNamesTheFileInErrors) {
  const std::string good = Write("mine.yaml", kValidYaml);
  EXPECT_EQ(LoadMarkerSet(good).name, "mine");
  EXPECT_EQ(LoadMarkerSet(good).source, good);
  const std::string bad = Write("bad.yaml", "parts: {torso: [LSHO, RSHO], hed: [A]}\n");
  try {
    LoadMarkerSet(bad);
    FAIL() << "no error for " << bad;
  } catch (const MarkerSetError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ": parts.hed: unknown body part"), std::string::npos)
        << e.what();
  }
}

TEST_F(MarkerSetFile, MissingFileAndUnknownShippedName) {
  const std::string path = (dir_ / "absent.yaml").string();
  try {
    LoadMarkerSet(path);
    FAIL();
  } catch (const MarkerSetError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot open"), std::string::npos) << e.what();
  }
  try {
    LoadMarkerSet("no_such_set");
    FAIL();
  } catch (const MarkerSetError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown marker set 'no_such_set'"), std::string::npos) << m;
    EXPECT_NE(m.find("cmu, opensim, plug_in_gait, synthetic"), std::string::npos) << m;
  }
  EXPECT_EQ(MarkerSetPath("cmu"), ShippedMarkerSetDirectory() + "/cmu.yaml");
  EXPECT_EQ(MarkerSetPath("x/cmu"), "x/cmu");
  EXPECT_EQ(MarkerSetPath("cmu.yaml"), "cmu.yaml");
}

// ---- matching labels ----

TEST(MatchLabels, SubjectPrefixesAreStripped) {
  const MarkerSet set = ParseMarkerSet(kValidYaml, "s.yaml");
  const MarkerMapping mapping =
      MatchLabels(set, {"male:LSHO", "Bastian:RSHO", "a:b:C7", "  STRN ", "LFHD"});
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("LSHO")], 0);
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("RSHO")], 1);
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("C7")], 2);  // text after the last ':'
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("STRN")], 3);  // blanks trimmed
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("LFHD")], 4);
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("BHD")], -1);
  EXPECT_EQ(mapping.num_matched(), 5);
  EXPECT_TRUE(mapping.has_shoulders(set));
  for (const LabelMatch& label : mapping.labels) EXPECT_EQ(label.kind, LabelKind::kMarker);

  const MarkerSet strict =
      ParseMarkerSet(std::string(kValidYaml) + "strip_prefix: false\n", "strict.yaml");
  const MarkerMapping no_strip = MatchLabels(strict, {"male:LSHO", "RSHO"});
  EXPECT_EQ(no_strip.labels[0].kind, LabelKind::kUnmatched);
  EXPECT_EQ(no_strip.labels[1].kind, LabelKind::kMarker);
  EXPECT_FALSE(no_strip.has_shoulders(strict));
  EXPECT_TRUE(AnyContains(no_strip.warnings, "left shoulder marker LSHO is not in the trial"));
}

TEST(MatchLabels, AliasesGlobIgnoresDuplicatesAndUnmatched) {
  const MarkerSet set = ParseMarkerSet(std::string(kValidYaml) +
                                           "aliases: {SACRUM: SACR}\n"
                                           "ignore: ['\\*[0-9]*', '*Angles', 'PEL[OALP]']\n",
                                       "s.yaml");
  const MarkerMapping mapping = MatchLabels(
      set, {"SACRUM", "*0", "x:LHipAngles", "PELO", "PELX", "C7", "s:C7", "T10", "*12"});
  const auto kind = [&](int c) { return mapping.labels[c].kind; };
  EXPECT_EQ(kind(0), LabelKind::kMarker);
  EXPECT_EQ(mapping.labels[0].marker, set.MarkerIndex("SACR"));
  EXPECT_EQ(kind(1), LabelKind::kIgnored);
  EXPECT_EQ(kind(2), LabelKind::kIgnored);  // the pattern sees the text after the prefix
  EXPECT_EQ(kind(3), LabelKind::kIgnored);
  EXPECT_EQ(kind(4), LabelKind::kUnmatched);
  EXPECT_EQ(kind(5), LabelKind::kMarker);
  EXPECT_EQ(kind(6), LabelKind::kDuplicate);
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("C7")], 5);  // the first label wins
  EXPECT_EQ(kind(7), LabelKind::kUnmatched);                   // `\*[0-9]*` leaves T10 alone
  EXPECT_EQ(kind(8), LabelKind::kIgnored);
  EXPECT_TRUE(AnyContains(mapping.warnings, "2 labels match no marker", "PELX, T10"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "label 's:C7' (column 6) is a second label for marker C7"));
  EXPECT_TRUE(AnyContains(mapping.warnings,
                          "8 markers of marker set 's' (s.yaml) not in the trial: "
                          "LFHD, RFHD, BHD, STRN, LSHO, RSHO, LASI, RASI"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "body part head has 0 of its 3 markers"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "left shoulder marker LSHO is not in the trial"));
}

TEST(MatchLabels, OptionalMarkersAreNotReportedAbsent) {
  const MarkerSet set =
      ParseMarkerSet(std::string(kValidYaml) + "optional: [SACR, BHD]\n", "s.yaml");
  const MarkerMapping mapping =
      MatchLabels(set, Split("LFHD RFHD C7 STRN LSHO RSHO LASI RASI"));
  EXPECT_FALSE(AnyContains(mapping.warnings, "not in the trial"));
  // but a part left with too few markers still is
  EXPECT_TRUE(AnyContains(mapping.warnings, "body part head has 2 of its 3 markers"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "body part pelvis has 2 of its 3 markers"));
}

// Label lists of real recordings, as their folder READMEs in ../shared/data/mocap/ give them.
constexpr const char* kCmu135_02 =
    "male:LFHD male:RFHD male:LBHD male:RBHD male:C7 male:T10 male:CLAV male:STRN male:RBAC "
    "male:LSHO male:LUPA male:LELB male:LFRM male:LWRA male:LWRB male:LFIN male:RSHO male:RUPA "
    "male:RELB male:RFRM male:RWRA male:RWRB male:RFIN male:LFWT male:RFWT male:LBWT male:RBWT "
    "male:LTHI male:LKNE male:LSHN male:LANK male:LHEE male:LTOE male:LMT5 male:RTHI male:RKNE "
    "male:RSHN male:RANK male:RHEE male:RTOE male:RMT5";
constexpr const char* kHdm05 =
    "*0 *1 *2 Bastian:LFHD Bastian:RFHD Bastian:LBHD Bastian:RBHD Bastian:C7 Bastian:T10 "
    "Bastian:CLAV Bastian:STRN Bastian:RBAC Bastian:LSHO Bastian:LUPA Bastian:LELB Bastian:LFRM "
    "Bastian:LWRA Bastian:LWRB Bastian:LFIN Bastian:RSHO Bastian:RUPA Bastian:RELB Bastian:RFRM "
    "Bastian:RWRA Bastian:RWRB Bastian:RFIN Bastian:LFWT Bastian:RFWT Bastian:LBWT Bastian:RBWT "
    "Bastian:LTHI Bastian:LKNE Bastian:LSHN Bastian:LANK Bastian:LHEE Bastian:LTOE Bastian:LMT5 "
    "Bastian:RTHI Bastian:RKNE Bastian:RSHN Bastian:RANK Bastian:RHEE Bastian:RTOE Bastian:RMT5";
constexpr const char* kCmu01_01 =
    "LBWT RBWT LFWT LTHI RFRM RTHI RWRB RWRA STRN T10 RFIN RUPA LKNE RKNE LUPA CLAV LELB RSHO LFRM "
    "LSHN RSHN LBHD LFHD RBHD RFHD RANK LANK RHEE LHEE LTOE RTOE LMT5 RMT5 RFWT RELB RBAC LSHO C7 "
    "LWRA LFIN LWRB RBAC-1";
constexpr const char* kPigStatic =
    "LFHD RFHD LBHD RBHD C7 T10 CLAV STRN RBAK LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO RUPA RELB "
    "RFRM RWRA RWRB RFIN LASI RASI LPSI RPSI LTHI LKNE LTIB LANK LHEE LTOE RTHI RKNE RTIB RANK RHEE "
    "RTOE PELO PELA PELL PELP LFEO LFEA LFEL LFEP LTIO LTIA LTIL LTIP LFOO LFOA LFOL LFOP LTOO LTOA "
    "LTOL LTOP RFEO RFEA RFEL RFEP RTIO RTIA RTIL RTIP RFOO RFOA RFOL RFOP RTOO RTOA RTOL RTOP HEDO "
    "HEDA HEDL HEDP LCLO LCLA LCLL LCLP RCLO RCLA RCLL RCLP TRXO TRXA TRXL TRXP LHUO LHUA LHUL LHUP "
    "LRAO LRAA LRAL LRAP LHNO LHNA LHNL LHNP RHUO RHUA RHUL RHUP RRAO RRAA RRAL RRAP RHNO RHNA RHNL "
    "RHNP *115 *116 *152 LHipAngles LKneeAngles LAbsAnkleAngle LAnkleAngles RHipAngles RKneeAngles "
    "RAnkleAngles RAbsAnkleAngle LPelvisAngles RPelvisAngles LFootProgressAngles "
    "RFootProgressAngles RNeckAngles LNeckAngles RSpineAngles LSpineAngles LShoulderAngles "
    "LElbowAngles LWristAngles RShoulderAngles RElbowAngles RWristAngles RThoraxAngles "
    "LThoraxAngles RHeadAngles LHeadAngles LHipPower LKneePower LAnklePower RHipPower RKneePower "
    "RAnklePower LWaistPower RWaistPower LNeckPower RNeckPower LShoulderPower RShoulderPower "
    "LElbowPower RElbowPower LWristPower RWristPower LGroundReactionForce LNormalisedGRF "
    "RGroundReactionForce RNormalisedGRF LAnkleForce RAnkleForce RKneeForce LKneeForce RHipForce "
    "LHipForce LWaistForce RWaistForce LNeckForce RNeckForce LShoulderForce RShoulderForce "
    "LElbowForce RElbowForce LWristForce RWristForce LGroundReactionMoment RGroundReactionMoment "
    "LAnkleMoment RAnkleMoment RKneeMoment LKneeMoment RHipMoment LHipMoment LWaistMoment "
    "RWaistMoment LNeckMoment RNeckMoment LShoulderMoment RShoulderMoment LElbowMoment "
    "RElbowMoment LWristMoment RWristMoment CentreOfMass CentreOfMassFloor";

TEST(MatchLabels, Cmu135_02MatchesAll41Markers) {
  const MarkerSet set = LoadMarkerSet("cmu");
  const std::vector<std::string> labels = Split(kCmu135_02);
  ASSERT_EQ(labels.size(), 41u);
  const MarkerMapping mapping = MatchLabels(set, labels);
  EXPECT_EQ(mapping.num_matched(), 41);
  EXPECT_TRUE(mapping.warnings.empty()) << mapping.warnings[0];
  EXPECT_TRUE(mapping.has_shoulders(set));
  // columns follow the file: male:LSHO is column 9, male:RMT5 the last
  EXPECT_EQ(mapping.marker_column[set.left_shoulder], 9);
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("RMT5")], 40);
  EXPECT_EQ(mapping.num_matched(set, BodyPart::kTorso), 7);
}

TEST(MatchLabels, Hdm05IgnoresTheUnlabelledPoints) {
  const MarkerSet set = LoadMarkerSet("cmu");
  const std::vector<std::string> labels = Split(kHdm05);
  ASSERT_EQ(labels.size(), 44u);
  const MarkerMapping mapping = MatchLabels(set, labels);
  EXPECT_EQ(mapping.num_matched(), 41);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(mapping.labels[c].kind, LabelKind::kIgnored) << labels[c];
  EXPECT_TRUE(mapping.warnings.empty()) << mapping.warnings[0];
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("T10")], 8);  // `*0` does not catch T10
}

TEST(MatchLabels, Cmu01_01IgnoresTheSecondRbac) {
  const MarkerSet set = LoadMarkerSet("cmu");
  const MarkerMapping mapping = MatchLabels(set, Split(kCmu01_01));
  EXPECT_EQ(mapping.num_matched(), 41);
  EXPECT_EQ(mapping.labels.back().kind, LabelKind::kIgnored);
  EXPECT_TRUE(mapping.warnings.empty()) << mapping.warnings[0];
}

TEST(MatchLabels, PlugInGaitStaticTrialMatchesMarkersAndIgnoresModelOutputs) {
  const MarkerSet set = LoadMarkerSet("plug_in_gait");
  const std::vector<std::string> labels = Split(kPigStatic);
  const MarkerMapping mapping = MatchLabels(set, labels);
  EXPECT_EQ(mapping.num_matched(), 39);  // the 39 anatomical markers before PELO
  for (std::size_t c = 0; c < labels.size(); ++c) {
    EXPECT_EQ(mapping.labels[c].kind, c < 39 ? LabelKind::kMarker : LabelKind::kIgnored)
        << labels[c];
  }
  // only the optional markers are absent: no warning about absent markers or unmatched labels
  EXPECT_FALSE(AnyContains(mapping.warnings, "not in the trial"));
  EXPECT_FALSE(AnyContains(mapping.warnings, "match no marker"));
}

TEST(MatchLabels, CmuSetOnPlugInGaitLabelsReportsWhatIsMissing) {
  const MarkerSet set = LoadMarkerSet("cmu");
  const MarkerMapping mapping = MatchLabels(set, Split("LFHD RFHD LASI RASI LSHO RSHO RBAK"));
  EXPECT_EQ(mapping.marker_column[set.MarkerIndex("RBAC")], 6);  // by the RBAK alias
  EXPECT_TRUE(AnyContains(mapping.warnings, "2 labels match no marker", "LASI, RASI"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "body part pelvis has 0 of its 4 markers"));
  EXPECT_TRUE(AnyContains(mapping.warnings, "marker set 'cmu' (" + set.source + ")"));
}


// ---- weights, off, and per-trial overrides ----

TEST(MarkerWeights, DefaultsAreUnitWeightAndOn) {
  const MarkerSet set = ParseMarkerSet(kValidYaml, "test.yaml");
  ASSERT_EQ(set.weight.size(), set.markers.size());
  ASSERT_EQ(set.off.size(), set.markers.size());
  for (int m = 0; m < set.num_markers(); ++m) {
    EXPECT_EQ(set.weight[m], 1.0);
    EXPECT_FALSE(set.off[m]);
  }
  EXPECT_TRUE(OffMarkers(set).empty());
}

TEST(MarkerWeights, WeightsAndOffAreRead) {
  const MarkerSet set = ParseMarkerSet(std::string(kValidYaml) + "weights: {RFHD: 0.5, SACR: 10}\noff: [BHD]\n", "t.yaml");
  EXPECT_EQ(set.weight[set.MarkerIndex("RFHD")], 0.5);
  EXPECT_EQ(set.weight[set.MarkerIndex("SACR")], 10.0);
  EXPECT_EQ(set.weight[set.MarkerIndex("LFHD")], 1.0);
  EXPECT_TRUE(set.off[set.MarkerIndex("BHD")]);
  EXPECT_EQ(OffMarkers(set), std::vector<std::string>{"BHD"});
}

TEST(MarkerWeights, BadWeightsAndOffListsAreNamed) {
  const std::string base = kValidYaml;
  EXPECT_NE(ErrorOf(base + "weights: {XX: 1}\n").find("test.yaml: weights.XX: 'XX' is not a marker"), std::string::npos)
      << ErrorOf(base + "weights: {XX: 1}\n");
  for (const char* bad : {"0", "-1", "abc", ".nan", "inf"}) {
    const std::string e = ErrorOf(base + "weights: {RFHD: " + bad + "}\n");
    EXPECT_NE(e.find("weights.RFHD: weight '"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(ErrorOf(base + "weights: [RFHD]\n").find("weights: expected a map"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "off: [XX]\n").find("off[0]: 'XX' is not a marker"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "off: [BHD, BHD]\n").find("off[1]: marker 'BHD' listed twice"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "off: [LSHO]\n").find("off[0]: 'LSHO' is a shoulder marker"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "off: BHD\n").find("off: expected a list"), std::string::npos);
}

TEST(MarkerOverride, OffOnAndWeightByNameOrAlias) {
  MarkerSet set = LoadMarkerSet("cmu");
  ApplyMarkerOverride(set, "LFIN=off");
  EXPECT_TRUE(set.off[set.MarkerIndex("LFIN")]);
  ApplyMarkerOverride(set, "RBAK=0.25");  // an alias of RBAC
  EXPECT_EQ(set.weight[set.MarkerIndex("RBAC")], 0.25);
  ApplyMarkerOverride(set, "LFIN=on");
  EXPECT_FALSE(set.off[set.MarkerIndex("LFIN")]);
  ApplyMarkerOverride(set, "LFIN=off");
  ApplyMarkerOverride(set, "LFIN=2");  // a weight switches it on again
  EXPECT_FALSE(set.off[set.MarkerIndex("LFIN")]);
  EXPECT_EQ(set.weight[set.MarkerIndex("LFIN")], 2.0);
}

TEST(MarkerOverride, BadSpecsAreNamed) {
  MarkerSet set = LoadMarkerSet("cmu");
  auto error = [&](const std::string& spec) {
    try {
      ApplyMarkerOverride(set, spec);
    } catch (const MarkerSetError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("LFIN").find("marker override 'LFIN': expected NAME=off"), std::string::npos);
  EXPECT_NE(error("=off").find("expected NAME=off"), std::string::npos);
  EXPECT_NE(error("XYZ=off").find("'XYZ' is not a marker of the set cmu"), std::string::npos);
  EXPECT_NE(error("XYZ=off").find("LFHD"), std::string::npos);  // the set's markers are listed
  EXPECT_NE(error("LFIN=0").find("'0' is not off, on or a weight > 0"), std::string::npos);
  EXPECT_NE(error("LFIN=maybe").find("'maybe' is not off, on or a weight"), std::string::npos);
  EXPECT_NE(error("LSHO=off").find("LSHO is a shoulder marker"), std::string::npos);
}

TEST(PartColumns, TheColumnsOfAPartsMarkersThatAreOn) {
  MarkerSet set = LoadMarkerSet("synthetic");
  const std::vector<std::string> labels = {"LHEE", "C7", "RHEE", "LTOE", "LFHD"};
  MarkerMapping mapping = MatchLabels(set, labels);
  EXPECT_EQ(PartColumns(set, mapping, {BodyPart::kLeftFoot, BodyPart::kRightFoot}), (std::vector<int>{0, 3, 2}));
  ApplyMarkerOverride(set, "LTOE=off");
  EXPECT_EQ(PartColumns(set, mapping, {BodyPart::kLeftFoot}), (std::vector<int>{0}));
  EXPECT_EQ(PartColumns(set, mapping, {BodyPart::kHead, BodyPart::kTorso}), (std::vector<int>{4, 1}));
}

// ---- OpenSim's example naming ----

TEST(ShippedMarkerSets, OpenSimMatchesGait2354HamnerAndRajagopalLabels) {
  const MarkerSet set = LoadMarkerSet("opensim");
  // the 41 labels of the gait2354 and Hamner motion trials (shared/data/mocap/opensim/README.md)
  const std::vector<std::string> gait = Split(
      "R.ASIS L.ASIS V.Sacral R.Thigh.Upper R.Thigh.Front R.Thigh.Rear L.Thigh.Upper L.Thigh.Front L.Thigh.Rear "
      "R.Shank.Upper R.Shank.Front R.Shank.Rear L.Shank.Upper L.Shank.Front L.Shank.Rear R.Heel R.Midfoot.Sup "
      "R.Midfoot.Lat R.Toe.Tip L.Heel L.Midfoot.Sup L.Midfoot.Lat L.Toe.Tip Sternum R.Acromium L.Acromium R.Bicep "
      "L.Bicep R.Elbow L.Elbow R.Wrist.Med R.Wrist.Lat L.Wrist.Med L.Wrist.Lat R.Toe.Lat R.Toe.Med L.Toe.Lat "
      "L.Toe.Med R.Temple L.Temple Top.Head");
  const MarkerMapping g = MatchLabels(set, gait);
  EXPECT_EQ(g.num_matched(), 41);
  EXPECT_TRUE(g.has_shoulders(set));
  EXPECT_FALSE(AnyContains(g.warnings, "not in the trial")) << g.warnings[0];
  EXPECT_EQ(set.marker_parts[set.MarkerIndex("Top.Head")], BodyPart::kHead);
  EXPECT_EQ(set.marker_parts[set.MarkerIndex("L.Bicep")], BodyPart::kLeftUpperArm);
  EXPECT_EQ(set.marker_parts[set.MarkerIndex("R.Wrist.Lat")], BodyPart::kRightLowerArm);
  EXPECT_EQ(set.marker_parts[set.MarkerIndex("V.Sacral")], BodyPart::kPelvis);
  // Rajagopal's static trial: its spellings by alias, its computed points ignored
  const std::vector<std::string> rajagopal = Split(
      "R.Shoulder L.Shoulder R.Clavicle L.Clavicle R.Biceps R.Elbow R.MElbow R.Forearm R.Wrist L.Biceps L.Elbow "
      "L.MElbow L.Forearm L.Wrist R.ASIS L.ASIS R.PSIS S2 L.PSIS R.TH1 R.TH2 R.TH3 R.Knee R.MKnee R.SH1 R.SH2 R.SH3 "
      "R.SH4 R.Ankle R.MAnkle R.Heel R.MT5 R.Toe L.TH1 L.TH2 L.TH3 L.TH4 L.Knee L.MKnee L.SH1 L.SH2 L.SH3 L.Ankle "
      "L.MAnkle L.Heel L.MT5 L.Toe R_HJC L_HJC L.HeelGround L.ToeGround L.MT5Ground L.AnkleJoint L.AnkleJointGround "
      "L.KneeJoint R.HeelGround R.ToeGround R.MT5Ground R.AnkleJoint R.AnkleJointGround R.KneeJoint MidASIS MidPSIS "
      "MidClavicle");
  const MarkerMapping r = MatchLabels(set, rajagopal);
  EXPECT_EQ(r.num_matched(), 47);
  EXPECT_TRUE(r.has_shoulders(set));
  EXPECT_FALSE(AnyContains(r.warnings, "match no marker")) << r.warnings[0];
  EXPECT_EQ(r.marker_column[set.MarkerIndex("L.Acromium")], 1);  // L.Shoulder
  for (std::size_t c = 47; c < rajagopal.size(); ++c) EXPECT_EQ(r.labels[c].kind, LabelKind::kIgnored) << rajagopal[c];
}

// Found by tests/fuzz/run_fuzzer.sh markerset: a name from the file holding a NUL ended the message
// (what()) right after the file name; control characters are written as \xNN.
TEST(MarkerSetErrors, ControlCharactersOfNamesArePrintable) {
  const std::string e = ErrorOf(std::string(kValidYaml) + "\n\"a\\0b\\x01\": 1\n");
  EXPECT_NE(e.find("test.yaml: a\\x00b\\x01: unknown field"), std::string::npos) << e;
}

// A few kilobytes can list a thousand markers; every name lookup (parts, shoulders, optional,
// weights, off, aliases, and each label of MatchLabels) goes through one index, so such a set
// reads and matches like a small one, with the same answers.
TEST(MarkerSetScale, AThousandMarkersAreParsedAndMatchedByName) {
  std::vector<std::string> names;
  for (int m = 0; m < 1000; ++m) names.push_back("M" + std::to_string(m));
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ",") + n;
  const std::string yaml = "parts:\n  torso: [" + list + "]\nshoulders: {left: M0, right: M1}\n" +
                           "optional: [M2]\nweights: {M3: 2}\noff: [M4]\naliases: {XY: M5, XZ: M5}\n";
  const MarkerSet set = ParseMarkerSet(yaml, "many.yaml");
  ASSERT_EQ(set.num_markers(), 1000);
  EXPECT_EQ(set.markers[999], names[999]);
  EXPECT_EQ(set.left_shoulder, 0);
  EXPECT_EQ(set.right_shoulder, 1);
  EXPECT_TRUE(set.optional[2]);
  EXPECT_EQ(set.weight[3], 2.0);
  EXPECT_TRUE(set.off[4]);
  EXPECT_EQ(set.MarkerIndex("XZ"), 5);

  // a second listing of a late marker is still found
  EXPECT_NE(ErrorOf("parts:\n  torso: [" + list + "]\n  head: [" + names[998] + "]\n")
                .find("test.yaml: parts.head[0]: marker '" + names[998] + "' is already in parts.torso"),
            std::string::npos);

  // every marker by its name and by a prefixed name (the second a duplicate), and an alias
  std::vector<std::string> labels;
  for (const std::string& n : names) labels.push_back("sub:" + n);
  labels.push_back(names[500]);
  labels.push_back("XY");
  labels.push_back("nothing");
  const MarkerMapping mapping = MatchLabels(set, labels);
  ASSERT_EQ(mapping.marker_column.size(), 1000u);
  for (int m = 0; m < 1000; ++m) EXPECT_EQ(mapping.marker_column[m], m) << names[m];
  EXPECT_EQ(mapping.labels[1000].kind, LabelKind::kDuplicate);
  EXPECT_EQ(mapping.labels[1000].marker, 500);
  EXPECT_EQ(mapping.labels[1001].kind, LabelKind::kDuplicate);
  EXPECT_EQ(mapping.labels[1001].marker, 5);
  EXPECT_EQ(mapping.labels[1002].kind, LabelKind::kUnmatched);
}

}  // namespace
}  // namespace mimic
