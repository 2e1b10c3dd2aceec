#include "core/capture/c3d_writer.h"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/capture/c3d_reader.h"
#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

using testing::MakeTrial;
using testing::Warnings;

constexpr double kFloatTol = 1e-6;  // m: float precision of mm coordinates within +-2 m

/// Half a step of the automatic int16 scale (the largest coordinate / 32000), metres.
double HalfStep(const MarkerTrial& trial) {
  double max_abs = 0;
  for (const auto& f : trial.frames) {
    for (int m = 0; m < f.cols(); ++m) {
      if (f.col(m).allFinite()) max_abs = std::max(max_abs, f.col(m).cwiseAbs().maxCoeff());
    }
  }
  return 0.5 * max_abs / 32000 + 1e-12;
}

/// Reading back must give the same trial: labels, rate, first frame, the same markers missing,
/// coordinates within `tol`.
void ExpectSameTrial(const MarkerTrial& expected, const MarkerTrial& actual, double tol) {
  EXPECT_EQ(actual.labels, expected.labels);
  EXPECT_FLOAT_EQ(actual.rate_hz, expected.rate_hz);
  EXPECT_EQ(actual.first_frame, expected.first_frame);
  EXPECT_EQ(actual.units_in_file, "mm");
  ASSERT_EQ(actual.num_frames(), expected.num_frames());
  int missing = 0;
  for (int f = 0; f < expected.num_frames(); ++f) {
    for (int m = 0; m < expected.num_markers(); ++m) {
      ASSERT_EQ(actual.visible(f, m), expected.visible(f, m)) << "frame " << f << " marker " << m;
      if (!expected.visible(f, m)) {
        ++missing;
        EXPECT_TRUE(actual.frames[f].col(m).array().isNaN().all());
        continue;
      }
      ASSERT_LE((actual.frames[f].col(m) - expected.frames[f].col(m)).cwiseAbs().maxCoeff(), tol)
          << "frame " << f << " marker " << m;
    }
  }
  EXPECT_GT(missing, 0) << "the test trial should have gaps";
}

TEST(C3dWriter, RoundTripInEveryProcessorTypeAndStorage) {
  const MarkerTrial trial = MakeTrial(12, 150, /*first_frame=*/17, /*rate_hz=*/240.0);
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (C3dStorage storage : {C3dStorage::kFloat, C3dStorage::kInt16}) {
      SCOPED_TRACE(ProcessorName(processor) + " " + StorageName(storage));
      const C3dWriteOptions options{.processor = processor, .storage = storage};
      const std::string path = testing::TempPath("roundtrip_" + ProcessorName(processor) + "_" +
                                                 StorageName(storage) + ".c3d");
      WriteC3d(trial, path, options);
      const MarkerTrial back = ReadC3d(path);
      EXPECT_TRUE(back.warnings.empty()) << Warnings(back);
      EXPECT_EQ(back.processor, ProcessorName(processor));
      EXPECT_EQ(back.storage, StorageName(storage));
      EXPECT_EQ(back.manufacturer, "mimic / mimic WriteC3d");
      ExpectSameTrial(trial, back, storage == C3dStorage::kFloat ? kFloatTol : HalfStep(trial));
      EXPECT_EQ(std::filesystem::file_size(path) % kC3dBlockBytes, 0u);
    }
  }
}

TEST(C3dWriter, Int16AtAGivenScaleAndOutOfRange) {
  MarkerTrial trial = MakeTrial(3, 20);
  const std::vector<std::uint8_t> bytes =
      EncodeC3d(trial, {.storage = C3dStorage::kInt16, .scale_mm = 0.25});
  const MarkerTrial back = ReadC3dBuffer(bytes, "mem");
  ExpectSameTrial(trial, back, 0.5 * 0.25e-3 + 1e-12);
  trial.frames[5](0, 1) = 9.0;  // 9 m = 36000 steps of 0.25 mm
  try {
    EncodeC3d(trial, {.storage = C3dStorage::kInt16, .scale_mm = 0.25});
    FAIL() << "no error";
  } catch (const CaptureFileError& e) {
    EXPECT_NE(std::string(e.what()).find("marker M2 in frame 5 (9000.000000 mm) does not fit in 16 bits"),
              std::string::npos)
        << e.what();
  }
}

TEST(C3dWriter, ManyLabelsDescriptionsAndFirstFrameZero) {
  MarkerTrial trial = MakeTrial(300, 4, /*first_frame=*/0);
  for (int m = 0; m < 300; ++m) {
    trial.labels[m] = "subject:marker_with_a_long_name_" + std::to_string(m);
    trial.descriptions.push_back(m % 7 == 0 ? "" : "description " + std::to_string(m));
  }
  trial.frames[0].col(0).setConstant(kMissing);
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kMips}) {
    const MarkerTrial back = ReadC3dBuffer(EncodeC3d(trial, {.processor = processor}), "mem");
    EXPECT_TRUE(back.warnings.empty()) << Warnings(back);
    ExpectSameTrial(trial, back, kFloatTol);
    EXPECT_EQ(back.descriptions, trial.descriptions);
  }
}

TEST(C3dWriter, MoreThan65535Frames) {
  constexpr int kFrames = 70001;
  MarkerTrial trial = MakeTrial(1, kFrames, /*first_frame=*/65000, /*rate_hz=*/1000.0);
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec}) {
    const MarkerTrial back =
        ReadC3dBuffer(EncodeC3d(trial, {.processor = processor, .storage = C3dStorage::kInt16}), "mem");
    EXPECT_TRUE(back.warnings.empty()) << Warnings(back);
    EXPECT_EQ(back.num_frames(), kFrames);
    EXPECT_EQ(back.first_frame, 65000);
    ExpectSameTrial(trial, back, HalfStep(trial));
  }
}

TEST(C3dWriter, EmptyTrial) {
  MarkerTrial trial;
  trial.rate_hz = 50;
  const MarkerTrial back = ReadC3dBuffer(EncodeC3d(trial), "mem");
  EXPECT_EQ(back.num_frames(), 0);
  EXPECT_EQ(back.num_markers(), 0);
}

TEST(C3dWriter, RejectsTrialsTheFormatCannotHold) {
  const auto message = [](const MarkerTrial& t, const C3dWriteOptions& o = {}) -> std::string {
    try {
      EncodeC3d(t, o);
    } catch (const CaptureFileError& e) {
      return e.what();
    }
    return "";
  };
  MarkerTrial trial = MakeTrial(2, 3);
  trial.source = "dance.c3d";
  MarkerTrial bad = trial;
  bad.frames[1].resize(3, 1);
  EXPECT_NE(message(bad).find("dance.c3d: cannot write as C3D: frame 1 has 1 columns for 2 labels"),
            std::string::npos);
  bad = trial;
  bad.rate_hz = 0;
  EXPECT_NE(message(bad).find("rate_hz"), std::string::npos);
  bad = trial;
  bad.first_frame = -1;
  EXPECT_NE(message(bad).find("first_frame"), std::string::npos);
  bad = trial;
  bad.labels[0] = std::string(256, 'x');
  EXPECT_NE(message(bad).find("longer than 255"), std::string::npos);
  EXPECT_NE(message(trial, {.scale_mm = -1}).find("scale_mm"), std::string::npos);
  bad = trial;
  bad.frames[0](0, 0) = 1e300;
  EXPECT_NE(message(bad).find("float range"), std::string::npos);
}

TEST(C3dWriter, WritesAtomically) {
  const MarkerTrial trial = MakeTrial(4, 10);
  const std::string path = testing::TempPath("atomic.c3d");
  std::filesystem::remove(path);
  WriteC3d(trial, path);
  const auto first_size = std::filesystem::file_size(path);
  // overwrite with a longer trial: the old file is replaced whole
  WriteC3d(MakeTrial(4, 500), path);
  EXPECT_GT(std::filesystem::file_size(path), first_size);
  EXPECT_EQ(ReadC3d(path).num_frames(), 500);
  // no temporary file is left beside it
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find("atomic.c3d.tmp"), std::string::npos)
        << entry.path();
  }
  // a target that cannot be replaced (a folder): a clear error, and no temporary file left
  const std::string folder = testing::TempPath("a_folder.c3d");
  std::filesystem::create_directories(folder);
  try {
    WriteC3d(trial, folder);
    ADD_FAILURE() << "no error";
  } catch (const CaptureFileError& e) {
    EXPECT_NE(std::string(e.what()).find(folder + ": cannot write: rename"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_directory(folder));
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  }
  // a target whose folder does not exist
  EXPECT_THROW(WriteC3d(trial, folder + "/no/such/folder/x.c3d"), CaptureFileError);
}

TEST(C3dWriter, AReadOnlyFolderLeavesTheOldFileUntouched) {
  const MarkerTrial trial = MakeTrial(4, 10);
  const std::string dir = testing::TempPath("readonly_dir");
  std::filesystem::create_directories(dir);
  const std::string target = dir + "/trial.c3d";
  WriteC3d(trial, target);
  ::chmod(dir.c_str(), 0500);
  if (::access(dir.c_str(), W_OK) == 0) {
    ::chmod(dir.c_str(), 0700);
    GTEST_SKIP() << "running with permission to write anywhere (root): cannot test a read-only folder";
  }
  try {
    WriteC3d(MakeTrial(4, 99), target);
    ADD_FAILURE() << "no error";
  } catch (const CaptureFileError& e) {
    EXPECT_NE(std::string(e.what()).find(target + ": cannot write"), std::string::npos) << e.what();
  }
  ::chmod(dir.c_str(), 0700);
  EXPECT_EQ(ReadC3d(target).num_frames(), 10);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
}

}  // namespace
}  // namespace mimic
