#include "core/capture/c3d_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>

#include "core/capture/c3d_parameters.h"

namespace mimic {
namespace {

constexpr double kMmPerMetre = 1000.0;
/// The C3D manual's integer scale: the largest coordinate maps to about 32000 steps.
constexpr double kInt16Steps = 32000.0;
/// The scale used when no marker is ever seen, mm.
constexpr double kDefaultScaleMm = 0.1;
/// A dimension of a parameter is one unsigned byte.
constexpr std::size_t kMaxDimension = 255;
constexpr std::uint32_t kHeaderFrameLimit = 65535;
/// Data bytes per parameter record, below the 32767 a record may span.
constexpr std::size_t kMaxRecordData = 32000;

/// Group numbers of the written parameter section.
enum Group : int { kPoint = 1, kAnalog = 2, kTrial = 3, kManufacturer = 4 };

/// LABELS, LABELS2, ...: at most 255 strings per parameter, and few enough that a record stays
/// under the 32767 bytes its 16-bit offset can span.
void ChunkedStrings(C3dParameterWriter& w, int group, const std::string& base,
                    const std::vector<std::string>& strings) {
  std::size_t length = 1;
  for (const std::string& s : strings) length = std::max(length, s.size());
  const std::size_t per_chunk = std::min(kMaxDimension, kMaxRecordData / length);
  for (std::size_t start = 0, k = 1; start < strings.size(); start += per_chunk, ++k) {
    const std::size_t end = std::min(strings.size(), start + per_chunk);
    w.AddStrings(group, k == 1 ? base : base + std::to_string(k),
                 std::vector<std::string>(strings.begin() + static_cast<std::ptrdiff_t>(start),
                                          strings.begin() + static_cast<std::ptrdiff_t>(end)));
  }
}

std::vector<std::uint16_t> Wide(std::uint32_t value) {
  return {static_cast<std::uint16_t>(value & 0xFFFFu), static_cast<std::uint16_t>(value >> 16)};
}

}  // namespace

std::vector<std::uint8_t> EncodeC3d(const MarkerTrial& trial, const C3dWriteOptions& options) {
  const auto fail = [&](const std::string& problem) {
    return CaptureFileError((trial.source.empty() ? std::string("trial") : trial.source) +
                            ": cannot write as C3D: " + problem);
  };

  // validate what the format can hold
  const std::size_t num_points = trial.labels.size();
  const std::size_t num_frames = trial.frames.size();
  if (num_points > 65535) throw fail(std::to_string(num_points) + " markers; C3D holds at most 65535");
  if (!std::isfinite(trial.rate_hz) || trial.rate_hz <= 0) {
    throw fail("rate_hz is " + std::to_string(trial.rate_hz) + "; it must be finite and positive");
  }
  if (trial.first_frame < 0) throw fail("first_frame is negative");
  const std::uint64_t last_frame =
      static_cast<std::uint64_t>(trial.first_frame) + (num_frames == 0 ? 0 : num_frames - 1);
  if (last_frame > std::numeric_limits<std::uint32_t>::max()) {
    throw fail("the last frame number does not fit in 32 bits");
  }
  for (std::size_t f = 0; f < num_frames; ++f) {
    if (trial.frames[f].cols() != static_cast<Eigen::Index>(num_points)) {
      throw fail("frame " + std::to_string(f) + " has " + std::to_string(trial.frames[f].cols()) +
                 " columns for " + std::to_string(num_points) + " labels");
    }
  }
  for (const auto* strings : {&trial.labels, &trial.descriptions}) {
    for (const std::string& s : *strings) {
      if (s.size() > kMaxDimension) throw fail("'" + s.substr(0, 20) + "...' is longer than 255 characters");
    }
  }
  if (!std::isfinite(options.scale_mm) || options.scale_mm < 0) {
    throw fail("scale_mm is " + std::to_string(options.scale_mm) + "; it must be finite and >= 0");
  }

  // the integer scale: given, or the largest coordinate over 32000 steps
  double max_abs_mm = 0.0;
  for (const Eigen::Matrix3Xd& frame : trial.frames) {
    for (Eigen::Index m = 0; m < frame.cols(); ++m) {
      if (frame.col(m).allFinite()) {
        max_abs_mm = std::max(max_abs_mm, frame.col(m).cwiseAbs().maxCoeff() * kMmPerMetre);
      }
    }
  }
  if (max_abs_mm > std::numeric_limits<float>::max()) throw fail("a coordinate is beyond the float range");
  double scale_mm = options.scale_mm;
  if (scale_mm == 0.0) scale_mm = max_abs_mm > 0 ? max_abs_mm / kInt16Steps : kDefaultScaleMm;
  const bool is_float = options.storage == C3dStorage::kFloat;
  const float stored_scale = static_cast<float>(is_float ? -scale_mm : scale_mm);
  if (stored_scale == 0.0f) throw fail("scale_mm is too small to store as a float");
  scale_mm = std::fabs(static_cast<double>(stored_scale));  // quantise with what readers will use

  // parameter section
  const C3dCodec codec{options.processor};
  const std::uint32_t first = static_cast<std::uint32_t>(trial.first_frame);
  const auto frames16 = static_cast<std::uint16_t>(std::min<std::size_t>(num_frames, kHeaderFrameLimit));
  const auto build = [&](std::uint16_t data_start) {
    C3dParameterWriter w(options.processor);
    w.AddGroup(kPoint, "POINT", "3-D point parameters");
    w.AddGroup(kAnalog, "ANALOG", "Analog data parameters");
    w.AddGroup(kTrial, "TRIAL", "Trial frame range");
    w.AddGroup(kManufacturer, "MANUFACTURER", "Software that wrote the file");
    w.AddInt16(kPoint, "USED", {static_cast<std::uint16_t>(num_points)});
    w.AddFloat(kPoint, "SCALE", {stored_scale});
    w.AddFloat(kPoint, "RATE", {static_cast<float>(trial.rate_hz)});
    w.AddInt16(kPoint, "DATA_START", {data_start});
    w.AddInt16(kPoint, "FRAMES", {frames16});
    if (num_frames > kHeaderFrameLimit) {
      w.AddFloat(kPoint, "LONG_FRAMES", {static_cast<float>(num_frames)});
    }
    w.AddString(kPoint, "UNITS", "mm");
    ChunkedStrings(w, kPoint, "LABELS", trial.labels);
    if (!trial.descriptions.empty()) {
      std::vector<std::string> descriptions = trial.descriptions;
      descriptions.resize(num_points);
      ChunkedStrings(w, kPoint, "DESCRIPTIONS", descriptions);
    }
    w.AddInt16(kAnalog, "USED", {0});
    w.AddFloat(kAnalog, "RATE", {static_cast<float>(trial.rate_hz)});
    w.AddInt16(kTrial, "ACTUAL_START_FIELD", Wide(first), {2});
    w.AddInt16(kTrial, "ACTUAL_END_FIELD", Wide(static_cast<std::uint32_t>(last_frame)), {2});
    w.AddString(kManufacturer, "COMPANY", "mimic");
    w.AddString(kManufacturer, "SOFTWARE", "mimic WriteC3d");
    return w;
  };
  const std::size_t parameter_blocks = build(0).Blocks();
  if (2 + parameter_blocks > 65535) throw fail("the parameter section is too large");
  const auto data_start = static_cast<std::uint16_t>(2 + parameter_blocks);
  const std::vector<std::uint8_t> parameters = build(data_start).Finish();

  // header block
  std::vector<std::uint8_t> out(kC3dBlockBytes, 0);
  out[0] = 2;
  out[1] = kC3dHeaderKey;
  codec.PutU16(static_cast<std::uint16_t>(num_points), &out[2]);
  codec.PutU16(0, &out[4]);  // analog samples per frame
  codec.PutU16(static_cast<std::uint16_t>(std::min(first, kHeaderFrameLimit)), &out[6]);
  codec.PutU16(static_cast<std::uint16_t>(std::min<std::uint64_t>(last_frame, kHeaderFrameLimit)),
               &out[8]);
  codec.PutF32(stored_scale, &out[12]);
  codec.PutU16(data_start, &out[16]);
  codec.PutF32(static_cast<float>(trial.rate_hz), &out[20]);
  out.insert(out.end(), parameters.begin(), parameters.end());

  // data: per frame, per point X, Y, Z (mm) and the residual word
  const std::size_t value_bytes = is_float ? 4 : 2;
  const std::size_t data_offset = out.size();
  out.resize(data_offset + num_frames * num_points * 4 * value_bytes, 0);
  std::uint8_t* p = out.data() + data_offset;
  for (std::size_t f = 0; f < num_frames; ++f) {
    const Eigen::Matrix3Xd& frame = trial.frames[f];
    for (std::size_t m = 0; m < num_points; ++m, p += 4 * value_bytes) {
      const Eigen::Vector3d xyz = frame.col(static_cast<Eigen::Index>(m)) * kMmPerMetre;
      const bool seen = xyz.allFinite();
      if (is_float) {
        for (int k = 0; k < 3; ++k) codec.PutF32(seen ? static_cast<float>(xyz[k]) : 0.0f, p + 4 * k);
        codec.PutF32(seen ? 0.0f : -1.0f, p + 12);
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        const double steps = seen ? std::round(xyz[k] / scale_mm) : 0.0;
        if (std::fabs(steps) > 32767) {
          throw fail("marker " + trial.labels[m] + " in frame " + std::to_string(f) + " (" +
                     std::to_string(xyz[k]) + " mm) does not fit in 16 bits at scale " +
                     std::to_string(scale_mm) + " mm");
        }
        codec.PutI16(static_cast<std::int16_t>(steps), p + 2 * k);
      }
      codec.PutI16(seen ? 0 : -1, p + 6);
    }
  }
  out.resize((out.size() + kC3dBlockBytes - 1) / kC3dBlockBytes * kC3dBlockBytes, 0);
  return out;
}

void WriteC3d(const MarkerTrial& trial, const std::string& path, const C3dWriteOptions& options) {
  const std::vector<std::uint8_t> bytes = EncodeC3d(trial, options);

  // a new file beside the target (same file system, so the rename is atomic)
  static std::atomic<unsigned> counter{0};
  const std::string temp = path + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter.fetch_add(1));
  const auto fail = [&](const std::string& what) {
    const std::string reason = std::strerror(errno);
    ::unlink(temp.c_str());
    return CaptureFileError(path + ": cannot write: " + what + ": " + reason);
  };
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw CaptureFileError(path + ": cannot write: cannot create " + temp + ": " + std::strerror(errno));
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n == 0 ? EIO : errno;
      ::close(fd);
      errno = error;
      throw fail("write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    errno = error;
    throw fail("fsync");
  }
  if (::close(fd) != 0) throw fail("close");
  if (::rename(temp.c_str(), path.c_str()) != 0) throw fail("rename");
}

}  // namespace mimic
