#include "core/capture/trc_reader.h"

#include <fstream>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

using testing::HasWarning;
using testing::Warnings;

constexpr double kTol = 1e-12;

// Two markers, three frames, OpenSim layout: tabs, blank cells between labels, a blank line after
// the column names, trailing tabs on data rows, a gap (blank cells) for marker B in frame 2.
const char* const kTrc =
    "PathFileType\t4\t(X/Y/Z)\twalk.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    "60.00\t60.00\t3\t2\tmm\t60.00\t1\t3\n"
    "Frame#\tTime\tA\t\t\tB\t\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n"
    "\n"
    "1\t0.000000\t100.0\t1000.0\t-50.0\t1.5\t2.5\t3.5\t\n"
    "2\t0.016667\t101.0\t1001.0\t-51.0\t\t\t\t\n"
    "3\t0.033333\t102.0\t1002.0\t-52.0\t1.5\t2.5\t3.5\t\n";

MarkerTrial Read(const std::string& text, const TrcOptions& options = {}) {
  return ReadTrcText(text, "test.trc", options);
}

std::string ErrorOf(const std::string& text) {
  try {
    Read(text);
  } catch (const CaptureFileError& e) {
    return e.what();
  }
  return "";
}

/// kTrc with `from` replaced by `to` (once).
std::string With(const std::string& from, const std::string& to) {
  std::string text = kTrc;
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(TrcReader, OpenSimLayoutWithBlankCellsAndTrailingTabs) {
  const MarkerTrial t = Read(kTrc);
  EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  EXPECT_EQ(t.source, "test.trc");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(t.rate_hz, 60.0);
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_EQ(t.units_in_file, "mm");
  EXPECT_EQ(t.processor, "text");
  EXPECT_EQ(t.storage, "text");
  ASSERT_EQ(t.num_frames(), 3);
  EXPECT_NEAR(t.frames[2](0, 0), 0.102, kTol);
  EXPECT_NEAR(t.frames[2](1, 0), 1.002, kTol);
  EXPECT_NEAR(t.frames[2](2, 0), -0.052, kTol);
  EXPECT_TRUE(t.visible(0, 1));
  EXPECT_FALSE(t.visible(1, 1));
  EXPECT_TRUE(t.frames[1].col(1).array().isNaN().all());
}

TEST(TrcReader, YUpRotatesIntoZUpAsAProperRotation) {
  const Eigen::Matrix3d R = YUpToZUpRotation();
  EXPECT_NEAR(R.determinant(), 1.0, kTol);
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), kTol);
  EXPECT_LT((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), kTol);  // forward stays
  EXPECT_LT((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), kTol);  // up is z
  EXPECT_LT((R * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm(), kTol);  // right is -y

  const MarkerTrial t = Read(kTrc, {.y_up_to_z_up = true});
  // file (x, y, z) = (100, 1000, -50) mm -> world (x, -z, y)
  EXPECT_NEAR(t.frames[0](0, 0), 0.100, kTol);
  EXPECT_NEAR(t.frames[0](1, 0), 0.050, kTol);
  EXPECT_NEAR(t.frames[0](2, 0), 1.000, kTol);
  EXPECT_FALSE(t.visible(1, 1));
}

TEST(TrcReader, UnitsMetresCentimetresAbsentAndUnknown) {
  EXPECT_NEAR(Read(With("\tmm\t", "\tm\t")).frames[0](1, 0), 1000.0, kTol);
  EXPECT_NEAR(Read(With("\tmm\t", "\tcm\t")).frames[0](1, 0), 10.0, kTol);
  const MarkerTrial absent = Read(With("\tUnits\tOrigDataRate", "\tOrigDataRate"));
  EXPECT_TRUE(HasWarning(absent, "Units is absent; assumed mm")) << Warnings(absent);
  EXPECT_TRUE(HasWarning(absent, "header values for")) << Warnings(absent);
  const std::string error = ErrorOf(With("\tmm\t", "\tinch\t"));
  EXPECT_NE(error.find("test.trc: header: Units is 'inch'"), std::string::npos) << error;
}

TEST(TrcReader, HeaderValuesSeparatedByRunsOfTabsAndBlanks) {
  // Rajagopal's motion_capture_walk.trc: "  100.0\t\t  100.0\t\t    238\t\t ..."
  const MarkerTrial t = Read(With("60.00\t60.00\t3\t2\tmm\t60.00\t1\t3",
                                  "  60.0\t\t  60.0\t\t    3\t\t     2\t\t mm\t  60.0\t      1\t    3"));
  EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  EXPECT_EQ(t.rate_hz, 60.0);
  EXPECT_EQ(t.units_in_file, "mm");
}

TEST(TrcReader, FrameNumbersThatDisagreeWithTheHeader) {
  // Rajagopal's motion_capture_run.trc: Frame# 23.., NumFrames right, OrigNumFrames too small
  std::string text = With("60.00\t60.00\t3\t2\tmm\t60.00\t1\t3", "60\t60\t3\t2\tmm\t60\t23\t2");
  for (const char* row : {"1\t0.0", "2\t0.0", "3\t0.0"}) {
    const std::string to = std::to_string(22 + (row[0] - '0')) + "\t0.0";
    text.replace(text.find(std::string("\n") + row) + 1, std::string(row).size(), to);
  }
  const MarkerTrial t = Read(text);
  EXPECT_EQ(t.first_frame, 23);
  EXPECT_TRUE(HasWarning(t, "OrigNumFrames is 2")) << Warnings(t);

  const MarkerTrial more = Read(With("60.00\t60.00\t3\t2", "60.00\t60.00\t5\t2"));
  EXPECT_EQ(more.num_frames(), 3);
  EXPECT_TRUE(HasWarning(more, "NumFrames is 5 but the file has 3 data rows")) << Warnings(more);

  const MarkerTrial jump = Read(With("\n3\t0.033333", "\n7\t0.033333"));
  EXPECT_TRUE(HasWarning(jump, "Frame# is not consecutive in 1 places")) << Warnings(jump);
}

TEST(TrcReader, ShortRowsLongRowsAndBadCells) {
  const MarkerTrial short_row = Read(With("-50.0\t1.5\t2.5\t3.5\t\n2", "-50.0\n2"));
  EXPECT_FALSE(short_row.visible(0, 1));
  EXPECT_TRUE(short_row.visible(0, 0));
  EXPECT_TRUE(HasWarning(short_row, "1 data rows end before their last marker")) << Warnings(short_row);

  const MarkerTrial long_row = Read(With("-52.0\t1.5\t2.5\t3.5\t\n", "-52.0\t1.5\t2.5\t3.5\t9\t9\n"));
  EXPECT_TRUE(HasWarning(long_row, "1 data rows have more cells")) << Warnings(long_row);

  const MarkerTrial bad = Read(With("101.0\t1001.0", "1o1.0\t1001.0"));
  EXPECT_FALSE(bad.visible(1, 0));
  EXPECT_TRUE(HasWarning(bad, "1 cells are not numbers")) << Warnings(bad);

  const MarkerTrial nan = Read(With("101.0\t1001.0", "NaN\t1001.0"));
  EXPECT_FALSE(nan.visible(1, 0));
  EXPECT_TRUE(nan.warnings.empty()) << Warnings(nan);
}

TEST(TrcReader, LabelCountAndRateProblems) {
  const MarkerTrial labels = Read(With("\t3\t2\tmm", "\t3\t4\tmm"));
  EXPECT_EQ(labels.num_markers(), 2);
  EXPECT_TRUE(HasWarning(labels, "NumMarkers is 4 but line 4 has 2 labels")) << Warnings(labels);
  const MarkerTrial camera = Read(With("60.00\t60.00\t3", "0\t50\t3"));
  EXPECT_EQ(camera.rate_hz, 50.0);
  EXPECT_TRUE(HasWarning(camera, "used CameraRate")) << Warnings(camera);
  EXPECT_NE(ErrorOf(With("60.00\t60.00\t3", "x\t-1\t3")).find("no usable DataRate or CameraRate"),
            std::string::npos);
}

TEST(TrcReader, WindowsLineEndsAndAByteOrderMark) {
  std::string text = "\xEF\xBB\xBF";
  for (char c : std::string(kTrc)) {
    if (c == '\n') text += '\r';
    text += c;
  }
  const MarkerTrial t = Read(text);
  EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  EXPECT_EQ(t.num_frames(), 3);
  EXPECT_FALSE(t.visible(1, 1));
}

// Seen in review and shown with the TRC fuzz target under UBSan (tests/fuzz/run_fuzzer.sh trc): a
// line of white space other than blanks, tabs and line ends (a vertical tab, a form feed) split into
// no cells, and its first cell was read past the end.
TEST(TrcReader, LinesOfOtherWhiteSpaceAreBlank) {
  const MarkerTrial t = Read(With("\n1\t", "\v\n\f \v\n1\t"));
  EXPECT_TRUE(t.warnings.empty()) << Warnings(t);
  ASSERT_EQ(t.num_frames(), 3);
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_NEAR(t.frames[0](0, 0), 0.1, kTol);
}

TEST(TrcReader, NotATrcFile) {
  EXPECT_NE(ErrorOf("").find("test.trc: line 1: does not start with PathFileType"), std::string::npos);
  EXPECT_NE(ErrorOf("hello\n").find("not a TRC file"), std::string::npos);
  EXPECT_NE(ErrorOf("PathFileType\t4\nDataRate\n60\n").find("at least 4"), std::string::npos);
  EXPECT_NE(ErrorOf(With("Frame#\tTime", "Time\tFrame#")).find("line 4"), std::string::npos);
}

TEST(TrcReader, ManyLabelsOverShortRowsAreRefusedNotDecodedIntoGigabytes) {
  // 20,000 labels and 200,000 rows of one cell: 0.6 MB of text that would decode to 96 GB
  std::string text = "PathFileType\t4\t(X/Y/Z)\tbig.trc\nDataRate\tUnits\n60\tmm\nFrame#\tTime";
  for (int m = 0; m < 20000; ++m) text += "\tM" + std::to_string(m) + "\t\t";
  text += "\n";
  for (int r = 1; r <= 200'000; ++r) text += "7\n";
  const std::string error = ErrorOf(text);
  EXPECT_NE(error.find("test.trc: line "), std::string::npos) << error;
  EXPECT_NE(error.find("20000 markers but the rows hold far fewer"), std::string::npos) << error;
  // the same labels over a few rows are read (the missing markers as missing)
  std::string few = text.substr(0, text.find("7\n"));
  for (int r = 1; r <= 3; ++r) few += std::to_string(r) + "\t0.0\t1\t2\t3\n";
  const MarkerTrial t = Read(few);
  EXPECT_EQ(t.num_frames(), 3);
  EXPECT_EQ(t.num_markers(), 20000);
}

TEST(TrcReader, ReadTrcFromAFile) {
  const std::string path = testing::TempPath("walk.trc");
  std::ofstream(path) << kTrc;
  const MarkerTrial t = ReadTrc(path);
  EXPECT_EQ(t.source, path);
  EXPECT_EQ(t.num_frames(), 3);
  std::filesystem::remove(path);
  EXPECT_THROW(ReadTrc(path), CaptureFileError);
}

}  // namespace
}  // namespace mimic
