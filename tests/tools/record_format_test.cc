// The recording format (tools/record_format.h): records round-trip; a file cut at any byte reads up to
// its last whole record; a corrupt record ends the valid part; appending after a crash cuts the
// partial record first; and a real message survives the CDR codec byte for byte.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tools/record_format.h"
#include "tools/record_topics.h"

namespace mimic::tools::recording {
namespace {

class RecordFormatTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("mimic_record_format_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "run.mrec").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // a session, two channels and `n` samples of different sizes
  void WriteRun(RecordingWriter& w, int n, uint16_t first_channel = 0) {
    w.WriteSession({123, 456, 7, "shm", "host", "mimic-record --out x"});
    w.WriteChannel({first_channel, "mimic/markers", "mimic_msgs::msg::MarkerFrame", kCdrEncoding, "idl text"});
    w.WriteChannel({static_cast<uint16_t>(first_channel + 1), "mimic/latency", "mimic_msgs::msg::LatencyRecord",
                    kCdrEncoding, ""});
    for (int i = 0; i < n; ++i) {
      std::vector<uint8_t> payload(static_cast<size_t>(10 + 37 * i), static_cast<uint8_t>(i));
      w.WriteSample(static_cast<uint16_t>(first_channel + i % 2), 1000 + i, payload);
    }
  }

  struct Counts {
    int sessions = 0, channels = 0, samples = 0;
  };
  static Counts ReadAll(const std::string& path, uint64_t* ignored = nullptr) {
    RecordingReader r(path);
    Counts c;
    RecordKind kind;
    std::span<const uint8_t> body;
    while (r.Next(&kind, &body)) {
      if (kind == RecordKind::kSession) ++c.sessions;
      if (kind == RecordKind::kChannel) ++c.channels;
      if (kind == RecordKind::kSample) ++c.samples;
    }
    if (ignored) *ignored = r.ignored_bytes();
    return c;
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(RecordFormatTest, RecordsRoundTrip) {
  {
    RecordingWriter w(path_, false);
    WriteRun(w, 5);
  }
  RecordingReader r(path_);
  RecordKind kind;
  std::span<const uint8_t> body;
  ASSERT_TRUE(r.Next(&kind, &body));
  ASSERT_EQ(kind, RecordKind::kSession);
  const Session s = RecordingReader::DecodeSession(body);
  EXPECT_EQ(s.monotonic_ns, 123);
  EXPECT_EQ(s.realtime_ns, 456);
  EXPECT_EQ(s.domain, 7u);
  EXPECT_EQ(s.transport, "shm");
  EXPECT_EQ(s.command, "mimic-record --out x");
  ASSERT_TRUE(r.Next(&kind, &body));
  const Channel ch = RecordingReader::DecodeChannel(body);
  EXPECT_EQ(ch.topic, "mimic/markers");
  EXPECT_EQ(ch.type, "mimic_msgs::msg::MarkerFrame");
  EXPECT_EQ(ch.idl, "idl text");
  ASSERT_TRUE(r.Next(&kind, &body));
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(r.Next(&kind, &body));
    ASSERT_EQ(kind, RecordKind::kSample);
    const Sample sample = RecordingReader::DecodeSample(body);
    EXPECT_EQ(sample.channel, i % 2);
    EXPECT_EQ(sample.receive_ns, 1000 + i);
    ASSERT_EQ(sample.payload.size(), static_cast<size_t>(10 + 37 * i));
    EXPECT_EQ(sample.payload[3], static_cast<uint8_t>(i));
  }
  EXPECT_FALSE(r.Next(&kind, &body));
  EXPECT_EQ(r.ignored_bytes(), 0u);
}

TEST_F(RecordFormatTest, AFileCutAnywhereReadsUpToItsLastWholeRecord) {
  {
    RecordingWriter w(path_, false);
    WriteRun(w, 6);
  }
  // the offsets where whole records end
  std::vector<uint64_t> ends;
  {
    RecordingReader r(path_);
    RecordKind kind;
    std::span<const uint8_t> body;
    ends.push_back(r.offset());
    while (r.Next(&kind, &body)) ends.push_back(r.offset());
  }
  const auto size = std::filesystem::file_size(path_);
  ASSERT_EQ(ends.back(), size);
  const std::string cut = (dir_ / "cut.mrec").string();
  for (uint64_t n = kHeaderSize; n <= size; ++n) {
    std::filesystem::copy_file(path_, cut, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(cut, n);
    const auto whole = static_cast<int>(std::upper_bound(ends.begin(), ends.end(), n) - ends.begin()) - 1;
    uint64_t ignored = 0;
    const Counts c = ReadAll(cut, &ignored);
    ASSERT_EQ(c.sessions + c.channels + c.samples, whole) << "cut at " << n;
    ASSERT_EQ(ignored, n - ends[static_cast<size_t>(whole)]) << "cut at " << n;
  }
}

TEST_F(RecordFormatTest, ACorruptRecordEndsTheValidPart) {
  {
    RecordingWriter w(path_, false);
    WriteRun(w, 4);
  }
  // flip one byte inside the third sample's payload
  std::vector<uint64_t> ends;
  {
    RecordingReader r(path_);
    RecordKind kind;
    std::span<const uint8_t> body;
    while (r.Next(&kind, &body)) ends.push_back(r.offset());
  }
  {
    std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(ends[4] + kRecordPrefixSize + 20));
    f.put('\x5a');
  }
  const Counts c = ReadAll(path_);
  EXPECT_EQ(c.samples, 2);
}

TEST_F(RecordFormatTest, AppendingAfterACrashCutsThePartialRecordAndAddsASession) {
  {
    RecordingWriter w(path_, false);
    WriteRun(w, 3);
  }
  const auto whole = std::filesystem::file_size(path_);
  // the recorder died in the middle of a record: its prefix and part of the body are there
  {
    std::ofstream f(path_, std::ios::app | std::ios::binary);
    const uint8_t partial[] = {200, 0, 0, 0, 1, 2, 3, 4, 3, 0, 0, 9, 9};
    f.write(reinterpret_cast<const char*>(partial), sizeof(partial));
  }
  uint64_t ignored = 0;
  ReadAll(path_, &ignored);
  EXPECT_EQ(ignored, 13u);
  {
    RecordingWriter w(path_, true);
    EXPECT_EQ(w.cut_bytes(), 13u);
    WriteRun(w, 2, 0);
  }
  EXPECT_GT(std::filesystem::file_size(path_), whole);
  const Counts c = ReadAll(path_, &ignored);
  EXPECT_EQ(ignored, 0u);
  EXPECT_EQ(c.sessions, 2);
  EXPECT_EQ(c.channels, 4);
  EXPECT_EQ(c.samples, 5);
}

TEST_F(RecordFormatTest, ForeignFilesAreRefusedNamingTheFile) {
  {
    std::ofstream f(path_);
    f << "not a recording at all";
  }
  try {
    RecordingReader r(path_);
    FAIL() << "no error";
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos);
  }
  EXPECT_THROW(RecordingWriter(path_, true), RecordingError);  // not appended to either
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc32({reinterpret_cast<const uint8_t*>(check.data()), check.size()}), 0xCBF43926u);
}

TEST(CdrCodec, AMessageSurvivesSerialisationExactly) {
  CdrCodec<nodes::JointCommandTopic> codec;
  EXPECT_EQ(codec.type_name(), "mimic_msgs::msg::JointCommand");
  mimic_msgs::msg::JointCommand c;
  c.seq(42);
  c.stamps().capture_ns(123456789);
  c.num_joints(30);
  for (int j = 0; j < 30; ++j) c.position()[j] = 0.1 * j - 1.0 / 3.0;
  c.saturated(0x80000001u);
  const std::span<const uint8_t> bytes = codec.Serialize(c);
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes[0], 0x00);  // CDR little-endian encapsulation
  EXPECT_EQ(bytes[1], 0x01);
  const std::vector<uint8_t> copy(bytes.begin(), bytes.end());
  mimic_msgs::msg::JointCommand back;
  ASSERT_TRUE(codec.Deserialize(copy, back));
  EXPECT_TRUE(back == c);
  // a truncated payload is refused, not read past its end
  EXPECT_FALSE(codec.Deserialize(std::span<const uint8_t>(copy).first(copy.size() / 2), back));
}

}  // namespace
}  // namespace mimic::tools::recording
