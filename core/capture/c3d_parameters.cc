#include "core/capture/c3d_parameters.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>

namespace mimic {
namespace {

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string Trim(std::string_view s) {
  const std::size_t nul = s.find('\0');
  if (nul != std::string_view::npos) s = s.substr(0, nul);
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return std::string(s);
}

// Parameter and group names are printable ASCII (the standard uses A-Z, 0-9 and _; vendors add
// blanks and lower case). Anything else means the walk has run into garbage.
bool IsPlausibleName(std::span<const std::uint8_t> name) {
  return std::all_of(name.begin(), name.end(), [](std::uint8_t c) { return c >= 0x20 && c < 0x7F; });
}

// A parameter before its group name is known.
struct RawParameter {
  int group_id = 0;
  C3dParameter parameter;
};

}  // namespace

std::size_t C3dParameter::size() const {
  std::size_t n = 1;
  for (int d : dims) n *= static_cast<std::size_t>(d);
  return n;
}

std::optional<double> C3dParameter::Number(std::size_t i, bool unsigned_int) const {
  const std::size_t width = static_cast<std::size_t>(std::abs(type));
  if (width == 0 || (i + 1) * width > data.size()) return std::nullopt;
  const std::uint8_t* p = data.data() + i * width;
  switch (type) {
    case -1:
    case 1: return static_cast<double>(p[0]);
    case 2: return unsigned_int ? static_cast<double>(codec.U16(p)) : static_cast<double>(codec.I16(p));
    case 4: return static_cast<double>(codec.F32(p));
    default: return std::nullopt;
  }
}

std::vector<std::string> C3dParameter::Strings() const {
  std::vector<std::string> out;
  if (type != -1) return out;
  const std::string_view chars(reinterpret_cast<const char*>(data.data()), data.size());
  if (dims.size() <= 1) {
    out.push_back(Trim(chars));
    return out;
  }
  const std::size_t length = static_cast<std::size_t>(dims[0]);
  const std::size_t count = length == 0 ? 0 : data.size() / length;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(Trim(chars.substr(i * length, length)));
  return out;
}

const C3dParameter* C3dParameterSection::Find(std::string_view group, std::string_view name) const {
  for (const C3dParameter& p : parameters) {
    if (EqualsIgnoreCase(p.group, group) && EqualsIgnoreCase(p.name, name)) return &p;
  }
  return nullptr;
}

bool C3dParameterSection::IsBroken(std::string_view group, std::string_view name) const {
  const std::string key = Upper(group) + ":" + Upper(name);
  return std::find(broken.begin(), broken.end(), key) != broken.end();
}

bool C3dParameterSection::HasGroup(std::string_view group) const {
  return std::any_of(parameters.begin(), parameters.end(),
                     [&](const C3dParameter& p) { return EqualsIgnoreCase(p.group, group); });
}

C3dParameterSection ParseC3dParameters(std::span<const std::uint8_t> file, std::size_t offset,
                                       std::size_t limit, std::vector<std::string>& warnings) {
  C3dParameterSection section;
  limit = std::min(limit, file.size());
  if (offset + 4 > limit) {
    warnings.push_back("parameter section: no room for its 4-byte header");
    return section;
  }
  C3dCodec codec;
  codec.processor = static_cast<C3dProcessor>(file[offset + 3]);
  section.declared_blocks = file[offset + 2];
  const auto at = [&](std::size_t i) { return std::string("byte ") + std::to_string(i - offset); };

  std::map<int, std::string> group_names;
  std::vector<RawParameter> raw;
  std::vector<std::pair<int, std::string>> broken_raw;  // (group id, name)
  std::size_t pos = offset + 4;
  std::size_t walked_end = pos;
  while (true) {
    // the record's fixed part: name length, id, name, offset to the next record
    if (pos + 2 > limit) {
      warnings.push_back("parameter section: records run to the end of the available bytes (" +
                         at(limit) + ") without an end marker");
      break;
    }
    const int name_length = std::abs(static_cast<int>(static_cast<std::int8_t>(file[pos])));
    const int id = static_cast<std::int8_t>(file[pos + 1]);
    if (name_length == 0) break;  // the end marker
    if (id == 0) {
      warnings.push_back("parameter section: record at " + at(pos) +
                         " has group id 0; the section looks corrupt from here, stopped reading it");
      break;
    }
    const std::size_t name_end = pos + 2 + static_cast<std::size_t>(name_length);
    if (name_end + 2 > limit) {
      warnings.push_back("parameter section: record at " + at(pos) +
                         " is cut off by the end of the available bytes; stopped reading it");
      break;
    }
    const std::span<const std::uint8_t> name_bytes = file.subspan(pos + 2, name_length);
    if (!IsPlausibleName(name_bytes)) {
      warnings.push_back("parameter section: record at " + at(pos) +
                         " has a name with non-printable characters; the section looks corrupt "
                         "from here, stopped reading it");
      break;
    }
    const std::string name = Upper(std::string_view(
        reinterpret_cast<const char*>(name_bytes.data()), name_bytes.size()));
    const int next_offset = codec.I16(file.data() + name_end);

    // the offset bounds this record; 0 marks the last record
    const bool last = next_offset == 0;
    const bool offset_ok =
        last || (next_offset >= 2 && name_end + static_cast<std::size_t>(next_offset) <= limit);
    const std::size_t record_end =
        (last || !offset_ok) ? limit : name_end + static_cast<std::size_t>(next_offset);
    const auto group_it = group_names.find(std::abs(id));
    const std::string full_name =
        id < 0 ? name
               : (group_it != group_names.end() ? group_it->second + ":" + name
                                                : name + " (group " + std::to_string(id) + ")");
    const std::string what = (id < 0 ? "group " : "parameter ") + full_name + " at " + at(pos);

    // its contents: a group's description; a parameter's type, dimensions, data, description
    const std::size_t body = name_end + 2;
    std::optional<std::size_t> contents_end;  // set when the contents fit before record_end
    if (id < 0) {
      if (body + 1 <= record_end) contents_end = body + 1 + file[body];
      const auto [it, inserted] = group_names.emplace(-id, name);
      if (!inserted && it->second != name) {
        warnings.push_back("parameter section: group id " + std::to_string(-id) +
                           " is defined twice (" + it->second + ", " + name + "); kept " +
                           it->second);
      }
    } else {
      RawParameter p;
      p.group_id = id;
      p.parameter.name = name;
      p.parameter.codec = codec;
      bool ok = body + 2 <= record_end;
      std::size_t data_begin = body + 2;
      std::size_t data_end = data_begin;
      if (ok) {
        p.parameter.type = static_cast<std::int8_t>(file[body]);
        const int type = p.parameter.type;
        const std::size_t num_dims = file[body + 1];
        ok = (type == -1 || type == 1 || type == 2 || type == 4) &&
             data_begin + num_dims <= record_end;
        if (ok) {
          std::size_t bytes = static_cast<std::size_t>(std::abs(type));
          const std::size_t room = record_end - data_begin;
          for (std::size_t d = 0; d < num_dims; ++d) {
            const int dim = file[data_begin + d];
            p.parameter.dims.push_back(dim);
            bytes *= static_cast<std::size_t>(dim);
            if (bytes > room) bytes = room + 1;  // saturate: it cannot fit anyway
          }
          data_begin += num_dims;
          data_end = data_begin + bytes;
          ok = data_end <= record_end;
        }
      }
      if (ok) {
        p.parameter.data.assign(file.begin() + static_cast<std::ptrdiff_t>(data_begin),
                                file.begin() + static_cast<std::ptrdiff_t>(data_end));
        raw.push_back(std::move(p));
        contents_end = data_end < record_end ? data_end + 1 + file[data_end] : data_end;
        walked_end = std::max(walked_end, data_end);
      } else {
        warnings.push_back("parameter section: " + what +
                           " has a type, dimensions or data size that do not fit in its record; "
                           "dropped it");
        broken_raw.emplace_back(id, name);
      }
    }
    if (contents_end) walked_end = std::max(walked_end, std::min(*contents_end, record_end));

    // where the next record starts
    if (last) break;
    if (offset_ok) {
      pos = record_end;
      continue;
    }
    if (contents_end && *contents_end <= limit) {
      // a wrong offset (one SGI writer stored it byte-swapped) over a record that is itself
      // whole: go on after the record's own end
      warnings.push_back("parameter section: " + what + " has an offset to the next record (" +
                         std::to_string(next_offset) + ") that points outside the section; "
                         "continued after the record's own end");
      pos = *contents_end;
      continue;
    }
    warnings.push_back("parameter section: " + what + " has a bad offset to the next record (" +
                       std::to_string(next_offset) + "); stopped reading the section");
    break;
  }
  section.bytes_walked = walked_end - offset;

  // resolve group ids into names; parameters of undefined groups are ignored
  int orphans = 0;
  std::vector<std::string> duplicates;
  std::set<std::string> keys;
  for (RawParameter& p : raw) {
    const auto it = group_names.find(p.group_id);
    if (it == group_names.end()) {
      ++orphans;
      continue;
    }
    p.parameter.group = it->second;
    std::string key = p.parameter.group + ":" + p.parameter.name;
    if (!keys.insert(key).second) {
      duplicates.push_back(std::move(key));
      continue;
    }
    section.parameters.push_back(std::move(p.parameter));
  }
  if (!duplicates.empty()) {
    std::string list;
    for (std::size_t i = 0; i < duplicates.size() && i < 3; ++i) list += ", " + duplicates[i];
    warnings.push_back("parameter section: " + std::to_string(duplicates.size()) +
                       " parameters appear more than once (" + list.substr(2) +
                       (duplicates.size() > 3 ? ", ..." : "") + "); kept the first of each");
  }
  if (orphans > 0) {
    warnings.push_back("parameter section: " + std::to_string(orphans) +
                       " parameters belong to groups that are not defined; ignored them");
  }
  for (const auto& [group_id, name] : broken_raw) {
    const auto it = group_names.find(group_id);
    section.broken.push_back((it == group_names.end() ? std::string("?") : it->second) + ":" + name);
  }

  // the records may run past the block count the section header declares (BTK's
  // parameterOverflow.c3d); the walk is bounded by the data section instead
  const std::size_t declared_bytes = static_cast<std::size_t>(section.declared_blocks) * kC3dBlockBytes;
  if (section.bytes_walked > declared_bytes && !raw.empty()) {
    warnings.push_back("parameter section: its records run to byte " +
                       std::to_string(section.bytes_walked) + ", past the " +
                       std::to_string(section.declared_blocks) + " blocks (" +
                       std::to_string(declared_bytes) + " bytes) its header declares");
  }
  return section;
}

void C3dParameterWriter::Add(int id, std::string_view name, int type, const std::vector<int>& dims,
                             const std::vector<std::uint8_t>& data, std::size_t count) {
  if (name.empty() || name.size() > 127) {
    throw std::invalid_argument("C3D parameter name '" + std::string(name) + "' must have 1..127 characters");
  }
  if (id < 1 || id > 127) throw std::invalid_argument("C3D group id out of 1..127");
  if (dims.size() > 7) throw std::invalid_argument("C3D parameter " + std::string(name) + ": more than 7 dimensions");
  std::size_t expected = 1;
  for (int d : dims) {
    if (d < 0 || d > 255) throw std::invalid_argument("C3D parameter " + std::string(name) + ": dimension above 255");
    expected *= static_cast<std::size_t>(d);
  }
  if (expected != count) {
    throw std::invalid_argument("C3D parameter " + std::string(name) + ": values do not match dimensions");
  }
  Record r;
  r.bytes.push_back(static_cast<std::uint8_t>(name.size()));
  r.bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(id)));
  r.bytes.insert(r.bytes.end(), name.begin(), name.end());
  r.offset_field = r.bytes.size();
  r.bytes.push_back(0);
  r.bytes.push_back(0);
  r.bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(type)));
  r.bytes.push_back(static_cast<std::uint8_t>(dims.size()));
  for (int d : dims) r.bytes.push_back(static_cast<std::uint8_t>(d));
  r.bytes.insert(r.bytes.end(), data.begin(), data.end());
  r.bytes.push_back(0);  // description length (descriptions of parameters are not written)
  if (r.bytes.size() - r.offset_field > 32767) {
    throw std::invalid_argument("C3D parameter " + std::string(name) + ": record above 32767 bytes");
  }
  records_.push_back(std::move(r));
}

void C3dParameterWriter::AddGroup(int id, std::string_view name, std::string_view description) {
  if (id < 1 || id > 127) throw std::invalid_argument("C3D group id out of 1..127");
  if (name.empty() || name.size() > 127) {
    throw std::invalid_argument("C3D group name '" + std::string(name) + "' must have 1..127 characters");
  }
  Record r;
  r.bytes.push_back(static_cast<std::uint8_t>(name.size()));
  r.bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(-id)));
  r.bytes.insert(r.bytes.end(), name.begin(), name.end());
  r.offset_field = r.bytes.size();
  r.bytes.push_back(0);
  r.bytes.push_back(0);
  const std::size_t length = std::min<std::size_t>(description.size(), 255);
  r.bytes.push_back(static_cast<std::uint8_t>(length));
  r.bytes.insert(r.bytes.end(), description.begin(), description.begin() + static_cast<std::ptrdiff_t>(length));
  records_.push_back(std::move(r));
}

void C3dParameterWriter::AddInt16(int group_id, std::string_view name,
                                  const std::vector<std::uint16_t>& values, const std::vector<int>& dims) {
  std::vector<std::uint8_t> data(2 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) codec_.PutU16(values[i], data.data() + 2 * i);
  Add(group_id, name, 2, dims, data, values.size());
}

void C3dParameterWriter::AddFloat(int group_id, std::string_view name, const std::vector<float>& values,
                                  const std::vector<int>& dims) {
  std::vector<std::uint8_t> data(4 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) codec_.PutF32(values[i], data.data() + 4 * i);
  Add(group_id, name, 4, dims, data, values.size());
}

void C3dParameterWriter::AddString(int group_id, std::string_view name, std::string_view value) {
  if (value.size() > 255) {
    throw std::invalid_argument("C3D parameter " + std::string(name) + ": dimension above 255");
  }
  const std::vector<std::uint8_t> data(value.begin(), value.end());
  Add(group_id, name, -1, {static_cast<int>(value.size())}, data, value.size());
}

void C3dParameterWriter::AddStrings(int group_id, std::string_view name,
                                    const std::vector<std::string>& values) {
  std::size_t length = 1;
  for (const std::string& v : values) length = std::max(length, v.size());
  std::vector<std::uint8_t> data;
  data.reserve(length * values.size());
  for (const std::string& v : values) {
    data.insert(data.end(), v.begin(), v.end());
    data.insert(data.end(), length - v.size(), ' ');
  }
  if (length > 255 || values.size() > 255) {
    throw std::invalid_argument("C3D parameter " + std::string(name) + ": dimension above 255");
  }
  Add(group_id, name, -1, {static_cast<int>(length), static_cast<int>(values.size())}, data,
      data.size());
}

std::size_t C3dParameterWriter::Blocks() const {
  std::size_t bytes = 4;
  for (const Record& r : records_) bytes += r.bytes.size();
  return (bytes + kC3dBlockBytes - 1) / kC3dBlockBytes;
}

std::vector<std::uint8_t> C3dParameterWriter::Finish() const {
  std::vector<std::uint8_t> out = {1, kC3dHeaderKey, static_cast<std::uint8_t>(std::min<std::size_t>(Blocks(), 255)),
                                   static_cast<std::uint8_t>(codec_.processor)};
  for (std::size_t i = 0; i < records_.size(); ++i) {
    const Record& r = records_[i];
    const std::size_t at = out.size();
    out.insert(out.end(), r.bytes.begin(), r.bytes.end());
    const std::size_t offset = i + 1 < records_.size() ? r.bytes.size() - r.offset_field : 0;
    codec_.PutU16(static_cast<std::uint16_t>(offset), out.data() + at + r.offset_field);
  }
  out.resize(Blocks() * kC3dBlockBytes, 0);
  return out;
}

}  // namespace mimic
