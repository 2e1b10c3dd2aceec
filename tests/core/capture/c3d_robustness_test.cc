// Truncated and corrupted C3D files give an error or a warning, never a crash, never a read out of
// bounds (run this under AddressSanitizer: tools/mimic asan), never an exception other than
// CaptureFileError, and never a trial whose shape is inconsistent.

#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/capture/c3d_reader.h"
#include "core/capture/c3d_writer.h"
#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

constexpr int kByteFlipFiles = 4000;
constexpr unsigned kSeed = 20240607;

struct Outcomes {
  int read = 0;
  int read_with_warnings = 0;
  int errors = 0;
};

/// Reads `bytes`; a CaptureFileError is fine (its message must name the source), any other
/// exception fails the test, and a trial read must be consistent. Returns the trial if read.
std::optional<MarkerTrial> ReadChecked(const std::vector<std::uint8_t>& bytes, const std::string& name,
                                       Outcomes& outcomes) {
  try {
    MarkerTrial t = ReadC3dBuffer(bytes, name);
    ++outcomes.read;
    if (!t.warnings.empty()) ++outcomes.read_with_warnings;
    EXPECT_TRUE(std::isfinite(t.rate_hz) && t.rate_hz > 0) << name;
    EXPECT_TRUE(t.descriptions.empty() || t.descriptions.size() == t.labels.size()) << name;
    for (const Eigen::Matrix3Xd& frame : t.frames) {
      EXPECT_EQ(frame.cols(), t.num_markers()) << name;
      for (int m = 0; m < frame.cols(); ++m) {
        const bool finite = frame.col(m).allFinite();
        const bool missing = frame.col(m).array().isNaN().all();
        EXPECT_TRUE(finite || missing) << name << ": marker " << m << " is partly NaN or infinite";
      }
    }
    return t;
  } catch (const CaptureFileError& e) {
    ++outcomes.errors;
    EXPECT_EQ(std::string(e.what()).rfind(name + ": ", 0), 0u) << e.what();
  }
  return std::nullopt;
}

struct Written {
  std::string name;
  std::vector<std::uint8_t> bytes;
  std::size_t data_offset = 0;
  std::size_t frame_bytes = 0;
  int frames = 0;
};

/// One generated file per processor type and storage.
std::vector<Written> GeneratedFiles() {
  std::vector<Written> files;
  const MarkerTrial trial = testing::MakeTrial(23, 64, 5, 100.0, 3);
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (C3dStorage storage : {C3dStorage::kFloat, C3dStorage::kInt16}) {
      Written w;
      w.name = "generated_" + ProcessorName(processor) + "_" + StorageName(storage) + ".c3d";
      w.bytes = EncodeC3d(trial, {.processor = processor, .storage = storage});
      const C3dCodec codec{processor};
      w.data_offset = (codec.U16(&w.bytes[16]) - 1) * kC3dBlockBytes;
      w.frame_bytes = 23 * 4 * (storage == C3dStorage::kFloat ? 4 : 2);
      w.frames = trial.num_frames();
      files.push_back(std::move(w));
    }
  }
  return files;
}

TEST(C3dRobustness, CutAtEveryBlockBoundary) {
  Outcomes outcomes;
  for (const Written& file : GeneratedFiles()) {
    for (std::size_t cut = 0; cut <= file.bytes.size(); cut += kC3dBlockBytes) {
      for (std::size_t size : {cut, cut > 0 ? cut - 1 : 0, cut + 1}) {
        if (size > file.bytes.size()) continue;
        const std::vector<std::uint8_t> bytes(file.bytes.begin(), file.bytes.begin() + static_cast<std::ptrdiff_t>(size));
        const std::string name = file.name + "@" + std::to_string(size);
        const std::optional<MarkerTrial> t = ReadChecked(bytes, name, outcomes);
        // past the parameters: exactly the whole frames present, with a warning when short
        const std::size_t whole = size >= file.data_offset ? (size - file.data_offset) / file.frame_bytes : 0;
        if (whole >= 1) {
          ASSERT_TRUE(t.has_value()) << name;
          const int expected = std::min<int>(static_cast<int>(whole), file.frames);
          EXPECT_EQ(t->num_frames(), expected) << name;
          EXPECT_EQ(!t->warnings.empty(), expected < file.frames) << name << testing::Warnings(*t);
        } else {
          EXPECT_FALSE(t.has_value()) << name << ": no whole frame, yet read";
        }
      }
    }
  }
  EXPECT_GT(outcomes.errors, 0);
  EXPECT_GT(outcomes.read_with_warnings, 0);
}

TEST(C3dRobustness, SeededRandomByteFlips) {
  const std::vector<Written> files = GeneratedFiles();
  std::mt19937 rng(kSeed);
  Outcomes outcomes;
  for (int i = 0; i < kByteFlipFiles; ++i) {
    const Written& file = files[i % files.size()];
    std::vector<std::uint8_t> bytes = file.bytes;
    // 1-8 flips, most of them where the structure is (header and parameters)
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) {
      const std::size_t region = (rng() % 4 == 0) ? bytes.size() : file.data_offset;
      const std::size_t at = rng() % region;
      if (rng() % 2 == 0) {
        bytes[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      } else {
        bytes[at] = static_cast<std::uint8_t>(rng());
      }
    }
    ReadChecked(bytes, file.name + "#" + std::to_string(i), outcomes);
  }
  RecordProperty("read", outcomes.read);
  RecordProperty("errors", outcomes.errors);
  EXPECT_EQ(outcomes.read + outcomes.errors, kByteFlipFiles);
  EXPECT_GT(outcomes.read, kByteFlipFiles / 10);
  EXPECT_GT(outcomes.errors, kByteFlipFiles / 100);
}

TEST(C3dRobustness, RealFilesCutAndFlipped) {
  const std::optional<std::filesystem::path> mocap = testing::MocapDir();
  if (!mocap) GTEST_SKIP() << "no shared mocap folder (set MIMIC_DATA_DIR): real files not tested";
  std::mt19937 rng(kSeed + 1);
  Outcomes outcomes;
  for (const char* relative : {"c3d_org/sample01/Eb015vr.c3d", "c3d_org/sample02/sgi_int.c3d",
                               "btk/parameterOverflow.c3d", "c3d_org/sample18/bad_parameter_section.c3d",
                               "c3d_org/sample20/phasespace_sample.c3d", "optotrak_ezc3d/Optotrak.c3d"}) {
    const std::filesystem::path path = *mocap / relative;
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path;
    const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t cut = 0; cut < file.size(); cut += kC3dBlockBytes) {
      ReadChecked(std::vector<std::uint8_t>(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(cut)),
                  std::string(relative) + "@" + std::to_string(cut), outcomes);
    }
    for (int i = 0; i < 200; ++i) {
      std::vector<std::uint8_t> bytes = file;
      for (int k = 0; k < 4; ++k) bytes[rng() % std::min<std::size_t>(bytes.size(), 16 * kC3dBlockBytes)] = static_cast<std::uint8_t>(rng());
      ReadChecked(bytes, std::string(relative) + "#" + std::to_string(i), outcomes);
    }
  }
  EXPECT_GT(outcomes.read, 0);
  EXPECT_GT(outcomes.errors, 0);
}

}  // namespace
}  // namespace mimic
