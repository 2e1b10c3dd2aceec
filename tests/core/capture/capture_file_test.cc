#include "core/capture/capture_file.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/capture/c3d_writer.h"
#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

const char* const kTrc =
    "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
    "100\t100\t1\t1\tmm\n"
    "Frame#\tTime\tA\t\t\t\n"
    "\t\tX1\tY1\tZ1\t\n"
    "\n"
    "1\t0.0\t10\t20\t30\t\n";

TEST(CaptureFile, DispatchesOnTheExtensionIgnoringCase) {
  const MarkerTrial trial = testing::MakeTrial(3, 5);
  for (const char* name : {"a.c3d", "b.C3D"}) {
    const std::string path = testing::TempPath(name);
    WriteC3d(trial, path);
    const MarkerTrial t = ReadCaptureFile(path);
    EXPECT_EQ(t.processor, "intel") << name;
    EXPECT_EQ(t.num_frames(), 5) << name;
  }
  for (const char* name : {"c.trc", "d.Trc"}) {
    const std::string path = testing::TempPath(name);
    std::ofstream(path) << kTrc;
    const MarkerTrial t = ReadCaptureFile(path, {.y_up_to_z_up = true});
    EXPECT_EQ(t.processor, "text") << name;
    EXPECT_NEAR(t.frames[0](2, 0), 0.020, 1e-12) << name;  // file y (20 mm) is up
  }
}

TEST(CaptureFile, UnknownExtensionsAreAClearError) {
  for (const std::string name : {"trial.csv", "trial", "trial.c3d.bak"}) {
    const std::string path = testing::TempPath(name);
    std::ofstream(path) << kTrc;
    try {
      ReadCaptureFile(path);
      ADD_FAILURE() << name;
    } catch (const CaptureFileError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
      EXPECT_NE(message.find("mimic reads .c3d and .trc files"), std::string::npos) << message;
    }
  }
}

}  // namespace
}  // namespace mimic
