#pragma once
/// Binary encodings of the C3D format shared by the reader and the writer: the three processor
/// types (byte order and float format) and DEC VAX F-float conversion.
///
/// A C3D file is a sequence of 512-byte blocks: a header (block 1), a parameter section (from the
/// block named by header byte 1) and a data section (from the block named by header word 9).
/// Integers are 16-bit, floats 32-bit, both in the byte order of the processor type recorded in
/// byte 4 of the parameter section: 84 Intel (little-endian, IEEE), 85 DEC (little-endian integers,
/// VAX F floats), 86 MIPS/SGI (big-endian, IEEE).

#include <cstddef>
#include <cstdint>
#include <string>

namespace mimic {

/// Size of a C3D block, bytes.
inline constexpr std::size_t kC3dBlockBytes = 512;
/// Byte 2 of every C3D header.
inline constexpr std::uint8_t kC3dHeaderKey = 0x50;

/// The processor type of a C3D file; the value is the byte stored in the parameter section.
enum class C3dProcessor : std::uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

/// How point (and analog) samples are stored: 32-bit floats or 16-bit integers times POINT:SCALE.
enum class C3dStorage { kFloat, kInt16 };

/// "intel", "dec" or "mips" (the MarkerTrial::processor spelling).
std::string ProcessorName(C3dProcessor processor);
/// "float" or "int16" (the MarkerTrial::storage spelling).
std::string StorageName(C3dStorage storage);

/// Whether `byte` is one of the three processor type bytes (84, 85, 86).
bool IsC3dProcessorByte(std::uint8_t byte);

/// The value of a DEC VAX F-float given as its 32-bit pattern in VAX bit order (sign bit 31,
/// exponent bits 30-23 with bias 128, 23 fraction bits after a hidden 0.1 binary point). Exponent 0
/// is zero, or NaN for the "reserved operand" with the sign bit set.
float VaxBitsToFloat(std::uint32_t vax_bits);
/// The VAX F-float bit pattern of `value`; exact for every float VAX can represent. Values below
/// VAX's smallest magnitude (2^-128) become 0; beyond its largest (about 1.7e38), and infinities,
/// saturate; NaN becomes the reserved operand.
std::uint32_t FloatToVaxBits(float value);

/// Decoding and encoding of 16-bit integers and 32-bit floats in a processor's byte order. Each
/// reads or writes exactly 2 (integers) or 4 (floats) bytes at `p`; callers check bounds.
struct C3dCodec {
  C3dProcessor processor = C3dProcessor::kIntel;

  std::uint16_t U16(const std::uint8_t* p) const;
  std::int16_t I16(const std::uint8_t* p) const { return static_cast<std::int16_t>(U16(p)); }
  float F32(const std::uint8_t* p) const;

  void PutU16(std::uint16_t value, std::uint8_t* p) const;
  void PutI16(std::int16_t value, std::uint8_t* p) const {
    PutU16(static_cast<std::uint16_t>(value), p);
  }
  void PutF32(float value, std::uint8_t* p) const;
};

}  // namespace mimic
