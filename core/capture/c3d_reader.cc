#include "core/capture/c3d_reader.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/capture/c3d_format.h"
#include "core/capture/c3d_parameters.h"
#include "core/timing/optotrak_timing.h"

namespace mimic {
namespace {

/// The largest frame number a 16-bit header word can hold; a header at it may be saturated.
constexpr std::uint32_t kHeaderFrameLimit = 65535;
/// Relative difference beyond which two copies of a value (header, parameter) disagree.
constexpr double kAgreeRelative = 1e-4;

std::string Hex(unsigned value) {
  std::ostringstream s;
  s << "0x" << std::hex << value;
  return s.str();
}

std::string Number(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

bool Agree(double a, double b) {
  return std::fabs(a - b) <= kAgreeRelative * std::max(std::fabs(a), std::fabs(b));
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// The words of the header record this reader uses (words counted from 1 as the C3D manual does).
struct C3dHeader {
  std::uint16_t num_points = 0;     // word 2
  std::uint16_t analog_per_frame = 0;  // word 3: analog samples per point frame, all channels
  std::uint16_t first_frame = 0;    // word 4
  std::uint16_t last_frame = 0;     // word 5
  float scale = 0.0f;               // words 7-8
  std::uint16_t data_start = 0;     // word 9
  std::uint16_t analog_per_channel = 0;  // word 10
  float rate = 0.0f;                // words 11-12
};

C3dHeader DecodeHeader(std::span<const std::uint8_t> bytes, const C3dCodec& codec) {
  C3dHeader h;
  const std::uint8_t* p = bytes.data();
  h.num_points = codec.U16(p + 2);
  h.analog_per_frame = codec.U16(p + 4);
  h.first_frame = codec.U16(p + 6);
  h.last_frame = codec.U16(p + 8);
  h.scale = codec.F32(p + 12);
  h.data_start = codec.U16(p + 16);
  h.analog_per_channel = codec.U16(p + 18);
  h.rate = codec.F32(p + 20);
  return h;
}

/// Whether a float-storage residual word marks a point seen: the float holds a 16-bit signed
/// integer (camera mask in the high byte, residual in the low byte), negative when not seen.
bool ResidualWordSeen(double word) {
  if (!(word >= 0.0)) return false;  // negative or NaN
  if (word >= 65536.0) return false;  // not a 16-bit word
  return (static_cast<std::uint32_t>(word) & 0x8000u) == 0;
}

/// A 32-bit unsigned value stored as two 16-bit words, low word first (TRIAL:ACTUAL_*_FIELD,
/// an int16 POINT:LONG_FRAMES), or a single word, or a float.
std::optional<double> Wide(const C3dParameter* p) {
  if (p == nullptr) return std::nullopt;
  if (p->type == 2 && p->size() >= 2) {
    const auto lo = p->Number(0, true);
    const auto hi = p->Number(1, true);
    if (lo && hi) return *lo + 65536.0 * *hi;
  }
  const auto v = p->Number(0, true);
  // frame numbers and counts are 32-bit: anything else is not a usable value
  if (v && std::isfinite(*v) && *v >= 0 && *v <= 4294967295.0) return std::floor(*v + 0.5);
  return std::nullopt;
}

/// All strings of GROUP:BASE, GROUP:BASE2, GROUP:BASE3, ... in order.
std::vector<std::string> ContinuedStrings(const C3dParameterSection& params, const char* group,
                                          const std::string& base, bool* found) {
  std::vector<std::string> out;
  *found = false;
  for (int k = 1; k < 256; ++k) {
    const C3dParameter* p = params.Find(group, k == 1 ? base : base + std::to_string(k));
    if (p == nullptr) break;
    *found = true;
    const std::vector<std::string> part = p->Strings();
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

class C3dDecoder {
 public:
  C3dDecoder(std::span<const std::uint8_t> bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}

  MarkerTrial Decode();

 private:
  CaptureFileError Fail(const std::string& section, const std::string& problem) const {
    return CaptureFileError(source_ + ": " + section + ": " + problem);
  }
  void Warn(std::string message) { trial_.warnings.push_back(std::move(message)); }

  void ReadHeaderAndParameters();
  void CheckEssentialParameters() const;
  void ChoosePointCount();
  void ChooseDataStart();
  void ChooseScaleAndStorage();
  void ChooseRate();
  void ChooseUnits();
  void ChooseFrameRange();
  void ReadLabels();
  void ReadDescriptionsAndManufacturer();
  void CountFrames();
  void ReadFrames();

  std::span<const std::uint8_t> bytes_;
  std::string source_;
  MarkerTrial trial_;
  C3dCodec codec_;
  C3dHeader header_;
  C3dParameterSection params_;
  std::size_t parameter_offset_ = 0;
  int num_points_ = 0;
  std::size_t data_offset_ = 0;
  std::uint32_t data_start_block_ = 0;
  double scale_ = 0.0;
  C3dStorage storage_ = C3dStorage::kFloat;
  double metres_per_unit_ = 1e-3;
  std::uint64_t declared_frames_ = 0;
  std::size_t frame_bytes_ = 0;  // point and analog samples of one frame
  std::size_t num_frames_ = 0;   // whole frames to read
};

MarkerTrial C3dDecoder::Decode() {
  trial_.source = source_;
  ReadHeaderAndParameters();
  CheckEssentialParameters();
  ChoosePointCount();
  ChooseDataStart();
  ChooseScaleAndStorage();
  ChooseRate();
  ChooseUnits();
  ChooseFrameRange();
  CountFrames();  // before the labels: a file without data fails before any large allocation
  ReadLabels();
  ReadDescriptionsAndManufacturer();
  ReadFrames();
  return std::move(trial_);
}

void C3dDecoder::ReadHeaderAndParameters() {
  // the header block and the pointer to the parameter section (byte 1)
  if (bytes_.size() < kC3dBlockBytes) {
    throw Fail("header", "the file has " + std::to_string(bytes_.size()) +
                             " bytes, fewer than the 512-byte header block");
  }
  if (bytes_[1] != kC3dHeaderKey) {
    throw Fail("header", "byte 2 is " + Hex(bytes_[1]) + ", not the C3D key 0x50: not a C3D file");
  }
  const int parameter_block = bytes_[0];
  if (parameter_block < 2) {
    throw Fail("header", "the parameter section pointer (byte 1) is block " +
                             std::to_string(parameter_block) + "; it must be 2 or more");
  }
  parameter_offset_ = static_cast<std::size_t>(parameter_block - 1) * kC3dBlockBytes;
  if (parameter_offset_ + 4 > bytes_.size()) {
    throw Fail("header", "the parameter section pointer (byte 1) names block " +
                             std::to_string(parameter_block) + ", past the end of the file (" +
                             std::to_string(bytes_.size()) + " bytes)");
  }

  // the processor type (byte 4 of the parameter section) fixes byte order and float format
  const std::uint8_t processor = bytes_[parameter_offset_ + 3];
  if (!IsC3dProcessorByte(processor)) {
    throw Fail("parameter section", "processor type byte is " + std::to_string(processor) +
                                        "; expected 84 (Intel), 85 (DEC) or 86 (MIPS)");
  }
  codec_.processor = static_cast<C3dProcessor>(processor);
  header_ = DecodeHeader(bytes_, codec_);
  trial_.processor = ProcessorName(codec_.processor);

  // walk the parameters up to the data section when it follows them, else to the end of file
  std::size_t limit = bytes_.size();
  if (header_.data_start > parameter_block) {
    limit = std::min(limit, static_cast<std::size_t>(header_.data_start - 1) * kC3dBlockBytes);
  }
  params_ = ParseC3dParameters(bytes_, parameter_offset_, limit, trial_.warnings);
  if (params_.parameters.empty()) {
    Warn("parameter section: no parameters (block " + std::to_string(parameter_block) +
         "); read the points from the header alone");
  } else if (!params_.HasGroup("POINT")) {
    Warn("parameter section: no POINT group; read the points from the header alone");
  }
}

void C3dDecoder::CheckEssentialParameters() const {
  // a POINT or TRIAL parameter this reader needs that was dropped as inconsistent is fatal
  static const char* const kEssential[][2] = {
      {"POINT", "USED"},        {"POINT", "SCALE"},      {"POINT", "RATE"},
      {"POINT", "DATA_START"},  {"POINT", "FRAMES"},     {"POINT", "UNITS"},
      {"POINT", "LONG_FRAMES"}, {"POINT", "LABELS"},     {"TRIAL", "ACTUAL_START_FIELD"},
      {"TRIAL", "ACTUAL_END_FIELD"}};
  for (const auto& [group, name] : kEssential) {
    if (params_.IsBroken(group, name)) {
      throw Fail("parameter section", std::string(group) + ":" + name +
                                          " has a size or type that does not fit its record");
    }
  }
  for (const std::string& key : params_.broken) {
    if (key.rfind("POINT:LABELS", 0) == 0) {
      throw Fail("parameter section", key + " has a size or type that does not fit its record");
    }
  }
}

void C3dDecoder::ChoosePointCount() {
  num_points_ = header_.num_points;
  if (const C3dParameter* used = params_.Find("POINT", "USED")) {
    const auto v = used->Number(0, true);
    if (!v) throw Fail("parameter section", "POINT:USED has no value");
    if (*v != header_.num_points) {
      throw Fail("parameter section", "POINT:USED is " + Number(*v) + " but the header (word 2) says " +
                                          std::to_string(header_.num_points) + " points");
    }
  }
}

void C3dDecoder::ChooseDataStart() {
  // the header's word 9 first, POINT:DATA_START (unsigned: values above 32767 exist) if it is bad
  const std::size_t parameters_end = parameter_offset_ + params_.bytes_walked;
  const auto usable = [&](std::uint32_t block) {
    if (block < 2) return false;
    const std::size_t offset = static_cast<std::size_t>(block - 1) * kC3dBlockBytes;
    if (offset > bytes_.size()) return false;
    return offset <= parameter_offset_ || offset >= parameters_end;
  };
  std::optional<std::uint32_t> from_parameter;
  if (const C3dParameter* p = params_.Find("POINT", "DATA_START")) {
    const auto v = p->Number(0, true);
    if (v && *v >= 0 && *v <= 65535) from_parameter = static_cast<std::uint32_t>(*v);
  }
  if (usable(header_.data_start)) {
    data_start_block_ = header_.data_start;
    if (from_parameter && *from_parameter != header_.data_start) {
      Warn("POINT:DATA_START is " + std::to_string(*from_parameter) + " but header word 9 is " +
           std::to_string(header_.data_start) + "; used the header's");
    }
  } else if (from_parameter && usable(*from_parameter)) {
    data_start_block_ = *from_parameter;
    Warn("header word 9 (data start block " + std::to_string(header_.data_start) +
         ") is unusable; used POINT:DATA_START (" + std::to_string(*from_parameter) + ")");
  } else {
    std::string problem = "the data section pointer (header word 9) is block " +
                          std::to_string(header_.data_start);
    if (from_parameter) problem += ", POINT:DATA_START is " + std::to_string(*from_parameter);
    throw Fail("header", problem + ": not a block after the header and parameters inside the file (" +
                             std::to_string(bytes_.size()) + " bytes)");
  }
  data_offset_ = static_cast<std::size_t>(data_start_block_ - 1) * kC3dBlockBytes;
}

void C3dDecoder::ChooseScaleAndStorage() {
  const auto usable = [](double s) { return std::isfinite(s) && s != 0.0; };
  std::optional<double> from_parameter;
  if (const C3dParameter* p = params_.Find("POINT", "SCALE")) from_parameter = p->Number(0);
  const double from_header = header_.scale;
  if (usable(from_header)) {
    scale_ = from_header;
    if (from_parameter && usable(*from_parameter) && !Agree(*from_parameter, from_header)) {
      Warn("POINT:SCALE is " + Number(*from_parameter) + " but the header scale (words 7-8) is " +
           Number(from_header) + "; used the header's");
    }
  } else if (from_parameter && usable(*from_parameter)) {
    scale_ = *from_parameter;
    Warn("the header scale (words 7-8) is " + Number(from_header) + "; used POINT:SCALE (" +
         Number(*from_parameter) + ")");
  } else {
    throw Fail("header", "the scale factor (words 7-8) is " + Number(from_header) +
                             (from_parameter ? " and POINT:SCALE is " + Number(*from_parameter) : "") +
                             ": it must be a non-zero number (its sign tells float from integer storage)");
  }
  storage_ = scale_ < 0 ? C3dStorage::kFloat : C3dStorage::kInt16;
  trial_.storage = StorageName(storage_);
}

void C3dDecoder::ChooseRate() {
  const auto usable = [](double r) { return std::isfinite(r) && r > 0.0 && r < 1e7; };
  std::optional<double> from_parameter;
  if (const C3dParameter* p = params_.Find("POINT", "RATE")) from_parameter = p->Number(0);
  const double from_header = header_.rate;
  if (from_parameter && usable(*from_parameter)) {
    trial_.rate_hz = *from_parameter;
    if (usable(from_header) && !Agree(from_header, *from_parameter)) {
      Warn("POINT:RATE is " + Number(*from_parameter) + " Hz but the header rate (words 11-12) is " +
           Number(from_header) + " Hz; used POINT:RATE");
    }
  } else if (usable(from_header)) {
    trial_.rate_hz = from_header;
    if (from_parameter) {
      Warn("POINT:RATE is " + Number(*from_parameter) + "; used the header rate (" +
           Number(from_header) + " Hz)");
    }
  } else {
    throw Fail("header", "no usable frame rate: header words 11-12 hold " + Number(from_header) +
                             (from_parameter ? " and POINT:RATE " + Number(*from_parameter) : "") +
                             " Hz");
  }
}

void C3dDecoder::ChooseUnits() {
  std::string units;
  if (const C3dParameter* p = params_.Find("POINT", "UNITS")) {
    const std::vector<std::string> s = p->Strings();
    if (!s.empty()) units = s.front();
  }
  trial_.units_in_file = units;
  const std::string unit = Lower(units);
  if (unit.empty()) {
    Warn("POINT:UNITS is absent; assumed mm");
    metres_per_unit_ = 1e-3;
  } else if (unit == "mm") {
    metres_per_unit_ = 1e-3;
  } else if (unit == "cm") {
    metres_per_unit_ = 1e-2;
  } else if (unit == "m") {
    metres_per_unit_ = 1.0;
  } else {
    throw Fail("parameter section", "POINT:UNITS is '" + units + "'; readable units are mm, cm and m");
  }
}

void C3dDecoder::ChooseFrameRange() {
  // the header's range, 16-bit and saturated at 65535 for long trials
  std::uint64_t first = header_.first_frame;
  std::uint64_t count = header_.last_frame >= header_.first_frame
                            ? std::uint64_t{header_.last_frame} - header_.first_frame + 1
                            : 0;
  const bool saturated = header_.last_frame == kHeaderFrameLimit ||
                         header_.first_frame == kHeaderFrameLimit;
  if (header_.last_frame < header_.first_frame) {
    Warn("header frame range " + std::to_string(header_.first_frame) + ".." +
         std::to_string(header_.last_frame) + " is empty");
  }

  // TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD: 32-bit frame numbers
  const auto start = Wide(params_.Find("TRIAL", "ACTUAL_START_FIELD"));
  const auto end = Wide(params_.Find("TRIAL", "ACTUAL_END_FIELD"));
  std::optional<double> point_frames;
  if (const C3dParameter* p = params_.Find("POINT", "FRAMES")) {
    point_frames = p->type == 4 ? Wide(p) : p->Number(0, true);
  }
  const auto long_frames = Wide(params_.Find("POINT", "LONG_FRAMES"));
  if (start && end && *end >= *start) {
    const auto trial_first = static_cast<std::uint64_t>(*start);
    const auto trial_count = static_cast<std::uint64_t>(*end - *start + 1);
    if (saturated || count == 0) {
      first = trial_first;
      count = trial_count;
    } else if (trial_first != first || trial_count != count) {
      Warn("TRIAL:ACTUAL_START_FIELD..ACTUAL_END_FIELD (" + Number(*start) + ".." + Number(*end) +
           ") disagree with the header frame range " + std::to_string(header_.first_frame) + ".." +
           std::to_string(header_.last_frame) + "; used the header's");
    }
  } else {
    const std::optional<double> other = long_frames ? long_frames : point_frames;
    if (other && *other >= 0) {
      const auto other_count = static_cast<std::uint64_t>(*other);
      if ((saturated && other_count > count) || (count == 0 && other_count > 0)) {
        count = other_count;
      } else if (other_count != count) {
        Warn(std::string(long_frames ? "POINT:LONG_FRAMES" : "POINT:FRAMES") + " is " +
             std::to_string(other_count) + " but the header frame range " +
             std::to_string(header_.first_frame) + ".." + std::to_string(header_.last_frame) +
             " holds " + std::to_string(count) + " frames; used the header's");
      }
    }
  }
  trial_.first_frame = static_cast<int>(std::min<std::uint64_t>(first, 0x7FFFFFFF));
  declared_frames_ = count;
}

void C3dDecoder::ReadLabels() {
  bool found = false;
  std::vector<std::string> labels = ContinuedStrings(params_, "POINT", "LABELS", &found);
  if (!found) {
    labels.clear();
    for (int i = 0; i < num_points_; ++i) labels.push_back("Point" + std::to_string(i + 1));
    if (num_points_ > 0) {
      Warn("POINT:LABELS is absent; named the " + std::to_string(num_points_) +
           " points Point1..Point" + std::to_string(num_points_));
    }
  } else if (static_cast<int>(labels.size()) < num_points_) {
    throw Fail("parameter section", "POINT:LABELS holds " + std::to_string(labels.size()) +
                                        " labels but POINT:USED (header word 2) says " +
                                        std::to_string(num_points_) + " points");
  } else {
    labels.resize(num_points_);  // the standard lets LABELS hold more entries than USED
  }

  // blank labels get generated names; duplicates are kept but reported
  int blank = 0;
  std::unordered_map<std::string, int> seen;
  std::vector<std::string> duplicates;
  for (int i = 0; i < num_points_; ++i) {
    if (labels[i].empty()) {
      labels[i] = "Point" + std::to_string(i + 1);
      ++blank;
    }
    if (seen[labels[i]]++ == 1) duplicates.push_back(labels[i]);
  }
  if (blank > 0) {
    Warn("POINT:LABELS has " + std::to_string(blank) + " blank labels; named them Point<n>");
  }
  if (!duplicates.empty()) {
    std::string list;
    for (const std::string& d : duplicates) list += (list.empty() ? "" : ", ") + d;
    Warn("POINT:LABELS has duplicate labels: " + list);
  }
  trial_.labels = std::move(labels);
}

void C3dDecoder::ReadDescriptionsAndManufacturer() {
  bool found = false;
  std::vector<std::string> descriptions =
      ContinuedStrings(params_, "POINT", "DESCRIPTIONS", &found);
  if (!descriptions.empty()) {
    descriptions.resize(num_points_);  // optional text: padded or cut without a warning
    trial_.descriptions = std::move(descriptions);
  }
  std::string manufacturer;
  for (const char* name : {"COMPANY", "SOFTWARE"}) {
    if (const C3dParameter* p = params_.Find("MANUFACTURER", name)) {
      const std::vector<std::string> s = p->Strings();
      if (!s.empty() && !s.front().empty()) {
        manufacturer += (manufacturer.empty() ? "" : " / ") + s.front();
      }
    }
  }
  trial_.manufacturer = manufacturer;
}

void C3dDecoder::CountFrames() {
  trial_.analog_samples_per_frame = header_.analog_per_frame;
  if (const C3dParameter* used = params_.Find("ANALOG", "USED")) {
    const auto channels = used->Number(0, true);
    if (channels && header_.analog_per_channel > 0 &&
        *channels * header_.analog_per_channel != header_.analog_per_frame) {
      Warn("ANALOG:USED (" + Number(*channels) + ") times header word 10 (" +
           std::to_string(header_.analog_per_channel) + ") is not header word 3 (" +
           std::to_string(header_.analog_per_frame) + "); skipped header word 3 analog samples per frame");
    }
  }

  // how many whole frames the file holds after the data start
  const std::size_t value_bytes = storage_ == C3dStorage::kFloat ? 4 : 2;
  frame_bytes_ = (4 * static_cast<std::size_t>(num_points_) + header_.analog_per_frame) * value_bytes;
  const std::size_t frame_bytes = frame_bytes_;
  const std::size_t data_bytes = bytes_.size() - data_offset_;
  std::uint64_t num_frames = declared_frames_;
  if (frame_bytes == 0) {
    if (declared_frames_ > 0) {
      Warn("the header declares no points and no analog samples; read no frames");
    }
    num_frames = 0;
  } else if (data_bytes / frame_bytes < declared_frames_) {
    const std::uint64_t present = data_bytes / frame_bytes;
    if (present == 0) {
      throw Fail("data section", "the file ends at byte " + std::to_string(bytes_.size()) +
                                     ", before the end of the first of the " +
                                     std::to_string(declared_frames_) + " frames declared (data from block " +
                                     std::to_string(data_start_block_) + ", " +
                                     std::to_string(frame_bytes) + " bytes per frame)");
    }
    Warn("data section: " + std::to_string(declared_frames_) + " frames are declared but the file (" +
         std::to_string(bytes_.size()) + " bytes) holds only " + std::to_string(present) +
         "; read those");
    num_frames = present;
  }
  num_frames_ = static_cast<std::size_t>(num_frames);
}

void C3dDecoder::ReadFrames() {

  // decode: per point X, Y, Z and the residual word. The residual word is a signed 16-bit
  // integer (stored as a float in float files: Vicon writes 65535.0 for -1); negative means not
  // seen. A point exactly at the origin is how some writers (Vicon Workstation) mark a gap.
  const double int_scale = std::fabs(scale_) * metres_per_unit_;
  const bool is_float = storage_ == C3dStorage::kFloat;
  const std::size_t value_bytes = is_float ? 4 : 2;
  const std::size_t frame_bytes = frame_bytes_;
  std::uint64_t not_finite = 0;
  std::uint64_t at_origin = 0;
  trial_.frames.assign(num_frames_, Eigen::Matrix3Xd(3, num_points_));
  for (std::size_t f = 0; f < trial_.frames.size(); ++f) {
    Eigen::Matrix3Xd& frame = trial_.frames[f];
    const std::uint8_t* p = bytes_.data() + data_offset_ + f * frame_bytes;
    for (int m = 0; m < num_points_; ++m, p += 4 * value_bytes) {
      bool seen = false;
      Eigen::Vector3d xyz;
      if (is_float) {
        seen = ResidualWordSeen(codec_.F32(p + 12));
        for (int k = 0; k < 3; ++k) xyz[k] = codec_.F32(p + 4 * k);
        if (seen && xyz.minCoeff() < kNdiMissingBelow) seen = false;  // NDI's BAD_FLOAT
        xyz *= metres_per_unit_;
      } else {
        seen = codec_.I16(p + 6) >= 0;
        for (int k = 0; k < 3; ++k) xyz[k] = codec_.I16(p + 2 * k) * int_scale;
      }
      if (seen && !xyz.allFinite()) {
        seen = false;
        ++not_finite;
      }
      if (seen && xyz.isZero(0.0)) {
        seen = false;
        ++at_origin;
      }
      frame.col(m) = seen ? xyz : Eigen::Vector3d::Constant(kMissing);
    }
  }
  if (not_finite > 0) {
    Warn("data section: " + std::to_string(not_finite) +
         " point samples with a valid residual had non-finite coordinates; read them as missing");
  }
  if (at_origin > 0) {
    Warn("data section: " + std::to_string(at_origin) +
         " point samples with a valid residual lay exactly at (0, 0, 0); read them as missing");
  }
}

std::vector<std::uint8_t> ReadWholeFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw CaptureFileError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CaptureFileError(path + ": cannot open: " + std::strerror(errno));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) throw CaptureFileError(path + ": read error");
  return bytes;
}

}  // namespace

MarkerTrial ReadC3dBuffer(std::span<const std::uint8_t> bytes, std::string source) {
  return C3dDecoder(bytes, std::move(source)).Decode();
}

MarkerTrial ReadC3d(const std::string& path) {
  const std::vector<std::uint8_t> bytes = ReadWholeFile(path);
  return ReadC3dBuffer(bytes, path);
}

}  // namespace mimic
