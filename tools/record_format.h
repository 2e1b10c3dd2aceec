#pragma once
/// The mimic recording format (files written by mimic-record, read by mimic-report): self-describing,
/// appendable, and readable after a crash of the recorder (there is no footer or index).
///
///   file    := header record*
///   header  := "MIMICREC" (8 bytes) | u32 version (1) | u32 reserved (0)
///   record  := u32 body_size | u32 crc32(body) | body            (body_size <= kMaxBodySize)
///   body    := u8 kind | fields of the kind
///     kind 1, session: i64 monotonic_ns | i64 realtime_ns | u32 domain | str transport | str host |
///                      str command
///     kind 2, channel: u16 channel | str topic | str type | str encoding | str idl
///     kind 3, sample:  u16 channel | i64 receive_ns | u32 size | payload[size]
///   str     := u32 length | bytes (UTF-8, no terminator)
///
/// All integers are little-endian. A session record starts every run of the recorder (a new file or
/// an --append); the channel records of that run follow it and declare, for each topic it records, a
/// channel id, the DDS topic and type names, the payload encoding and the IDL text of the type, so a
/// file can be decoded without this source tree. A sample record refers to the channel declared with
/// its id in the same session. receive_ns is the recorder's CLOCK_MONOTONIC when the sample was taken
/// (the messages carry their own stage stamps).
/// The payload is the sample exactly as Fast DDS serialises it: the 4-byte encapsulation header
/// (00 01 = CDR little-endian) followed by the XCDR1 body.
///
/// Each record is written with one write(2), so after a crash of the recorder every record is either
/// whole or the truncated last one. A reader stops at the first record that is truncated, too large or
/// fails its CRC, and reports how many bytes it ignored; an --append first cuts such a tail off.
///
/// Header-only (tools/*.cc are each an executable); no DDS.

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace mimic::tools::recording {

inline constexpr char kMagic[8] = {'M', 'I', 'M', 'I', 'C', 'R', 'E', 'C'};
inline constexpr uint32_t kVersion = 1;
inline constexpr size_t kHeaderSize = 16;
inline constexpr size_t kRecordPrefixSize = 8;          // body_size + crc32
inline constexpr uint32_t kMaxBodySize = 64u << 20;     // a larger size is garbage, not a record
/// The payload encoding every channel of this version declares.
inline constexpr const char* kCdrEncoding = "fastdds-serialized-payload: 4-byte encapsulation + XCDR1";

enum class RecordKind : uint8_t { kSession = 1, kChannel = 2, kSample = 3 };

/// A bad file: not a recording, an unsupported version, a failed write; the message names the file.
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of `data`.
inline uint32_t Crc32(std::span<const uint8_t> data, uint32_t crc = 0) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (uint8_t b : data) crc = table[(crc ^ b) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

/// One run of the recorder.
struct Session {
  int64_t monotonic_ns = 0;  ///< CLOCK_MONOTONIC when the run started
  int64_t realtime_ns = 0;   ///< CLOCK_REALTIME then (for people: the date of the run)
  uint32_t domain = 0;       ///< DDS domain recorded
  std::string transport;     ///< "shm" or "udp"
  std::string host;          ///< host name of the recorder
  std::string command;       ///< the recorder's command line
};

/// One recorded topic of a session.
struct Channel {
  uint16_t id = 0;
  std::string topic;     ///< DDS topic name, e.g. "mimic/joint_command"
  std::string type;      ///< DDS type name, e.g. "mimic_msgs::msg::JointCommand"
  std::string encoding;  ///< kCdrEncoding
  std::string idl;       ///< the IDL text of the type (its file and the files it includes)
};

/// One recorded sample; `payload` points into the reader's buffer until the next Next().
struct Sample {
  uint16_t channel = 0;
  int64_t receive_ns = 0;
  std::span<const uint8_t> payload;
};

namespace detail {

inline void PutU8(std::vector<uint8_t>& b, uint8_t v) { b.push_back(v); }
inline void PutU16(std::vector<uint8_t>& b, uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
inline void PutU32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
inline void PutI64(std::vector<uint8_t>& b, int64_t v) {
  const auto u = static_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(u >> (8 * i)));
}
inline void PutStr(std::vector<uint8_t>& b, std::string_view s) {
  PutU32(b, static_cast<uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}
inline uint32_t GetU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

/// Reads the fields of a body; every Get checks the bounds (a short body throws).
class BodyCursor {
 public:
  explicit BodyCursor(std::span<const uint8_t> body) : body_(body) {}
  uint8_t U8() { return *Take(1); }
  uint16_t U16() {
    const uint8_t* p = Take(2);
    return static_cast<uint16_t>(p[0] | p[1] << 8);
  }
  uint32_t U32() { return GetU32(Take(4)); }
  int64_t I64() {
    const uint8_t* p = Take(8);
    uint64_t u = 0;
    for (int i = 7; i >= 0; --i) u = u << 8 | p[i];
    return static_cast<int64_t>(u);
  }
  std::string Str() {
    const uint32_t n = U32();
    const uint8_t* p = Take(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  std::span<const uint8_t> Bytes(uint32_t n) { return {Take(n), n}; }
  bool done() const { return pos_ == body_.size(); }

 private:
  const uint8_t* Take(size_t n) {
    if (body_.size() - pos_ < n) throw std::out_of_range("record body too short");
    const uint8_t* p = body_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::span<const uint8_t> body_;
  size_t pos_ = 0;
};

inline std::vector<uint8_t> HeaderBytes() {
  std::vector<uint8_t> h(kMagic, kMagic + 8);
  PutU32(h, kVersion);
  PutU32(h, 0);
  return h;
}

}  // namespace detail

/// Where the valid records of a file end: the offset after the last whole, CRC-correct record.
struct ScanResult {
  uint64_t valid_end = 0;     ///< bytes of header and whole records
  uint64_t file_size = 0;
  uint64_t records = 0;       ///< whole records
  uint64_t ignored_bytes() const { return file_size - valid_end; }
};

/// Reads a recording record by record (streaming; memory is one record).
class RecordingReader {
 public:
  /// Opens `path` and checks the header. Throws RecordingError naming the file when it cannot be
  /// opened, is not a mimic recording, or has another version.
  explicit RecordingReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw RecordingError(path + ": cannot open the recording");
    in_.seekg(0, std::ios::end);
    file_size_ = static_cast<uint64_t>(in_.tellg());
    in_.seekg(0);
    uint8_t header[kHeaderSize];
    if (file_size_ < kHeaderSize || !in_.read(reinterpret_cast<char*>(header), kHeaderSize) ||
        std::memcmp(header, kMagic, 8) != 0) {
      throw RecordingError(path + ": not a mimic recording (no MIMICREC header)");
    }
    const uint32_t version = detail::GetU32(header + 8);
    if (version != kVersion) {
      throw RecordingError(path + ": recording format version " + std::to_string(version) + ", this reader knows " +
                           std::to_string(kVersion));
    }
    offset_ = kHeaderSize;
  }

  /// The next record's kind and body, or false at the end of the valid records (the end of the file,
  /// or a truncated or corrupt record: see ignored_bytes()).
  bool Next(RecordKind* kind, std::span<const uint8_t>* body) {
    if (stopped_) return false;
    uint8_t prefix[kRecordPrefixSize];
    if (file_size_ - offset_ < kRecordPrefixSize) return Stop();
    if (!in_.read(reinterpret_cast<char*>(prefix), kRecordPrefixSize)) return Stop();
    const uint32_t size = detail::GetU32(prefix);
    const uint32_t crc = detail::GetU32(prefix + 4);
    if (size == 0 || size > kMaxBodySize || file_size_ - offset_ - kRecordPrefixSize < size) return Stop();
    body_.resize(size);
    if (!in_.read(reinterpret_cast<char*>(body_.data()), size)) return Stop();
    if (Crc32(body_) != crc) return Stop();
    const auto k = static_cast<RecordKind>(body_[0]);
    if (k != RecordKind::kSession && k != RecordKind::kChannel && k != RecordKind::kSample) return Stop();
    offset_ += kRecordPrefixSize + size;
    ++records_;
    *kind = k;
    *body = body_;
    return true;
  }

  /// Decoders of a body returned by Next (throw std::out_of_range for a body too short for its kind).
  static Session DecodeSession(std::span<const uint8_t> body) {
    detail::BodyCursor c(body.subspan(1));
    Session s;
    s.monotonic_ns = c.I64();
    s.realtime_ns = c.I64();
    s.domain = c.U32();
    s.transport = c.Str();
    s.host = c.Str();
    s.command = c.Str();
    return s;
  }
  static Channel DecodeChannel(std::span<const uint8_t> body) {
    detail::BodyCursor c(body.subspan(1));
    Channel ch;
    ch.id = c.U16();
    ch.topic = c.Str();
    ch.type = c.Str();
    ch.encoding = c.Str();
    ch.idl = c.Str();
    return ch;
  }
  static Sample DecodeSample(std::span<const uint8_t> body) {
    detail::BodyCursor c(body.subspan(1));
    Sample s;
    s.channel = c.U16();
    s.receive_ns = c.I64();
    s.payload = c.Bytes(c.U32());
    return s;
  }

  const std::string& path() const { return path_; }
  uint64_t file_size() const { return file_size_; }
  /// Bytes of the valid records read so far, with the header.
  uint64_t offset() const { return offset_; }
  uint64_t records() const { return records_; }
  /// After Next returned false: bytes at the end that are not whole valid records (0 for a clean end).
  uint64_t ignored_bytes() const { return file_size_ - offset_; }

 private:
  bool Stop() {
    stopped_ = true;
    return false;
  }
  std::string path_;
  std::ifstream in_;
  uint64_t file_size_ = 0;
  uint64_t offset_ = 0;
  uint64_t records_ = 0;
  bool stopped_ = false;
  std::vector<uint8_t> body_;
};

/// Scans `path` to the end of its valid records (RecordingReader's rules).
inline ScanResult ScanRecording(const std::string& path) {
  RecordingReader reader(path);
  RecordKind kind;
  std::span<const uint8_t> body;
  while (reader.Next(&kind, &body)) {
  }
  return {reader.offset(), reader.file_size(), reader.records()};
}

/// Appends records to a recording. Thread-safe: each record is one write(2) under a mutex.
class RecordingWriter {
 public:
  /// Creates `path` (replacing a file there) or, with `append`, continues an existing recording after
  /// its last valid record (a truncated or corrupt tail left by a crash is cut off first; a missing
  /// file is created). Throws RecordingError naming the file.
  RecordingWriter(const std::string& path, bool append) : path_(path) {
    struct stat st;
    const bool exists = ::stat(path.c_str(), &st) == 0;
    if (append && exists) {
      const ScanResult scan = ScanRecording(path);  // throws for a file that is not a recording
      cut_bytes_ = scan.ignored_bytes();
      fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
      if (fd_ < 0) Fail("cannot open for appending");
      if (cut_bytes_ > 0 && ::ftruncate(fd_, static_cast<off_t>(scan.valid_end)) != 0) Fail("cannot cut the tail");
      if (::lseek(fd_, 0, SEEK_END) < 0) Fail("cannot seek");
      return;
    }
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) Fail("cannot create");
    const std::vector<uint8_t> header = detail::HeaderBytes();
    WriteAll(header);
  }
  ~RecordingWriter() {
    if (fd_ >= 0) ::close(fd_);
  }
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Bytes of a crashed run's partial record that the append cut off.
  uint64_t cut_bytes() const { return cut_bytes_; }
  const std::string& path() const { return path_; }

  void WriteSession(const Session& s) {
    std::vector<uint8_t> b;
    detail::PutU8(b, static_cast<uint8_t>(RecordKind::kSession));
    detail::PutI64(b, s.monotonic_ns);
    detail::PutI64(b, s.realtime_ns);
    detail::PutU32(b, s.domain);
    detail::PutStr(b, s.transport);
    detail::PutStr(b, s.host);
    detail::PutStr(b, s.command);
    WriteRecord(b);
  }
  void WriteChannel(const Channel& ch) {
    std::vector<uint8_t> b;
    detail::PutU8(b, static_cast<uint8_t>(RecordKind::kChannel));
    detail::PutU16(b, ch.id);
    detail::PutStr(b, ch.topic);
    detail::PutStr(b, ch.type);
    detail::PutStr(b, ch.encoding);
    detail::PutStr(b, ch.idl);
    WriteRecord(b);
  }
  /// One sample; the record is built in a buffer reused across calls (under the mutex).
  void WriteSample(uint16_t channel, int64_t receive_ns, std::span<const uint8_t> payload) {
    std::lock_guard<std::mutex> lock(mutex_);
    scratch_.clear();
    scratch_.resize(kRecordPrefixSize);
    detail::PutU8(scratch_, static_cast<uint8_t>(RecordKind::kSample));
    detail::PutU16(scratch_, channel);
    detail::PutI64(scratch_, receive_ns);
    detail::PutU32(scratch_, static_cast<uint32_t>(payload.size()));
    scratch_.insert(scratch_.end(), payload.begin(), payload.end());
    FinishAndWrite(scratch_);
  }
  /// Records and bytes written by this writer.
  uint64_t records_written() const { return records_; }
  uint64_t bytes_written() const { return bytes_; }
  /// Flushes the file to disk (fdatasync); the records are already in the kernel after each write.
  void Sync() { ::fdatasync(fd_); }

 private:
  void WriteRecord(const std::vector<uint8_t>& body) {
    std::lock_guard<std::mutex> lock(mutex_);
    scratch_.assign(kRecordPrefixSize, 0);
    scratch_.insert(scratch_.end(), body.begin(), body.end());
    FinishAndWrite(scratch_);
  }
  // fills the prefix of `record` (prefix placeholder + body) and writes it at once
  void FinishAndWrite(std::vector<uint8_t>& record) {
    const size_t size = record.size() - kRecordPrefixSize;
    if (size > kMaxBodySize) throw RecordingError(path_ + ": record of " + std::to_string(size) + " bytes is too large");
    const uint32_t crc = Crc32(std::span<const uint8_t>(record).subspan(kRecordPrefixSize));
    for (int i = 0; i < 4; ++i) record[i] = static_cast<uint8_t>(size >> (8 * i));
    for (int i = 0; i < 4; ++i) record[4 + i] = static_cast<uint8_t>(crc >> (8 * i));
    WriteAll(record);
    ++records_;
  }
  void WriteAll(std::span<const uint8_t> bytes) {
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) Fail("write failed");
      done += static_cast<size_t>(n);
    }
    bytes_ += bytes.size();
  }
  [[noreturn]] void Fail(const char* what) {
    const std::string reason = std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw RecordingError(path_ + ": " + what + " (" + reason + ")");
  }

  std::string path_;
  int fd_ = -1;
  std::mutex mutex_;
  std::vector<uint8_t> scratch_;
  uint64_t cut_bytes_ = 0;
  uint64_t records_ = 0;
  uint64_t bytes_ = 0;
};

}  // namespace mimic::tools::recording
