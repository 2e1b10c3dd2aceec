#include "core/capture/c3d_reader.h"

#include <fstream>

#include <gtest/gtest.h>

#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

using testing::HasWarning;
using testing::RawC3d;
using testing::RawPoint;
using testing::UsualParameters;
using testing::Warnings;

constexpr double kFloatTol = 1e-6;  // m; float precision of mm coordinates around 2 m
constexpr double kMetresPerMm = 1e-3;

/// A two-point file: point 1 moves along x, point 2 is missing in odd frames.
RawC3d TwoPoints(C3dProcessor processor, C3dStorage storage, int frames, int analog = 0) {
  RawC3d c3d;
  c3d.processor = processor;
  c3d.storage = storage;
  c3d.num_points = 2;
  c3d.analog_per_frame = static_cast<std::uint16_t>(analog);
  c3d.last_frame = static_cast<std::uint16_t>(frames);
  c3d.scale = storage == C3dStorage::kFloat ? -0.1f : 0.1f;
  c3d.parameters = UsualParameters(processor, 2, frames, c3d.scale, 100.0f).Finish();
  for (int f = 0; f < frames; ++f) {
    c3d.AddFrame({{100.0 + f, -200.0, 1500.0, 0}, {5.0, 6.0, 7.0, f % 2 == 1 ? -1.0 : 0.0}}, analog);
  }
  return c3d;
}

MarkerTrial Read(const RawC3d& c3d) { return ReadC3dBuffer(c3d.Bytes(), "test.c3d"); }

/// The message of the CaptureFileError that reading `c3d` throws ("" if it does not throw).
std::string ErrorOf(const std::vector<std::uint8_t>& bytes) {
  try {
    ReadC3dBuffer(bytes, "test.c3d");
  } catch (const CaptureFileError& e) {
    return e.what();
  }
  return "";
}

TEST(C3dReader, AllProcessorsAndStoragesWithAnalogSamplesBetweenFrames) {
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (C3dStorage storage : {C3dStorage::kFloat, C3dStorage::kInt16}) {
      const MarkerTrial t = Read(TwoPoints(processor, storage, 6, /*analog=*/5));
      SCOPED_TRACE(ProcessorName(processor) + " " + StorageName(storage));
      EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
      EXPECT_EQ(t.processor, ProcessorName(processor));
      EXPECT_EQ(t.storage, StorageName(storage));
      EXPECT_EQ(t.analog_samples_per_frame, 5);
      EXPECT_EQ(t.labels, (std::vector<std::string>{"P1", "P2"}));
      EXPECT_EQ(t.rate_hz, 100.0);
      ASSERT_EQ(t.num_frames(), 6);
      for (int f = 0; f < 6; ++f) {
        EXPECT_NEAR(t.frames[f](0, 0), (100.0 + f) * kMetresPerMm, kFloatTol);
        EXPECT_NEAR(t.frames[f](1, 0), -0.2, kFloatTol);
        EXPECT_NEAR(t.frames[f](2, 0), 1.5, kFloatTol);
        EXPECT_EQ(t.visible(f, 1), f % 2 == 0);
        if (f % 2 == 1) {
          EXPECT_TRUE(t.frames[f].col(1).array().isNaN().all());
        }
      }
    }
  }
}

TEST(C3dReader, UnitsPaddedWithNulsOrBlanksMetresAndAbsent) {
  for (const std::string& units : {std::string("mm\0\0", 4), std::string("mm  "), std::string("m"),
                                   std::string("M \0", 3), std::string("cm")}) {
    RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
    C3dParameterWriter w(C3dProcessor::kIntel);
    w.AddGroup(1, "POINT");
    w.AddInt16(1, "USED", {2});
    w.AddString(1, "UNITS", units);
    w.AddStrings(1, "LABELS", {"A", "B"});
    c3d.parameters = w.Finish();
    const MarkerTrial t = Read(c3d);
    const double per_unit = units[0] == 'c' ? 0.01 : units[1] == 'm' ? 1e-3 : 1.0;
    EXPECT_NEAR(t.frames[0](2, 0), 1500.0 * per_unit, 1e-9) << units;
    EXPECT_EQ(t.units_in_file.size(), units[1] == 'm' ? 2u : 1u);
    EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  }
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddStrings(1, "LABELS", {"A", "B"});
  c3d.parameters = w.Finish();
  const MarkerTrial t = Read(c3d);
  EXPECT_TRUE(HasWarning(t, "POINT:UNITS is absent; assumed mm")) << Warnings(t);
  EXPECT_EQ(t.units_in_file, "");
  EXPECT_NEAR(t.frames[0](2, 0), 1.5, kFloatTol);

  C3dParameterWriter inches(C3dProcessor::kIntel);
  inches.AddGroup(1, "POINT");
  inches.AddString(1, "UNITS", "in");
  c3d.parameters = inches.Finish();
  const std::string error = ErrorOf(c3d.Bytes());
  EXPECT_NE(error.find("test.c3d: parameter section: POINT:UNITS is 'in'"), std::string::npos) << error;
}

TEST(C3dReader, ResidualWordsAndOtherMarksOfAMarkerNotSeen) {
  RawC3d c3d;
  c3d.num_points = 7;
  c3d.last_frame = 1;
  c3d.parameters = UsualParameters(C3dProcessor::kIntel, 7, 1, -0.1f, 100).Finish();
  c3d.AddFrame({{1, 2, 3, 65535.0},             // Vicon's float form of residual word -1
                {1, 2, 3, -1.0},                // negative
                {1, 2, 3, 0x7F00 + 12},         // camera mask 0x7F, residual 12: seen
                {1, 2, 3, 0.0},                 // residual 0 (processed): seen
                {0, 0, 0, 0.0},                 // exactly at the origin: a gap (Vicon Workstation)
                {-3.697314e28, 0, 0, 0.0},      // NDI's BAD_FLOAT
                {1, 2, 3, 40000.0}});           // bit 15 set: negative as a 16-bit word
  const MarkerTrial t = Read(c3d);
  EXPECT_EQ(std::vector<bool>({t.visible(0, 0), t.visible(0, 1), t.visible(0, 2), t.visible(0, 3),
                               t.visible(0, 4), t.visible(0, 5), t.visible(0, 6)}),
            std::vector<bool>({false, false, true, true, false, false, false}));
  EXPECT_TRUE(HasWarning(t, "1 point samples with a valid residual lay exactly at (0, 0, 0)"))
      << Warnings(t);
}

TEST(C3dReader, FramesPast65535FromTrialFieldsLongFramesOrFloatFrames) {
  constexpr int kFrames = 70000;
  for (const std::string variant : {"trial", "long_frames", "float_frames"}) {
    RawC3d c3d;
    c3d.storage = C3dStorage::kInt16;
    c3d.scale = 1.0f;
    c3d.num_points = 1;
    c3d.first_frame = 1;
    c3d.last_frame = 65535;  // saturated
    C3dParameterWriter w(C3dProcessor::kIntel);
    w.AddGroup(1, "POINT");
    w.AddGroup(2, "TRIAL");
    w.AddInt16(1, "USED", {1});
    w.AddStrings(1, "LABELS", {"A"});
    if (variant == "trial") {
      w.AddInt16(1, "FRAMES", {65535});
      w.AddInt16(2, "ACTUAL_START_FIELD", {1, 0}, {2});
      w.AddInt16(2, "ACTUAL_END_FIELD", {kFrames & 0xFFFF, kFrames >> 16}, {2});
    } else if (variant == "long_frames") {
      w.AddInt16(1, "FRAMES", {65535});
      w.AddFloat(1, "LONG_FRAMES", {static_cast<float>(kFrames)});
    } else {
      w.AddFloat(1, "FRAMES", {static_cast<float>(kFrames)});
    }
    c3d.parameters = w.Finish();
    for (int f = 0; f < kFrames + 3; ++f) c3d.AddFrame({{1.0 + f % 1000, 2, 3, 0}});  // + padding
    const MarkerTrial t = Read(c3d);
    EXPECT_EQ(t.num_frames(), kFrames) << variant << Warnings(t);
    EXPECT_EQ(t.first_frame, 1);
    EXPECT_NEAR(t.frames[kFrames - 1](0, 0), (1.0 + (kFrames - 1) % 1000) * kMetresPerMm, 1e-12);
  }
}

TEST(C3dReader, TheHeaderFrameRangeWinsWhenItIsNotSaturated) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 4);
  c3d.first_frame = 10;
  c3d.last_frame = 13;
  C3dParameterWriter w = UsualParameters(C3dProcessor::kIntel, 2, 3, -0.1f, 100);
  c3d.parameters = w.Finish();
  const MarkerTrial t = Read(c3d);
  EXPECT_EQ(t.first_frame, 10);
  EXPECT_EQ(t.num_frames(), 4);
  EXPECT_TRUE(HasWarning(t, "POINT:FRAMES is 3 but the header frame range 10..13 holds 4")) << Warnings(t);
}

TEST(C3dReader, ParameterSectionAnywhereTheHeaderSays) {
  // c3d.org sample08 TESTBPI: other blocks before the parameter section
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kInt16, 3);
  c3d.parameter_block = 11;
  const MarkerTrial t = Read(c3d);
  EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  EXPECT_EQ(t.num_frames(), 3);
  EXPECT_EQ(t.labels[1], "P2");
}

TEST(C3dReader, NoParameterSectionReadsFromTheHeaderWithGeneratedLabels) {
  // c3d.org sample20 (PhaseSpace): a parameter block with no records at all
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 3);
  c3d.parameters = C3dParameterWriter(C3dProcessor::kIntel).Finish();
  c3d.parameters[2] = 0;
  const MarkerTrial t = Read(c3d);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"Point1", "Point2"}));
  EXPECT_EQ(t.num_frames(), 3);
  EXPECT_EQ(t.rate_hz, 100.0);
  EXPECT_TRUE(HasWarning(t, "no parameters")) << Warnings(t);
  EXPECT_TRUE(HasWarning(t, "POINT:LABELS is absent")) << Warnings(t);
  EXPECT_TRUE(HasWarning(t, "POINT:UNITS is absent")) << Warnings(t);
}

TEST(C3dReader, MoreLabelsThanPointsAreCutAndBlankOnesNamed) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {2});
  w.AddString(1, "UNITS", "mm");
  w.AddStrings(1, "LABELS", {"  ", "B", "C"});
  w.AddStrings(1, "DESCRIPTIONS", {"first"});
  c3d.parameters = w.Finish();
  const MarkerTrial t = Read(c3d);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"Point1", "B"}));
  EXPECT_EQ(t.descriptions, (std::vector<std::string>{"first", ""}));
  EXPECT_TRUE(HasWarning(t, "1 blank labels")) << Warnings(t);
}

TEST(C3dReader, LabelsFromLabels2) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {2});
  w.AddString(1, "UNITS", "mm");
  w.AddStrings(1, "LABELS", {"A"});
  w.AddStrings(1, "LABELS2", {"B"});
  c3d.parameters = w.Finish();
  EXPECT_EQ(Read(c3d).labels, (std::vector<std::string>{"A", "B"}));
}

TEST(C3dReader, FewerLabelsThanPointsIsAnError) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
  C3dParameterWriter w(C3dProcessor::kIntel);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {2});
  w.AddStrings(1, "LABELS", {"A"});
  c3d.parameters = w.Finish();
  const std::string error = ErrorOf(c3d.Bytes());
  EXPECT_NE(error.find("test.c3d: parameter section: POINT:LABELS holds 1 labels but POINT:USED"),
            std::string::npos)
      << error;
}

TEST(C3dReader, UsedDisagreeingWithTheHeaderIsAnError) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
  c3d.num_points = 3;
  const std::string error = ErrorOf(c3d.Bytes());
  EXPECT_NE(error.find("POINT:USED is 2 but the header (word 2) says 3 points"), std::string::npos)
      << error;
}

TEST(C3dReader, AnInconsistentPointParameterIsAnErrorAnOtherOneAWarning) {
  for (const std::string group : {"POINT", "ANALOG"}) {
    RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 1);
    C3dParameterWriter w = UsualParameters(C3dProcessor::kIntel, 2, 1, -0.1f, 100);
    w.AddGroup(2, "ANALOG");
    w.AddInt16(group == "POINT" ? 1 : 2, "LABELS2", {0});
    w.AddInt16(1, "DATA_START", {0});
    std::vector<std::uint8_t> parameters = w.Finish();
    // make LABELS2 claim 200 values where its record holds 1
    for (std::size_t i = 4; i + 8 < parameters.size(); ++i) {
      if (parameters[i] == 7 && std::string(parameters.begin() + i + 2, parameters.begin() + i + 9) == "LABELS2") {
        parameters[i + 12] = 1;    // one dimension
        parameters[i + 13] = 200;  // of 200
      }
    }
    c3d.parameters = parameters;
    if (group == "POINT") {
      const std::string error = ErrorOf(c3d.Bytes());
      EXPECT_NE(error.find("POINT:LABELS2 has a size or type that does not fit its record"),
                std::string::npos)
          << error;
    } else {
      const MarkerTrial t = Read(c3d);
      EXPECT_TRUE(HasWarning(t, "ANALOG:LABELS2")) << Warnings(t);
      EXPECT_EQ(t.num_frames(), 1);
    }
  }
}

TEST(C3dReader, DataStartFromTheHeaderElsePointDataStart) {
  RawC3d c3d = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 2);
  C3dParameterWriter w = UsualParameters(C3dProcessor::kIntel, 2, 2, -0.1f, 100);
  w.AddInt16(1, "DATA_START", {3});
  c3d.parameters = w.Finish();
  {
    const MarkerTrial t = Read(c3d);
    EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  }
  c3d.data_start = 0;  // header word 9 unusable: POINT:DATA_START (3) is used
  {
    const MarkerTrial t = Read(c3d);
    EXPECT_EQ(t.num_frames(), 2);
    EXPECT_TRUE(HasWarning(t, "used POINT:DATA_START (3)")) << Warnings(t);
  }
  c3d.data_start = 9;  // past the end; POINT:DATA_START would be fine
  {
    const MarkerTrial t = Read(c3d);
    EXPECT_TRUE(HasWarning(t, "used POINT:DATA_START (3)")) << Warnings(t);
  }
  c3d.parameters = UsualParameters(C3dProcessor::kIntel, 2, 2, -0.1f, 100).Finish();
  const std::string error = ErrorOf(c3d.Bytes());
  EXPECT_NE(error.find("test.c3d: header: the data section pointer (header word 9) is block 9"),
            std::string::npos)
      << error;
}

TEST(C3dReader, ScaleFromTheHeaderWhenTheCopiesDisagree) {
  // c3d.org sample06 MACsample.c3d: POINT:SCALE 0.0215, header 0.0551 (the plausible one)
  RawC3d c3d = TwoPoints(C3dProcessor::kMips, C3dStorage::kInt16, 1);
  c3d.parameters = UsualParameters(C3dProcessor::kMips, 2, 1, 0.04f, 100).Finish();
  const MarkerTrial t = Read(c3d);
  EXPECT_NEAR(t.frames[0](2, 0), 1.5, 0.05 * kMetresPerMm);
  EXPECT_TRUE(HasWarning(t, "used the header's")) << Warnings(t);
}

TEST(C3dReader, ShortDataIsAWarningNoWholeFrameAnError) {
  // NDI's Optotrak.c3d: 1149 frames declared, 29 in the file
  const std::vector<std::uint8_t> full = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 10).Bytes();
  const std::size_t frame_bytes = 2 * 16;
  const std::size_t data_offset = full.size() - 10 * frame_bytes;
  const std::vector<std::uint8_t> cut(full.begin(), full.begin() + data_offset + 3 * frame_bytes + 7);
  const MarkerTrial t = ReadC3dBuffer(cut, "cut.c3d");
  EXPECT_EQ(t.num_frames(), 3);
  EXPECT_TRUE(HasWarning(t, "10 frames are declared but the file")) << Warnings(t);
  const std::vector<std::uint8_t> empty(full.begin(), full.begin() + data_offset + frame_bytes - 1);
  const std::string error = ErrorOf(empty);
  EXPECT_NE(error.find("test.c3d: data section: the file ends at byte"), std::string::npos) << error;
}

TEST(C3dReader, FilesThatAreNotC3dOrPointOutside) {
  const std::vector<std::uint8_t> good = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 2).Bytes();
  EXPECT_NE(ErrorOf(std::vector<std::uint8_t>(good.begin(), good.begin() + 100)).find("fewer than the 512-byte header"),
            std::string::npos);
  std::vector<std::uint8_t> bad = good;
  bad[1] = 0x51;
  EXPECT_NE(ErrorOf(bad).find("not a C3D file"), std::string::npos);
  bad = good;
  bad[0] = 1;
  EXPECT_NE(ErrorOf(bad).find("parameter section pointer (byte 1) is block 1"), std::string::npos);
  bad = good;
  bad[0] = 200;
  EXPECT_NE(ErrorOf(bad).find("past the end of the file"), std::string::npos);
  bad = good;
  bad[kC3dBlockBytes + 3] = 90;
  EXPECT_NE(ErrorOf(bad).find("processor type byte is 90"), std::string::npos);
  RawC3d no_scale = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 2);
  no_scale.scale = 0.0f;
  no_scale.parameters = UsualParameters(C3dProcessor::kIntel, 2, 2, 0.0f, 100).Finish();
  EXPECT_NE(ErrorOf(no_scale.Bytes()).find("scale factor"), std::string::npos);
  RawC3d no_rate = TwoPoints(C3dProcessor::kIntel, C3dStorage::kFloat, 2);
  no_rate.rate = 0.0f;
  no_rate.parameters = UsualParameters(C3dProcessor::kIntel, 2, 2, -0.1f, -5.0f).Finish();
  EXPECT_NE(ErrorOf(no_rate.Bytes()).find("no usable frame rate"), std::string::npos);
}

TEST(C3dReader, ReadC3dNamesTheFile) {
  const std::string path = testing::TempPath("reader_missing.c3d");
  std::filesystem::remove(path);
  try {
    ReadC3d(path);
    FAIL() << "no error";
  } catch (const CaptureFileError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot open"), std::string::npos) << e.what();
  }
  const std::vector<std::uint8_t> bytes = TwoPoints(C3dProcessor::kDec, C3dStorage::kInt16, 4).Bytes();
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
  const MarkerTrial t = ReadC3d(path);
  EXPECT_EQ(t.source, path);
  EXPECT_EQ(t.num_frames(), 4);
}

}  // namespace
}  // namespace mimic
