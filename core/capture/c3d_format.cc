#include "core/capture/c3d_format.h"

#include <bit>
#include <cmath>
#include <limits>

namespace mimic {

std::string ProcessorName(C3dProcessor processor) {
  switch (processor) {
    case C3dProcessor::kIntel: return "intel";
    case C3dProcessor::kDec: return "dec";
    case C3dProcessor::kMips: return "mips";
  }
  return "unknown";
}

std::string StorageName(C3dStorage storage) {
  return storage == C3dStorage::kFloat ? "float" : "int16";
}

bool IsC3dProcessorByte(std::uint8_t byte) { return byte >= 84 && byte <= 86; }

float VaxBitsToFloat(std::uint32_t vax_bits) {
  const bool negative = (vax_bits >> 31) != 0;
  const int exponent = static_cast<int>((vax_bits >> 23) & 0xFFu);
  const std::uint32_t fraction = vax_bits & 0x7FFFFFu;
  if (exponent == 0) {
    return negative ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  }
  // value = 0.1fff...(binary) * 2^(exponent - 128) = (1 + fraction / 2^23) * 2^(exponent - 129)
  const double magnitude = std::ldexp(1.0 + fraction / 8388608.0, exponent - 129);
  return static_cast<float>(negative ? -magnitude : magnitude);
}

std::uint32_t FloatToVaxBits(float value) {
  constexpr std::uint32_t kReservedOperand = 0x80000000u;
  constexpr std::uint32_t kLargest = 0x7FFFFFFFu;
  if (std::isnan(value)) return kReservedOperand;
  const std::uint32_t sign = std::signbit(value) ? 0x80000000u : 0u;
  if (std::isinf(value)) return sign | kLargest;
  if (value == 0.0f) return 0u;
  // |value| = f * 2^k with f in [0.5, 1): VAX stores f as 0.1 followed by 23 fraction bits.
  int k = 0;
  const double f = std::frexp(std::fabs(static_cast<double>(value)), &k);
  int exponent = k + 128;
  auto fraction = static_cast<std::uint32_t>(std::llround((f - 0.5) * 16777216.0));
  if (fraction == 0x800000u) {  // rounding carried into the hidden bit
    fraction = 0;
    ++exponent;
  }
  if (exponent <= 0) return 0u;
  if (exponent > 255) return sign | kLargest;
  return sign | (static_cast<std::uint32_t>(exponent) << 23) | fraction;
}

std::uint16_t C3dCodec::U16(const std::uint8_t* p) const {
  if (processor == C3dProcessor::kMips) return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}

float C3dCodec::F32(const std::uint8_t* p) const {
  switch (processor) {
    case C3dProcessor::kIntel:
      return std::bit_cast<float>(static_cast<std::uint32_t>(p[0]) | (std::uint32_t{p[1]} << 8) |
                                  (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24));
    case C3dProcessor::kMips:
      return std::bit_cast<float>((std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) |
                                  (std::uint32_t{p[2]} << 8) | static_cast<std::uint32_t>(p[3]));
    case C3dProcessor::kDec:
      // two little-endian 16-bit words, the one holding sign and exponent first
      return VaxBitsToFloat((std::uint32_t{p[1]} << 24) | (std::uint32_t{p[0]} << 16) |
                            (std::uint32_t{p[3]} << 8) | static_cast<std::uint32_t>(p[2]));
  }
  return std::numeric_limits<float>::quiet_NaN();
}

void C3dCodec::PutU16(std::uint16_t value, std::uint8_t* p) const {
  if (processor == C3dProcessor::kMips) {
    p[0] = static_cast<std::uint8_t>(value >> 8);
    p[1] = static_cast<std::uint8_t>(value);
  } else {
    p[0] = static_cast<std::uint8_t>(value);
    p[1] = static_cast<std::uint8_t>(value >> 8);
  }
}

void C3dCodec::PutF32(float value, std::uint8_t* p) const {
  switch (processor) {
    case C3dProcessor::kIntel: {
      const auto bits = std::bit_cast<std::uint32_t>(value);
      for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(bits >> (8 * i));
      return;
    }
    case C3dProcessor::kMips: {
      const auto bits = std::bit_cast<std::uint32_t>(value);
      for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(bits >> (24 - 8 * i));
      return;
    }
    case C3dProcessor::kDec: {
      const std::uint32_t bits = FloatToVaxBits(value);
      p[0] = static_cast<std::uint8_t>(bits >> 16);
      p[1] = static_cast<std::uint8_t>(bits >> 24);
      p[2] = static_cast<std::uint8_t>(bits);
      p[3] = static_cast<std::uint8_t>(bits >> 8);
      return;
    }
  }
}

}  // namespace mimic
