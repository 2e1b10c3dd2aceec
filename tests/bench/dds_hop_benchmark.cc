// One DDS hop between two processes on this host, as the pipeline's nodes make it (their topics,
// QoS profiles and shared-memory transport, SCHED_FIFO where permitted): a writer process publishes
// a sample every 10 ms (the capture rate's order) to a reader process, for each stream type, with
// and without the PM QoS request that keeps idle CPUs from halting (nodes/realtime.h). Prints, per
// case, how long DataWriter::write takes and the publish -> reader callback latency, p50 / p99 /
// max. Run: build/tests/bench/dds_hop_benchmark (tools/mimic bench dds_hop).
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <memory>

#include <benchmark/benchmark.h>

#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/participant.h"
#include "nodes/realtime.h"
#include "nodes/status.h"
#include "nodes/topics.h"

namespace mimic::nodes {
namespace {

constexpr int kSamples = 600;             // per case: 6 s at 100 Hz
constexpr int64_t kPeriodNs = 10'000'000;
constexpr int kDomain = 201;

struct Figures {
  double p50_us = 0, p99_us = 0, max_us = 0;
};

// p50 / p99 / max of the window's values (nodes/status.h, the nodes' own percentiles).
Figures Summarise(LatencyWindow& w) {
  Figures f;
  f.p50_us = static_cast<double>(w.Percentile(50)) * 1e-3;
  f.p99_us = static_cast<double>(w.Percentile(99)) * 1e-3;
  f.max_us = static_cast<double>(w.Percentile(100)) * 1e-3;
  return f;
}

// The reader process (this program run with --hop-reader TOPIC FD): the latency of every sample,
// written to FD at the end. Samples carry their write instant in stamps().capture_ns.
template <class T>
int RunReader(int fd) {
  EnterRealtime(60);
  ParticipantOptions o;
  o.domain = kDomain;
  o.name = "dds-hop-reader";
  LatencyWindow hops(kSamples);
  std::atomic<int> count{0};
  {
    Participant participant(o);
    Reader<T> reader(participant, [&](const typename T::Msg& m, int64_t receive_ns) {
      if (count.load() < kSamples) {
        hops.Add(receive_ns - m.stamps().capture_ns());
        count.fetch_add(1);
      }
    });
    const int64_t deadline = MonotonicNs() + 60 * kNsPerSecond;
    while (count.load() < kSamples && MonotonicNs() < deadline) SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  const Figures f = Summarise(hops);
  const int n = static_cast<int>(hops.count());
  return write(fd, &f, sizeof f) == sizeof f && write(fd, &n, sizeof n) == sizeof n ? 0 : 1;
}

template <class T>
void BM_Hop(benchmark::State& state) {
  const bool poll_idle = state.range(0) != 0;
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) {
    state.SkipWithError("pipe");
    return;
  }
  const pid_t child = fork();
  if (child == 0) {
    close(pipe_fd[0]);
    const std::string fd = std::to_string(pipe_fd[1]);
    execl("/proc/self/exe", "dds_hop_benchmark", "--hop-reader", T::kName, fd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fd[1]);
  const CpuLatencyRequest cpu(poll_idle ? 0 : -1);
  const std::string rt = EnterRealtime(70);
  LatencyWindow writes(kSamples + 20);
  {
    ParticipantOptions o;
    o.domain = kDomain;
    o.name = "dds-hop-writer";
    Participant participant(o);
    Writer<T> writer(participant);
    auto msg = std::make_unique<typename T::Msg>();
    writer.WaitForMatch(1, MonotonicNs() + 20 * kNsPerSecond);
    SleepUntilNs(MonotonicNs() + 200'000'000);  // let discovery settle
    int64_t due = MonotonicNs();
    for (auto _ : state) {
      for (int k = 0; k < kSamples + 20; ++k) {  // a few more than the reader keeps: none is awaited in vain
        due += kPeriodNs;
        SleepUntilNs(due);
        const int64_t start = MonotonicNs();
        msg->seq(static_cast<uint64_t>(k));
        msg->stamps().capture_ns(start);
        writer.Write(*msg);
        writes.Add(MonotonicNs() - start);
      }
    }
  }
  Figures hop;
  int received = 0;
  const bool got = read(pipe_fd[0], &hop, sizeof hop) == sizeof hop &&
                   read(pipe_fd[0], &received, sizeof received) == sizeof received;
  close(pipe_fd[0]);
  int status = 0;
  waitpid(child, &status, 0);
  if (!got) {
    state.SkipWithError("the reader process reported nothing");
    return;
  }
  const Figures w = Summarise(writes);
  state.counters["write_p50_us"] = w.p50_us;
  state.counters["write_p99_us"] = w.p99_us;
  state.counters["hop_p50_us"] = hop.p50_us;
  state.counters["hop_p99_us"] = hop.p99_us;
  state.counters["received"] = received;
  std::printf("%-20s %-15s write p50 %6.1f p99 %6.1f max %7.1f us | publish -> callback p50 %6.1f p99 %6.1f "
              "max %7.1f us (%d samples%s)\n",
              T::kName, poll_idle ? "idle CPUs poll" : "idle CPUs halt", w.p50_us, w.p99_us, w.max_us, hop.p50_us,
              hop.p99_us, hop.max_us, received, rt.empty() ? ", SCHED_FIFO" : ", normal scheduling");
}

BENCHMARK_TEMPLATE(BM_Hop, MarkersTopic)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Hop, BodyPoseTopic)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Hop, JointCommandTopic)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mimic::nodes

int main(int argc, char** argv) {
  namespace mn = mimic::nodes;
  if (argc == 4 && std::string(argv[1]) == "--hop-reader") {
    const std::string topic = argv[2];
    const int fd = std::atoi(argv[3]);
    if (topic == mn::MarkersTopic::kName) return mn::RunReader<mn::MarkersTopic>(fd);
    if (topic == mn::BodyPoseTopic::kName) return mn::RunReader<mn::BodyPoseTopic>(fd);
    if (topic == mn::JointCommandTopic::kName) return mn::RunReader<mn::JointCommandTopic>(fd);
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
