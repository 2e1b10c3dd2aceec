#pragma once
/// Helpers shared by the capture-file tests: synthetic trials, a builder for C3D files with
/// arbitrary (also wrong) headers and parameters, temporary paths and the shared data folder.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/capture/c3d_format.h"
#include "core/capture/c3d_parameters.h"
#include "core/capture/marker_trial.h"

namespace mimic::testing {

/// A trial of `num_markers` markers moving on smooth paths within +-2 m, with a few markers
/// missing now and then (about 5 %), deterministic for a seed.
inline MarkerTrial MakeTrial(int num_markers, int num_frames, int first_frame = 1,
                             double rate_hz = 120.0, unsigned seed = 1) {
  MarkerTrial trial;
  trial.source = "synthetic";
  trial.rate_hz = rate_hz;
  trial.first_frame = first_frame;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> centre(num_markers), amplitude(num_markers);
  for (int m = 0; m < num_markers; ++m) {
    std::string label = "M";
    label += std::to_string(m + 1);
    trial.labels.push_back(label);
    centre[m] = Eigen::Vector3d(u(rng), u(rng), 1.0 + 0.8 * u(rng));
    amplitude[m] = 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  }
  std::bernoulli_distribution missing(0.05);
  for (int f = 0; f < num_frames; ++f) {
    Eigen::Matrix3Xd frame(3, num_markers);
    const double t = f / rate_hz;
    for (int m = 0; m < num_markers; ++m) {
      const Eigen::Vector3d phase(std::sin(t + m), std::cos(1.3 * t + m), std::sin(0.7 * t - m));
      frame.col(m) = missing(rng) ? Eigen::Vector3d::Constant(kMissing)
                                  : Eigen::Vector3d(centre[m] + amplitude[m].cwiseProduct(phase));
    }
    trial.frames.push_back(frame);
  }
  return trial;
}

/// A path in the test's temporary folder (created; the file is not).
inline std::string TempPath(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("mimic_capture_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/// One point sample as stored: coordinates in file units, and the residual word.
struct RawPoint {
  double x = 0, y = 0, z = 0;
  double residual = 0;
};

/// A C3D file assembled field by field, so tests can state any header and parameter section.
struct RawC3d {
  C3dProcessor processor = C3dProcessor::kIntel;
  C3dStorage storage = C3dStorage::kFloat;
  int parameter_block = 2;           ///< header byte 1
  std::uint16_t num_points = 0;      ///< header word 2
  std::uint16_t analog_per_frame = 0;  ///< header word 3
  std::uint16_t first_frame = 1;     ///< header word 4
  std::uint16_t last_frame = 0;      ///< header word 5
  float scale = -0.1f;               ///< header words 7-8 (sign must match `storage`)
  /// Header word 9; default: the block where the data are put (right after the parameters).
  std::optional<std::uint16_t> data_start;
  float rate = 100.0f;               ///< header words 11-12
  std::vector<std::uint8_t> parameters;  ///< a whole parameter section (C3dParameterWriter)
  std::vector<std::uint8_t> data;        ///< the data section, from AddFrame

  /// Appends one frame: points (file units) then `analog` analog values (each = 1000 + index).
  void AddFrame(const std::vector<RawPoint>& points, int analog = 0) {
    const C3dCodec codec{processor};
    const auto put = [&](double v) {
      std::uint8_t b[4];
      if (storage == C3dStorage::kFloat) {
        codec.PutF32(static_cast<float>(v), b);
        data.insert(data.end(), b, b + 4);
      } else {
        codec.PutI16(static_cast<std::int16_t>(v), b);
        data.insert(data.end(), b, b + 2);
      }
    };
    for (const RawPoint& p : points) {
      if (storage == C3dStorage::kFloat) {
        put(p.x), put(p.y), put(p.z);
      } else {
        put(std::round(p.x / scale)), put(std::round(p.y / scale)), put(std::round(p.z / scale));
      }
      put(p.residual);
    }
    for (int a = 0; a < analog; ++a) put(1000 + a);
  }

  std::vector<std::uint8_t> Bytes() const {
    const C3dCodec codec{processor};
    std::vector<std::uint8_t> out(kC3dBlockBytes, 0);
    out[0] = static_cast<std::uint8_t>(parameter_block);
    out[1] = kC3dHeaderKey;
    codec.PutU16(num_points, &out[2]);
    codec.PutU16(analog_per_frame, &out[4]);
    codec.PutU16(first_frame, &out[6]);
    codec.PutU16(last_frame, &out[8]);
    codec.PutF32(scale, &out[12]);
    const std::size_t parameter_offset = (parameter_block - 1) * kC3dBlockBytes;
    const std::size_t parameter_blocks = (parameters.size() + kC3dBlockBytes - 1) / kC3dBlockBytes;
    const auto actual_start = static_cast<std::uint16_t>(parameter_block + parameter_blocks);
    codec.PutU16(data_start.value_or(actual_start), &out[16]);
    codec.PutF32(rate, &out[20]);
    out.resize(std::max(out.size(), parameter_offset), 0xFF);  // blocks before the parameters
    out.insert(out.end(), parameters.begin(), parameters.end());
    out.resize((actual_start - 1) * kC3dBlockBytes, 0);
    out.insert(out.end(), data.begin(), data.end());
    return out;
  }
};

/// Parameters of a usual file: POINT USED, SCALE, RATE, FRAMES, UNITS "mm", LABELS P1..Pn.
inline C3dParameterWriter UsualParameters(C3dProcessor processor, int num_points, int num_frames,
                                          float scale, float rate) {
  C3dParameterWriter w(processor);
  w.AddGroup(1, "POINT");
  w.AddInt16(1, "USED", {static_cast<std::uint16_t>(num_points)});
  w.AddFloat(1, "SCALE", {scale});
  w.AddFloat(1, "RATE", {rate});
  w.AddInt16(1, "FRAMES", {static_cast<std::uint16_t>(num_frames)});
  w.AddString(1, "UNITS", "mm");
  std::vector<std::string> labels;
  for (int i = 0; i < num_points; ++i) {
    std::string label = "P";
    label += std::to_string(i + 1);
    labels.push_back(label);
  }
  w.AddStrings(1, "LABELS", labels);
  return w;
}

/// The shared folder of real recordings ($MIMIC_DATA_DIR, else MIMIC_SHARED_DATA_DIR) + "/mocap",
/// or nothing when it does not exist.
inline std::optional<std::filesystem::path> MocapDir() {
  const char* env = std::getenv("MIMIC_DATA_DIR");
  const std::filesystem::path root = env != nullptr && *env != '\0' ? env : MIMIC_SHARED_DATA_DIR;
  const std::filesystem::path mocap = root / "mocap";
  if (std::filesystem::is_directory(mocap)) return mocap;
  return std::nullopt;
}

/// Whether any warning contains `text`.
inline bool HasWarning(const MarkerTrial& trial, const std::string& text) {
  for (const std::string& w : trial.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

/// The warnings joined, for failure messages.
inline std::string Warnings(const MarkerTrial& trial) {
  std::string all;
  for (const std::string& w : trial.warnings) all += "\n  " + w;
  return all;
}

}  // namespace mimic::testing
