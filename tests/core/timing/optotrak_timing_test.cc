#include "core/timing/optotrak_timing.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kRateTol = 1e-9;    // Hz
constexpr double kTimeTol = 1e-15;   // s

std::uint32_t Bits(float f) {
  std::uint32_t b = 0;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

std::string ErrorOf(OptotrakSystem system, int n, double frame_rate, double marker_frequency) {
  try {
    OptotrakTiming::Make(system, n, frame_rate, marker_frequency);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(OptotrakTiming, FrameRateFollowsTheNPlusTwoRule) {
  // Certus, 4600 Hz
  EXPECT_NEAR(MaxFrameRate(4600.0, 32), 135.29411764705883, kRateTol);  // DESIGN: "32 markers: 135 Hz"
  EXPECT_NEAR(MaxFrameRate(4600.0, 1), 4600.0 / 3.0, kRateTol);
  EXPECT_NEAR(MaxFrameRate(4600.0, 8), 460.0, kRateTol);
  EXPECT_NEAR(MaxFrameRate(4600.0, 46), 4600.0 / 48.0, kRateTol);  // the synthetic set: 95.83 Hz
  EXPECT_NEAR(MaxFrameRate(4600.0, 512), 4600.0 / 514.0, kRateTol);
  // OPTOTRAK 3020, 3500 Hz
  EXPECT_NEAR(MaxFrameRate(3500.0, 32), 3500.0 / 34.0, kRateTol);  // 102.94 Hz
  EXPECT_NEAR(MaxFrameRate(3500.0, 5), 500.0, kRateTol);
  EXPECT_NEAR(MaxFrameRate(3500.0, 256), 3500.0 / 258.0, kRateTol);
  // nonsense in, zero out
  EXPECT_EQ(MaxFrameRate(4600.0, 0), 0.0);
  EXPECT_EQ(MaxFrameRate(0.0, 10), 0.0);
}

TEST(OptotrakTiming, MakeTakesTheSystemMaximaByDefault) {
  const OptotrakTiming certus = OptotrakTiming::Make(OptotrakSystem::kCertus, 32);
  EXPECT_EQ(certus.marker_frequency, 4600.0);
  EXPECT_NEAR(certus.frame_rate, 135.29411764705883, kRateTol);
  EXPECT_EQ(certus.num_markers, 32);
  const OptotrakTiming o3020 = OptotrakTiming::Make(OptotrakSystem::k3020, 32);
  EXPECT_EQ(o3020.marker_frequency, 3500.0);
  EXPECT_NEAR(o3020.frame_rate, 3500.0 / 34.0, kRateTol);
  // a lower marker frequency lowers the ceiling; a lower frame rate is kept
  const OptotrakTiming slow = OptotrakTiming::Make(OptotrakSystem::kCertus, 18, 0.0, 2000.0);
  EXPECT_NEAR(slow.frame_rate, 100.0, kRateTol);
  const OptotrakTiming low = OptotrakTiming::Make(OptotrakSystem::kCertus, 32, 100.0);
  EXPECT_EQ(low.frame_rate, 100.0);
  EXPECT_NEAR(low.frame_period(), 0.01, kTimeTol);
  // the maximum itself, computed by the caller, is accepted
  EXPECT_NO_THROW(OptotrakTiming::Make(OptotrakSystem::kCertus, 32, 4600.0 / 34.0));
}

TEST(OptotrakTiming, MakeRefusesWhatTheHardwareCannotDo) {
  const std::string fast = ErrorOf(OptotrakSystem::kCertus, 32, 136.0, 0.0);
  EXPECT_NE(fast.find("frame_rate must be in (0, 135.2941176] Hz"), std::string::npos) << fast;
  const std::string strobe = ErrorOf(OptotrakSystem::k3020, 10, 0.0, 4000.0);
  EXPECT_NE(strobe.find("OPTOTRAK 3020: marker_frequency must be in (0, 3500] Hz"),
            std::string::npos)
      << strobe;
  EXPECT_NE(ErrorOf(OptotrakSystem::k3020, 257, 0.0, 0.0).find("num_markers must be 1..256"),
            std::string::npos);
  EXPECT_NE(ErrorOf(OptotrakSystem::kCertus, 513, 0.0, 0.0).find("num_markers must be 1..512"),
            std::string::npos);
  EXPECT_NE(ErrorOf(OptotrakSystem::kCertus, 0, 0.0, 0.0).find("num_markers"), std::string::npos);
  EXPECT_NE(ErrorOf(OptotrakSystem::kCertus, 4, -1.0, 0.0).find("frame_rate"), std::string::npos);
  EXPECT_NE(ErrorOf(OptotrakSystem::kCertus, 4, std::nan(""), 0.0).find("frame_rate"),
            std::string::npos);
  EXPECT_NE(ErrorOf(OptotrakSystem::kCertus, 4, 0.0, -5.0).find("marker_frequency"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(OptotrakSystem::k3020, 256, 0.0, 0.0), "");
}

TEST(OptotrakTiming, StrobeOffsetsAreOneMarkerPeriodApart) {
  const OptotrakTiming t = OptotrakTiming::Make(OptotrakSystem::kCertus, 32);
  EXPECT_EQ(t.StrobeOffset(0), 0.0);
  EXPECT_NEAR(t.StrobeOffset(1), 1.0 / 4600.0, kTimeTol);
  EXPECT_NEAR(t.StrobeOffset(31), 31.0 / 4600.0, kTimeTol);  // 6.74 ms after the frame start
  for (int i = 1; i < t.num_markers; ++i) {
    EXPECT_NEAR(t.StrobeOffset(i) - t.StrobeOffset(i - 1), 1.0 / t.marker_frequency, kTimeTol);
  }
  // the whole strobe cycle fits in a frame, with two marker periods to spare at the full rate
  EXPECT_NEAR(t.frame_period() - t.StrobeOffset(t.num_markers - 1), 3.0 / 4600.0, kTimeTol);
  // marker i of frame k: t_k + i / f_marker
  EXPECT_NEAR(t.SampleTime(10, 5), 10.0 * 34.0 / 4600.0 + 5.0 / 4600.0, 1e-14);
  EXPECT_NEAR(t.FrameTime(135), 135.0 / t.frame_rate, 1e-14);
  const OptotrakTiming o3020 = OptotrakTiming::Make(OptotrakSystem::k3020, 8, 200.0);
  EXPECT_NEAR(o3020.StrobeOffset(7), 7.0 / 3500.0, kTimeTol);
  EXPECT_NEAR(o3020.SampleTime(3, 7), 3.0 / 200.0 + 7.0 / 3500.0, kTimeTol);
}

TEST(OptotrakTiming, SystemNamesRoundTrip) {
  for (OptotrakSystem s : {OptotrakSystem::kCertus, OptotrakSystem::k3020}) {
    EXPECT_EQ(OptotrakSystemFromName(OptotrakSystemName(s)), s);
  }
  EXPECT_EQ(OptotrakSystemName(OptotrakSystem::k3020), "3020");
  EXPECT_FALSE(OptotrakSystemFromName("vicon").has_value());
  EXPECT_EQ(MaxMarkerFrequency(OptotrakSystem::kCertus), 4600.0);
  EXPECT_EQ(MaxMarkerFrequency(OptotrakSystem::k3020), 3500.0);
}

TEST(NdiBadFloat, HasTheBitPatternAndValueOfNdi) {
  EXPECT_EQ(Bits(kNdiBadFloat), 0xEEEEEEEEu);
  EXPECT_NEAR(kNdiBadFloat / -3.697314e28, 1.0, 1e-6);
  EXPECT_TRUE(IsNdiMissing(kNdiBadFloat));
}

TEST(NdiBadFloat, EncodeDecodeRoundTrip) {
  // missing -> BAD_FLOAT -> missing
  EXPECT_EQ(Bits(EncodeNdiValue(std::nan(""))), 0xEEEEEEEEu);
  EXPECT_EQ(Bits(EncodeNdiValue(std::numeric_limits<double>::infinity())), 0xEEEEEEEEu);
  EXPECT_EQ(Bits(EncodeNdiValue(1e300)), 0xEEEEEEEEu);  // does not fit a float
  EXPECT_TRUE(std::isnan(DecodeNdiValue(kNdiBadFloat)));
  EXPECT_TRUE(std::isnan(DecodeNdiValue(EncodeNdiValue(std::nan("")))));
  // anything below -3.0e28 is missing, even if not exactly BAD_FLOAT
  EXPECT_TRUE(std::isnan(DecodeNdiValue(-3.1e28f)));
  EXPECT_TRUE(std::isnan(DecodeNdiValue(-1e30f)));
  EXPECT_TRUE(std::isnan(DecodeNdiValue(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_FALSE(std::isnan(DecodeNdiValue(-2.9e28f)));
  // ordinary coordinates (mm) survive as floats
  for (float v : {0.0f, -1234.5f, 987.25f, 1e-3f, -2999.999f}) {
    EXPECT_EQ(DecodeNdiValue(EncodeNdiValue(v)), static_cast<double>(v));
  }
  const double mm = 1523.123456789;
  EXPECT_EQ(DecodeNdiValue(EncodeNdiValue(mm)), static_cast<double>(static_cast<float>(mm)));
}

}  // namespace
}  // namespace mimic
