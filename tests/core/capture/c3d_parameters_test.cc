#include "core/capture/c3d_parameters.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr std::size_t kSectionOffset = 0;

C3dParameterSection Parse(const std::vector<std::uint8_t>& bytes, std::vector<std::string>& warnings,
                          std::size_t limit = std::string::npos) {
  return ParseC3dParameters(bytes, kSectionOffset, std::min(limit, bytes.size()), warnings);
}

/// The byte index of the record named `name` (its name-length byte).
std::size_t RecordAt(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  for (std::size_t i = 4; i + 2 + name.size() <= bytes.size(); ++i) {
    if (bytes[i] == name.size() && std::equal(name.begin(), name.end(), bytes.begin() + i + 2)) return i;
  }
  ADD_FAILURE() << "no record " << name;
  return 0;
}

TEST(C3dParameters, WriterAndParserAgreeInEveryProcessorType) {
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    C3dParameterWriter w(processor);
    w.AddGroup(1, "POINT", "points");
    w.AddInt16(1, "USED", {40000});
    w.AddFloat(1, "RATE", {119.88f});
    w.AddString(1, "UNITS", std::string("mm\0\0", 4));
    w.AddStrings(1, "LABELS", {"LFHD", " RFHD", "Point    3"});
    w.AddInt16(2, "ACTUAL_END_FIELD", {0x1170, 0x0001}, {2});
    w.AddGroup(2, "TRIAL");  // a group may follow its parameters
    w.AddFloat(1, "MATRIX", {1, 2, 3, 4, 5, 6}, {3, 2});
    const std::vector<std::uint8_t> bytes = w.Finish();
    ASSERT_EQ(bytes.size() % kC3dBlockBytes, 0u);
    EXPECT_EQ(bytes[3], static_cast<std::uint8_t>(processor));

    std::vector<std::string> warnings;
    const C3dParameterSection s = Parse(bytes, warnings);
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    ASSERT_EQ(s.parameters.size(), 6u);
    EXPECT_EQ(*s.Find("point", "used")->Number(0, true), 40000);
    EXPECT_EQ(*s.Find("POINT", "USED")->Number(0), 40000 - 65536);  // signed unless asked
    EXPECT_FLOAT_EQ(*s.Find("POINT", "RATE")->Number(0), 119.88f);
    EXPECT_EQ(s.Find("POINT", "UNITS")->Strings(), std::vector<std::string>{"mm"});
    EXPECT_EQ(s.Find("POINT", "LABELS")->Strings(),
              (std::vector<std::string>{"LFHD", "RFHD", "Point    3"}));
    const C3dParameter* end = s.Find("TRIAL", "ACTUAL_END_FIELD");
    ASSERT_NE(end, nullptr);
    EXPECT_EQ(*end->Number(1, true) * 65536 + *end->Number(0, true), 70000);
    const C3dParameter* matrix = s.Find("POINT", "MATRIX");
    EXPECT_EQ(matrix->dims, (std::vector<int>{3, 2}));
    EXPECT_EQ(matrix->size(), 6u);
    EXPECT_EQ(*matrix->Number(5), 6.0);
    EXPECT_FALSE(matrix->Number(6).has_value());
    EXPECT_EQ(s.Find("POINT", "NOPE"), nullptr);
  }
}

TEST(C3dParameters, LockedParametersAndTheEndMarker) {
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {3});
  std::vector<std::uint8_t> bytes = w.Finish();
  bytes[RecordAt(bytes, "USED")] = static_cast<std::uint8_t>(-4);  // locked: negative name length
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(bytes, warnings);
  ASSERT_NE(s.Find("POINT", "USED"), nullptr);
  EXPECT_EQ(*s.Find("POINT", "USED")->Number(0), 3);
  EXPECT_TRUE(warnings.empty());
}

TEST(C3dParameters, AParameterLargerThanItsRecordIsDroppedAndTheWalkGoesOn) {
  // BTK's badParameterOffset.c3d: a declared size that disagrees with the offset to the next record
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "ANALOG");
  w.AddStrings(1, "UNITS", {"V", "V"});
  w.AddInt16(1, "USED", {2});
  std::vector<std::uint8_t> bytes = w.Finish();
  const std::size_t units = RecordAt(bytes, "UNITS");
  bytes[units + 2 + 5 + 2 + 1 + 1 + 1] = 200;  // the count dimension: 200 strings of 1 char
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(bytes, warnings);
  EXPECT_EQ(s.Find("ANALOG", "UNITS"), nullptr);
  EXPECT_TRUE(s.IsBroken("analog", "units"));
  ASSERT_NE(s.Find("ANALOG", "USED"), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("ANALOG:UNITS"), std::string::npos) << warnings[0];
}

TEST(C3dParameters, AWrongOffsetOverAWholeRecordIsSkippedOver) {
  // c3d.org sample02 sgi_*.c3d: an offset written in the wrong byte order
  C3dParameterWriter w(C3dProcessor::kMips);
  w.AddGroup(1, "POINT");
  w.AddStrings(1, "LABELS", {"A", "B"});
  w.AddInt16(1, "USED", {2});
  std::vector<std::uint8_t> bytes = w.Finish();
  const std::size_t labels = RecordAt(bytes, "LABELS");
  std::swap(bytes[labels + 8], bytes[labels + 9]);
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(bytes, warnings);
  EXPECT_NE(s.Find("POINT", "LABELS"), nullptr);
  EXPECT_NE(s.Find("POINT", "USED"), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("continued after the record's own end"), std::string::npos) << warnings[0];
}

TEST(C3dParameters, GarbageStopsTheWalkAndKeepsWhatCameBefore) {
  // c3d.org sample18: the section turns into garbage after some good records
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {2});
  w.AddInt16(1, "FRAMES", {9});
  std::vector<std::uint8_t> bytes = w.Finish();
  const std::size_t frames = RecordAt(bytes, "FRAMES");
  bytes[frames + 2] = 0x01;  // a control character in the name
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(bytes, warnings);
  EXPECT_NE(s.Find("POINT", "USED"), nullptr);
  EXPECT_EQ(s.parameters.size(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("non-printable"), std::string::npos);
}

TEST(C3dParameters, RecordsPastTheDeclaredBlockCountAreReadWithAWarning) {
  // BTK's parameterOverflow.c3d
  C3dParameterWriter w(C3dProcessor::kDec);
  w.AddGroup(1, "POINT");
  std::vector<std::string> labels(200, std::string(10, 'x'));
  w.AddStrings(1, "LABELS", labels);
  w.AddInt16(1, "USED", {200});
  std::vector<std::uint8_t> bytes = w.Finish();
  ASSERT_GT(bytes.size(), kC3dBlockBytes);
  bytes[2] = 1;
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(bytes, warnings);
  EXPECT_NE(s.Find("POINT", "USED"), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("past the 1 blocks"), std::string::npos) << warnings[0];
}

TEST(C3dParameters, TheWalkStopsAtTheLimit) {
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {2});
  w.AddInt16(1, "FRAMES", {9});
  const std::vector<std::uint8_t> bytes = w.Finish();
  const std::size_t frames = RecordAt(bytes, "FRAMES");
  const std::size_t frames_data_end = frames + 2 + 6 + 2 + 2 + 2;
  for (std::size_t limit = 0; limit < frames_data_end; ++limit) {
    std::vector<std::string> warnings;
    const C3dParameterSection s = Parse(bytes, warnings, limit);
    EXPECT_EQ(s.Find("POINT", "FRAMES"), nullptr) << limit;
    EXPECT_FALSE(warnings.empty()) << limit;
  }
  std::vector<std::string> warnings;
  EXPECT_NE(Parse(bytes, warnings, frames_data_end).Find("POINT", "FRAMES"), nullptr);
}

TEST(C3dParameters, DuplicatesKeepTheFirstAndAreCountedInOneWarning) {
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "PROCESSING");
  w.AddGroup(2, "PROCESSING");  // c3d.org sample33 defines this group twice
  w.AddInt16(1, "A", {1});
  w.AddInt16(2, "A", {2});
  w.AddInt16(1, "B", {3});
  w.AddInt16(2, "B", {4});
  std::vector<std::string> warnings;
  const C3dParameterSection s = Parse(w.Finish(), warnings);
  EXPECT_EQ(*s.Find("PROCESSING", "A")->Number(0), 1);
  EXPECT_EQ(*s.Find("PROCESSING", "B")->Number(0), 3);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("2 parameters appear more than once"), std::string::npos) << warnings[0];
}

TEST(C3dParameters, WriterRejectsWhatTheFormatCannotHold) {
  C3dParameterWriter w(C3dProcessor::kIntel);
  EXPECT_THROW(w.AddGroup(0, "POINT"), std::invalid_argument);
  EXPECT_THROW(w.AddGroup(1, ""), std::invalid_argument);
  EXPECT_THROW(w.AddInt16(1, "X", {1, 2}, {3}), std::invalid_argument);
  EXPECT_THROW(w.AddFloat(1, "X", std::vector<float>(256), {256}), std::invalid_argument);
  EXPECT_THROW(w.AddString(1, "X", std::string(256, 'a')), std::invalid_argument);
  EXPECT_THROW(w.AddStrings(1, "X", std::vector<std::string>(200, std::string(200, 'a'))),
               std::invalid_argument);  // 40000 bytes: more than a 16-bit offset spans
}

}  // namespace
}  // namespace mimic
