#pragma once
/// Typed DDS writers and readers over the topics of topics.h, with their QoS from the topic's XML
/// profiles (those of the participant's transport: WriterProfile, ReaderProfile) and the status a node reports: matches, missed deadlines, liveliness, lost samples.
///
///   Participant participant(options);
///   Writer<JointCommandTopic> commands(participant);
///   Reader<BodyPoseTopic> poses(participant, [&](const msg::BodyPose& p, int64_t rx_ns) { slot.Put(p); });
///
/// A Reader's handler runs on a Fast DDS thread: it must only hand the sample over (NewestSlot,
/// HandoverQueue) and return. Declare writers and readers after the Participant so they are
/// destroyed first.

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "nodes/clock.h"
#include "nodes/participant.h"
#include "nodes/stop_signal.h"
#include "nodes/topics.h"

namespace mimic::nodes {

/// DDS ownership of a stream, for a hot standby: with `exclusive`, a reader takes each sample from
/// the strongest of the writers that are alive and on time, and a writer offers `strength`. An
/// exclusive writer's liveliness is asserted by its writes (MANUAL_BY_TOPIC, lease
/// kStandbyLeaseNs) and it offers a deadline of kStandbyDeadlineNs, which the reader requests too:
/// a writer that died or went silent loses the stream within that deadline (DDS 1.4, 2.2.3.23).
/// Exclusive endpoints do not match shared ones: every reader of an exclusive stream must ask for
/// it too.
struct Ownership {
  bool exclusive = false;
  uint32_t strength = 0;  ///< a writer's OWNERSHIP_STRENGTH (exclusive only)
};
inline constexpr int64_t kStandbyLeaseNs = 35'000'000;
/// An exclusive stream's deadline: a silent owner also loses its instance after it (DDS 1.4, 2.2.3.7).
inline constexpr int64_t kStandbyDeadlineNs = 30'000'000;
inline constexpr int64_t kStandbyAnnouncementNs = 10'000'000;

/// Writes samples of topic T (topics.h) with T's writer profile.
template <class T>
class Writer : private eprosima::fastdds::dds::DataWriterListener {
 public:
  using Msg = typename T::Msg;

  /// With `ownership.exclusive`, an exclusive writer of that strength (Ownership). Throws DdsError
  /// naming the topic and profile when the writer cannot be created.
  explicit Writer(Participant& participant, const Ownership& ownership = {}) : participant_(participant) {
    const char* profile = WriterProfile<T>(participant.options().transport);
    eprosima::fastdds::dds::DataWriterQos qos;
    if (participant.publisher()->get_datawriter_qos_from_profile(profile, qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw DdsError(std::string("topic ") + T::kName + ": no writer profile '" + profile + "'");
    }
    if (!participant.shares_memory()) qos.data_sharing().off();  // participant.h: shared_memory
    if (ownership.exclusive) {
      qos.ownership().kind = eprosima::fastdds::dds::EXCLUSIVE_OWNERSHIP_QOS;
      qos.ownership_strength().value = ownership.strength;
      // alive while it writes: each sample asserts the writer's liveliness (a frame every ~10 ms)
      qos.deadline().period = eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(kStandbyDeadlineNs));
      qos.liveliness().kind = eprosima::fastdds::dds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
      qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(kStandbyLeaseNs));
      qos.liveliness().announcement_period =
          eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(kStandbyAnnouncementNs));
    }
    writer_ = participant.publisher()->create_datawriter(participant.topic<T>(), qos, this);
    if (!writer_) {
      throw DdsError(std::string("topic ") + T::kName + ": cannot create a writer with profile '" + profile + "'");
    }
  }
  ~Writer() override {
    writer_->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes `msg`; false if Fast DDS refused it (counted in failed()).
  bool Write(const Msg& msg) {
    // DataWriter::write takes a non-const pointer but only serialises the sample
    if (writer_->write(const_cast<Msg*>(&msg))) return true;
    failed_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  /// Readers matched now.
  int matched() const { return matched_.load(std::memory_order_relaxed); }
  /// Deadlines this writer missed (it wrote nothing for a deadline period), cumulative.
  uint64_t deadlines_missed() const { return deadlines_missed_.load(std::memory_order_relaxed); }
  /// Writes Fast DDS refused, cumulative.
  uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }

  /// Waits until at least `count` readers match, a stop is requested or CLOCK_MONOTONIC reaches
  /// `deadline_ns`; true when matched.
  bool WaitForMatch(int count, int64_t deadline_ns) const {
    while (matched() < count) {
      if (StopRequested() || MonotonicNs() >= deadline_ns) return false;
      SleepUntilNs(MonotonicNs() + 5'000'000);
    }
    return true;
  }

  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
    matched_.store(status.current_count, std::memory_order_relaxed);
  }
  void on_offered_deadline_missed(eprosima::fastdds::dds::DataWriter*,
                                  const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override {
    deadlines_missed_.store(static_cast<uint64_t>(status.total_count), std::memory_order_relaxed);
  }

  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::atomic<int> matched_{0};
  std::atomic<uint64_t> deadlines_missed_{0};
  std::atomic<uint64_t> failed_{0};
};

/// Reads samples of topic T (topics.h) with T's reader profile and passes each valid one, with the
/// CLOCK_MONOTONIC time it was taken (and, for an InfoHandler, its SampleInfo: the writer's
/// publication_handle), to a handler on the Fast DDS thread.
template <class T>
class Reader : private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Msg = typename T::Msg;
  using Handler = std::function<void(const Msg&, int64_t receive_ns)>;
  using InfoHandler =
      std::function<void(const Msg&, int64_t receive_ns, const eprosima::fastdds::dds::SampleInfo& info)>;

  /// With `ownership.exclusive`, the samples of the strongest live writer only (Ownership). Throws
  /// DdsError naming the topic and profile when the reader cannot be created.
  Reader(Participant& participant, Handler handler, const Ownership& ownership = {})
      : Reader(participant,
               InfoHandler([h = std::move(handler)](const Msg& m, int64_t rx,
                                                    const eprosima::fastdds::dds::SampleInfo&) { h(m, rx); }),
               ownership) {}
  Reader(Participant& participant, InfoHandler handler, const Ownership& ownership = {})
      : participant_(participant), handler_(std::move(handler)) {
    const char* profile = ReaderProfile<T>(participant.options().transport);
    eprosima::fastdds::dds::DataReaderQos qos;
    if (participant.subscriber()->get_datareader_qos_from_profile(profile, qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw DdsError(std::string("topic ") + T::kName + ": no reader profile '" + profile + "'");
    }
    if (!participant.shares_memory()) qos.data_sharing().off();  // participant.h: shared_memory
    if (ownership.exclusive) {
      qos.ownership().kind = eprosima::fastdds::dds::EXCLUSIVE_OWNERSHIP_QOS;
      qos.deadline().period = eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(kStandbyDeadlineNs));
    }
    reader_ = participant.subscriber()->create_datareader(participant.topic<T>(), qos, this);
    if (!reader_) {
      throw DdsError(std::string("topic ") + T::kName + ": cannot create a reader with profile '" + profile + "'");
    }
  }
  ~Reader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Writers matched now.
  int matched() const { return matched_.load(std::memory_order_relaxed); }
  /// Matched writers whose liveliness holds now (a writer whose process died drops out).
  int alive_writers() const { return alive_.load(std::memory_order_relaxed); }
  /// Samples handed to the handler, cumulative.
  uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  /// Deadline periods with no sample (upstream silent), cumulative.
  uint64_t deadlines_missed() const { return deadlines_missed_.load(std::memory_order_relaxed); }
  /// Times a writer lost its liveliness, cumulative.
  uint64_t liveliness_lost() const { return liveliness_lost_.load(std::memory_order_relaxed); }
  /// Samples Fast DDS knows were lost on the way, cumulative.
  uint64_t samples_lost() const { return samples_lost_.load(std::memory_order_relaxed); }

  /// Waits until at least `count` writers match, a stop is requested or CLOCK_MONOTONIC reaches
  /// `deadline_ns`; true when matched.
  bool WaitForMatch(int count, int64_t deadline_ns) const {
    while (matched() < count) {
      if (StopRequested() || MonotonicNs() >= deadline_ns) return false;
      SleepUntilNs(MonotonicNs() + 5'000'000);
    }
    return true;
  }

  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    const int64_t receive_ns = MonotonicNs();
    // one sample buffer, preallocated; Fast DDS may call from more than one thread
    std::lock_guard<std::mutex> lock(sample_mutex_);
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      handler_(sample_, receive_ns, info);
    }
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
    matched_.store(status.current_count, std::memory_order_relaxed);
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
    deadlines_missed_.store(static_cast<uint64_t>(status.total_count), std::memory_order_relaxed);
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    alive_.store(status.alive_count, std::memory_order_relaxed);
    if (status.not_alive_count_change > 0) {
      liveliness_lost_.fetch_add(static_cast<uint64_t>(status.not_alive_count_change), std::memory_order_relaxed);
    }
  }
  void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override {
    samples_lost_.store(static_cast<uint64_t>(status.total_count), std::memory_order_relaxed);
  }

  Participant& participant_;
  InfoHandler handler_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::mutex sample_mutex_;
  Msg sample_;
  std::atomic<int> matched_{0};
  std::atomic<int> alive_{0};
  std::atomic<uint64_t> received_{0};
  std::atomic<uint64_t> deadlines_missed_{0};
  std::atomic<uint64_t> liveliness_lost_{0};
  std::atomic<uint64_t> samples_lost_{0};
};

}  // namespace mimic::nodes
