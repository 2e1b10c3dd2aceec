// mimic-record: records mimic topics into one file (tools/record_format.h) until SIGINT/SIGTERM or
// --duration. The file is readable at any moment, also after the recorder was killed; --append adds a
// new session to an existing recording.
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include <unistd.h>

#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/flags.h"
#include "nodes/observer_reader.h"
#include "nodes/participant.h"
#include "nodes/stop_signal.h"
#include "tools/record_format.h"
#include "tools/record_topics.h"
#include "core/resources/resource_path.h"

namespace mn = mimic::nodes;
namespace mt = mimic::tools;
namespace rec = mimic::tools::recording;

namespace {

/// The recorder's configuration; Validate() names the field of a bad value.
struct RecordConfig {
  std::string out;                 ///< recording file
  std::string topics = "all";      ///< comma-separated short names (record_topics.h), or "all"
  bool append = false;             ///< add a session to an existing recording instead of replacing it
  double duration = 0.0;           ///< s; 0: until SIGINT/SIGTERM
  double status_period = 1.0;      ///< s between status lines; 0: none
  mn::ParticipantOptions dds;

  /// The selected short names; throws std::invalid_argument naming --topics for an unknown one.
  std::set<std::string> SelectedTopics() const {
    std::set<std::string> known, chosen;
    mt::ForEachTopic([&](auto, std::string_view name, std::string_view) { known.emplace(name); });
    if (topics == "all") return known;
    std::stringstream list(topics);
    for (std::string name; std::getline(list, name, ',');) {
      if (name.empty()) continue;
      if (!known.count(name)) {
        throw std::invalid_argument("--topics: unknown topic '" + name + "', expected some of " +
                                    mt::TopicShortNames() + " or all");
      }
      chosen.insert(name);
    }
    if (chosen.empty()) throw std::invalid_argument("--topics: no topic given");
    return chosen;
  }
  void Validate() const {
    if (out.empty()) throw std::invalid_argument("--out: the recording file is required");
    SelectedTopics();
  }
};

/// One recorded topic: a reader whose handler serialises each sample into the file.
class Channel {
 public:
  virtual ~Channel() = default;
  virtual const std::string& name() const = 0;
  virtual uint64_t recorded() const = 0;
  virtual int writers() const = 0;
};

template <class T>
class TopicChannel : public Channel {
 public:
  TopicChannel(mn::Participant& participant, rec::RecordingWriter& file, uint16_t id, std::string name)
      : name_(std::move(name)),
        reader_(participant, [this, &file, id](const typename T::Msg& msg, int64_t receive_ns) {
          // runs on the reader's Fast DDS thread, one sample at a time: the codec is not shared
          const std::span<const uint8_t> bytes = codec_.Serialize(msg);
          if (bytes.empty()) return;
          file.WriteSample(id, receive_ns, bytes);
          recorded_.fetch_add(1, std::memory_order_relaxed);
        }) {}
  const std::string& name() const override { return name_; }
  uint64_t recorded() const override { return recorded_.load(std::memory_order_relaxed); }
  int writers() const override { return reader_.matched(); }

 private:
  std::string name_;
  mt::CdrCodec<T> codec_;
  std::atomic<uint64_t> recorded_{0};
  // last: its handler uses the members above; either ownership (a hot standby's poses are exclusive)
  mn::ObserverReader<T> reader_;
};

std::string HostName() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) return "unknown";
  return host;
}

int64_t RealtimeNs() {
  timespec ts;
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * mn::kNsPerSecond + ts.tv_nsec;
}

int Run(const RecordConfig& config, const std::string& command) {
  const std::set<std::string> selected = config.SelectedTopics();
  rec::RecordingWriter file(config.out, config.append);
  if (file.cut_bytes() > 0) {
    std::printf("mimic-record: %s: cut %llu bytes of a partial record left by an earlier run\n", config.out.c_str(),
                static_cast<unsigned long long>(file.cut_bytes()));
  }
  mn::Participant participant(config.dds);
  file.WriteSession({mn::MonotonicNs(), RealtimeNs(), static_cast<uint32_t>(config.dds.domain), config.dds.transport,
                     HostName(), command});

  // declare every channel before any sample can arrive, then create the readers
  std::vector<std::unique_ptr<Channel>> channels;
  uint16_t next_id = 0;
  const std::string idl_dir = mimic::ResourcePath("idl");
  mt::ForEachTopic([&](auto topic, std::string_view name, std::string_view idl_file) {
    using T = typename decltype(topic)::type;
    if (!selected.count(std::string(name))) return;
    const uint16_t id = next_id++;
    auto* dds_topic = participant.topic<T>();
    file.WriteChannel({id, dds_topic->get_name(), dds_topic->get_type_name(), rec::kCdrEncoding,
                       mt::IdlText(idl_dir, idl_file)});
    channels.push_back(std::make_unique<TopicChannel<T>>(participant, file, id, std::string(name)));
  });
  std::printf("mimic-record: recording %zu topics on domain %d (%s) into %s%s\n", channels.size(), config.dds.domain,
              config.dds.transport.c_str(), config.out.c_str(), config.append ? " (appending)" : "");
  std::fflush(stdout);

  const int64_t start_ns = mn::MonotonicNs();
  const int64_t stop_ns = config.duration > 0 ? start_ns + mn::SecondsToNs(config.duration) : INT64_MAX;
  const int64_t status_ns = config.status_period > 0 ? mn::SecondsToNs(config.status_period) : INT64_MAX;
  int64_t next_status_ns = start_ns + status_ns;
  while (!mn::StopRequested()) {
    const int64_t now = mn::MonotonicNs();
    if (now >= stop_ns) break;
    if (now >= next_status_ns) {
      std::string line;
      for (const auto& ch : channels) {
        line += " " + ch->name() + " " + std::to_string(ch->recorded()) + (ch->writers() > 0 ? "" : " (no writer)");
      }
      std::printf("mimic-record: %.1f s,%s, %.1f MB\n", mn::NsToSeconds(now - start_ns), line.c_str(),
                  static_cast<double>(file.bytes_written()) / 1e6);
      std::fflush(stdout);
      next_status_ns += status_ns;
    }
    mn::SleepUntilNs(std::min({now + 50'000'000, stop_ns, next_status_ns}));
  }
  channels.clear();  // readers first: no handler runs after this
  file.Sync();
  std::printf("mimic-record: wrote %llu records, %.1f MB to %s\n",
              static_cast<unsigned long long>(file.records_written()), static_cast<double>(file.bytes_written()) / 1e6,
              config.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  RecordConfig config;
  config.dds.name = "mimic-record";
  mn::Flags flags("mimic-record",
                  "Records mimic topics into one self-describing file (tools/record_format.h), readable even "
                  "after a crash; mimic-report turns it into plots.");
  flags.String("out", &config.out, "recording file to write");
  flags.String("topics", &config.topics, "topics to record: all, or some of " + mt::TopicShortNames());
  flags.Bool("append", &config.append, "add a session to an existing recording instead of replacing it");
  flags.Double("duration", &config.duration, "stop after this long, s (0: at SIGINT/SIGTERM)", 0, 1e7);
  flags.Double("status-period", &config.status_period, "seconds between status lines (0: none)", 0, 3600);
  flags.String("transport", &config.dds.transport, "DDS transport", {"shm", "udp"});
  flags.Int("domain", &config.dds.domain, "DDS domain id", 0, 232);
  flags.String("qos", &config.dds.qos_file, "QoS profiles file (default nodes/qos/mimic_qos.xml)");
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
    config.Validate();
  } catch (const std::exception& e) {
    std::cerr << "mimic-record: " << e.what() << "\n";
    return 2;
  }
  mn::InstallStopHandler();
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    return Run(config, command);
  } catch (const std::exception& e) {
    std::cerr << "mimic-record: " << e.what() << "\n";
    return 1;
  }
}
