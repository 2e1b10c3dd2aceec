#pragma once
/// The parameter section of a C3D file: a defensive walk over its group and parameter records,
/// and typed access to the values found.
///
/// Records follow the 4-byte section header (key, key, block count, processor type). Each record
/// is: name length (signed byte; negative = locked; 0 ends the section), id (signed byte; negative =
/// group number, positive = the group a parameter belongs to), the name, a 16-bit offset from the
/// offset field to the next record (0 = last record), then for a group its description, and for a
/// parameter its type (-1 char, 1 byte, 2 int16, 4 float), dimension count, dimensions (unsigned
/// bytes), data and description. The walk never reads outside the bytes it is given: a record that
/// does not fit, a bad offset or a garbage name stops it with a warning, and a parameter whose data
/// overrun its own record is dropped with a warning (its name is kept in `broken`).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/capture/c3d_format.h"

namespace mimic {

/// One parameter as stored: names upper-cased, data as raw bytes in the file's byte order.
struct C3dParameter {
  std::string group;               ///< group name, upper case ("POINT")
  std::string name;                ///< parameter name, upper case ("LABELS")
  int type = 0;                    ///< -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;           ///< dimensions, first varying fastest (may be empty: a scalar)
  std::vector<std::uint8_t> data;  ///< |type| * product(dims) bytes
  C3dCodec codec;                  ///< the file's byte order and float format

  /// Number of elements (product of dims; 1 for a scalar).
  std::size_t size() const;
  /// Element i as a number: char/byte as unsigned bytes, int16 signed or (when `unsigned_int`)
  /// unsigned, float as stored. Empty when i is out of range or the type is unknown.
  std::optional<double> Number(std::size_t i, bool unsigned_int = false) const;
  /// The value of a char parameter as strings: dims[0] characters each (a single string for 0 or
  /// 1 dims), cut at the first NUL and trimmed of blanks at both ends. Empty for other types.
  std::vector<std::string> Strings() const;
};

/// What the walk found.
struct C3dParameterSection {
  std::vector<C3dParameter> parameters;  ///< in file order; duplicates keep their first entry
  std::vector<std::string> broken;       ///< "GROUP:NAME" of parameters dropped as inconsistent
  int declared_blocks = 0;               ///< byte 3 of the section header
  std::size_t bytes_walked = 0;          ///< from the section start to the end of the last record

  /// The parameter GROUP:NAME (case-insensitive), or nullptr.
  const C3dParameter* Find(std::string_view group, std::string_view name) const;
  /// Whether GROUP:NAME was present but dropped as inconsistent.
  bool IsBroken(std::string_view group, std::string_view name) const;
  /// Whether any parameter of `group` was found.
  bool HasGroup(std::string_view group) const;
};

/// Builds a parameter section: the 4-byte header, groups and parameters in the order added, the
/// offsets between them (0 on the last record) and zero padding to whole blocks. Used by the C3D
/// writer, and by tests to build unusual files. Throws std::invalid_argument for what the format
/// cannot hold: a name longer than 127 characters, a group id outside 1..127, a dimension above
/// 255, more than 7 dimensions, values that do not match the dimensions, a record above 32767
/// bytes.
class C3dParameterWriter {
 public:
  explicit C3dParameterWriter(C3dProcessor processor) : codec_{processor} {}

  void AddGroup(int id, std::string_view name, std::string_view description = "");
  /// 16-bit integers (signed or unsigned: the bits are written); `dims` empty for a scalar.
  void AddInt16(int group_id, std::string_view name, const std::vector<std::uint16_t>& values,
                const std::vector<int>& dims = {});
  /// Floats in the processor's format; `dims` empty for a scalar.
  void AddFloat(int group_id, std::string_view name, const std::vector<float>& values,
                const std::vector<int>& dims = {});
  /// One string, dims [length] (written as given: embedded blanks or NULs are kept).
  void AddString(int group_id, std::string_view name, std::string_view value);
  /// Strings padded with blanks to the longest, dims [length, count].
  void AddStrings(int group_id, std::string_view name, const std::vector<std::string>& values);

  /// The size of Finish(), in blocks.
  std::size_t Blocks() const;
  /// The section's bytes.
  std::vector<std::uint8_t> Finish() const;

 private:
  struct Record {
    std::vector<std::uint8_t> bytes;
    std::size_t offset_field = 0;  // where the offset to the next record goes
  };
  void Add(int id, std::string_view name, int type, const std::vector<int>& dims,
           const std::vector<std::uint8_t>& data, std::size_t count);

  C3dCodec codec_;
  std::vector<Record> records_;
};

/// Walks the parameter section that starts at byte `offset` of `file`, reading no byte at or beyond
/// `limit` (clamped to the file size). The processor type is byte offset+3 and must be valid (the
/// caller checks). Problems are appended to `warnings`; nothing throws.
C3dParameterSection ParseC3dParameters(std::span<const std::uint8_t> file, std::size_t offset,
                                       std::size_t limit, std::vector<std::string>& warnings);

}  // namespace mimic
