#include "core/capture/c3d_format.h"

#include <bit>
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace mimic {
namespace {

// VAX F-float bit patterns (sign, 8-bit exponent biased by 128, 23 fraction bits after 0.1b).
constexpr std::uint32_t kVaxOne = 0x40800000u;       // 0.1b * 2^1
constexpr std::uint32_t kVaxMinusTwoAndAHalf = 0xC1200000u;  // -(0.101b * 2^2)
constexpr std::uint32_t kVaxSmallest = 0x00800000u;  // 0.1b * 2^-127 = 2^-128
constexpr std::uint32_t kVaxLargest = 0x7FFFFFFFu;   // (1 - 2^-24) * 2^127

TEST(C3dFormat, VaxKnownValues) {
  EXPECT_EQ(VaxBitsToFloat(kVaxOne), 1.0f);
  EXPECT_EQ(VaxBitsToFloat(kVaxMinusTwoAndAHalf), -2.5f);
  EXPECT_EQ(VaxBitsToFloat(0), 0.0f);
  EXPECT_EQ(VaxBitsToFloat(kVaxSmallest), std::ldexp(1.0f, -128));
  EXPECT_FLOAT_EQ(VaxBitsToFloat(kVaxLargest), std::ldexp(1.0f - std::ldexp(1.0f, -24), 127));
  EXPECT_TRUE(std::isnan(VaxBitsToFloat(0x80000000u)));  // the reserved operand
  EXPECT_EQ(FloatToVaxBits(1.0f), kVaxOne);
  EXPECT_EQ(FloatToVaxBits(-2.5f), kVaxMinusTwoAndAHalf);
  EXPECT_EQ(FloatToVaxBits(0.0f), 0u);
}

TEST(C3dFormat, VaxRoundTripIsExactInVaxRange) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> bits;
  int tested = 0;
  for (int i = 0; i < 200000; ++i) {
    const float x = std::bit_cast<float>(bits(rng));
    // VAX holds magnitudes in [2^-128, 2^127): every such float round-trips exactly
    if (!std::isfinite(x) || std::fabs(x) < std::ldexp(1.0f, -128) || std::fabs(x) >= std::ldexp(1.0f, 127)) {
      continue;
    }
    ASSERT_EQ(VaxBitsToFloat(FloatToVaxBits(x)), x) << x;
    ++tested;
  }
  EXPECT_GT(tested, 100000);
}

TEST(C3dFormat, VaxSaturatesOutsideItsRange) {
  EXPECT_EQ(FloatToVaxBits(std::numeric_limits<float>::max()), kVaxLargest);
  EXPECT_EQ(FloatToVaxBits(-std::numeric_limits<float>::infinity()), 0x80000000u | kVaxLargest);
  EXPECT_EQ(FloatToVaxBits(std::numeric_limits<float>::denorm_min()), 0u);
  EXPECT_EQ(FloatToVaxBits(std::numeric_limits<float>::quiet_NaN()), 0x80000000u);
}

TEST(C3dFormat, ByteOrderOfEachProcessor) {
  std::uint8_t b[4];
  const C3dCodec intel{C3dProcessor::kIntel}, dec{C3dProcessor::kDec}, mips{C3dProcessor::kMips};
  intel.PutU16(0x1234, b);
  EXPECT_EQ(b[0], 0x34);
  EXPECT_EQ(b[1], 0x12);
  dec.PutU16(0x1234, b);
  EXPECT_EQ(b[0], 0x34);
  mips.PutU16(0x1234, b);
  EXPECT_EQ(b[0], 0x12);
  EXPECT_EQ(mips.I16(b), 0x1234);

  // 1.0f: IEEE 0x3F800000
  intel.PutF32(1.0f, b);
  EXPECT_EQ(std::vector<int>(b, b + 4), (std::vector<int>{0x00, 0x00, 0x80, 0x3F}));
  mips.PutF32(1.0f, b);
  EXPECT_EQ(std::vector<int>(b, b + 4), (std::vector<int>{0x3F, 0x80, 0x00, 0x00}));
  // VAX 1.0 in a file: the sign/exponent word first, each word little-endian
  dec.PutF32(1.0f, b);
  EXPECT_EQ(std::vector<int>(b, b + 4), (std::vector<int>{0x80, 0x40, 0x00, 0x00}));
  for (const C3dCodec& codec : {intel, dec, mips}) {
    for (float x : {1.0f, -2.5f, 1234.5678f, -0.001f, 0.0f}) {
      codec.PutF32(x, b);
      EXPECT_EQ(codec.F32(b), x) << ProcessorName(codec.processor);
    }
    codec.PutI16(-12345, b);
    EXPECT_EQ(codec.I16(b), -12345);
    EXPECT_EQ(codec.U16(b), 65536 - 12345);
  }
}

TEST(C3dFormat, Names) {
  EXPECT_EQ(ProcessorName(C3dProcessor::kIntel), "intel");
  EXPECT_EQ(ProcessorName(C3dProcessor::kDec), "dec");
  EXPECT_EQ(ProcessorName(C3dProcessor::kMips), "mips");
  EXPECT_EQ(StorageName(C3dStorage::kFloat), "float");
  EXPECT_EQ(StorageName(C3dStorage::kInt16), "int16");
  EXPECT_TRUE(IsC3dProcessorByte(84));
  EXPECT_TRUE(IsC3dProcessorByte(86));
  EXPECT_FALSE(IsC3dProcessorByte(83));
  EXPECT_FALSE(IsC3dProcessorByte(87));
}

}  // namespace
}  // namespace mimic
