// mimic-dashboard: a live terminal view of a running pipeline: topic rates and lost / out-of-order
// samples, per-stage latency with a history, the solver, the limiter, the plant, the robot's fidelity
// to the performer, the body poses rejected as bad, and which nodes are alive. Plain ANSI escapes; redraws on resize; 'q' quits. When stdout is not a terminal it prints one
// summary line per second instead (for logs).
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <tuple>

#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include "core/fidelity/fidelity.h"
#include "core/kinematics/kinematic_model.h"
#include "nodes/clock.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/flags.h"
#include "nodes/observer_reader.h"
#include "nodes/participant.h"
#include "nodes/stop_signal.h"
#include "nodes/topics.h"
#include "tools/dashboard_model.h"
#include "tools/dashboard_render.h"

namespace mn = mimic::nodes;
namespace mt = mimic::tools;

namespace {

/// The dashboard's configuration; the flags check every range.
struct DashboardConfig {
  double refresh_hz = 4.0;  ///< screen refreshes per second (terminal mode)
  double window_s = 10.0;   ///< sliding window of the latency and solver statistics, s
  bool ascii = false;       ///< ASCII sparklines (for terminals without UTF-8)
  bool lines = false;       ///< summary lines even when stdout is a terminal
  double duration = 0.0;    ///< stop after this long, s; 0: until 'q', SIGINT or SIGTERM
  mn::ParticipantOptions dds;
};

std::atomic<bool> g_resized{true};
void OnWinch(int) { g_resized.store(true); }

/// The terminal while the dashboard draws: alternate screen, hidden cursor, keys without echo;
/// restored by the destructor.
class Terminal {
 public:
  Terminal() {
    struct sigaction sa = {};
    sa.sa_handler = OnWinch;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGWINCH, &sa, nullptr);  // no SA_RESTART: poll() returns at once on a resize
    keys_ = isatty(STDIN_FILENO) && tcgetattr(STDIN_FILENO, &saved_) == 0;
    if (keys_) {
      termios raw = saved_;
      raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
      raw.c_cc[VMIN] = 0;
      raw.c_cc[VTIME] = 0;
      tcsetattr(STDIN_FILENO, TCSANOW, &raw);
    }
    Write("\x1b[?1049h\x1b[?25l\x1b[2J");
  }
  ~Terminal() {
    Write("\x1b[0m\x1b[?25h\x1b[?1049l");
    if (keys_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }

  /// The size now: columns, rows.
  static std::pair<int, int> Size() {
    winsize ws = {};
    if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 && ws.ws_row > 0) return {ws.ws_col, ws.ws_row};
    return {80, 24};
  }

  /// Draws `lines` from the top-left corner, each cleared to its end, and clears below; one write.
  void Draw(const std::vector<std::string>& lines, bool clear_first) {
    std::string out = clear_first ? "\x1b[2J\x1b[H" : "\x1b[H";
    for (size_t i = 0; i < lines.size(); ++i) {
      out += Colourise(lines[i]);
      out += "\x1b[K";
      if (i + 1 < lines.size()) out += "\r\n";
    }
    out += "\x1b[J";
    Write(out);
  }

  /// Waits up to `timeout_ms` for a key; 'q' or 'Q' returns true. A resize ends the wait early.
  bool WaitForQuit(int timeout_ms) {
    if (!keys_) {
      poll(nullptr, 0, timeout_ms);
      return false;
    }
    pollfd fd = {STDIN_FILENO, POLLIN, 0};
    if (poll(&fd, 1, timeout_ms) <= 0) return false;
    char buf[32];
    const ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == 'q' || buf[i] == 'Q') return true;
    }
    return false;
  }

 private:
  // green for what is alive, red for what is gone, yellow for holding
  static std::string Colourise(const std::string& line) {
    std::string out = line;
    auto paint = [&](const std::string& word, const char* colour) {
      for (size_t pos = out.find(word); pos != std::string::npos; pos = out.find(word, pos)) {
        const std::string painted = std::string(colour) + word + "\x1b[0m";
        out.replace(pos, word.size(), painted);
        pos += painted.size();
      }
    };
    paint("GONE", "\x1b[1;31m");
    paint("HOLDING", "\x1b[1;33m");
    paint(" alive", "\x1b[32m");
    return out;
  }
  static void Write(const std::string& s) {
    size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = write(STDOUT_FILENO, s.data() + done, s.size() - done);
      if (n <= 0) {
        if (n < 0 && errno == EINTR) continue;
        return;
      }
      done += static_cast<size_t>(n);
    }
  }

  bool keys_ = false;
  termios saved_ = {};
};

/// DB's joint names and its mocap joints (those fidelity compares); both empty when DB's model
/// cannot be read (saturated joints are then shown by index, and there is no fidelity).
std::pair<std::vector<std::string>, std::vector<int>> DbJoints() {
  std::vector<std::string> names;
  std::vector<int> mocap;
  try {
    const mimic::KinematicModel db = mimic::KinematicModel::Db();
    for (const auto& j : db.joints()) names.push_back(j.name);
    mocap = mimic::MocapJoints(db);
  } catch (const std::exception& e) {
    std::cerr << "mimic-dashboard: DB's model unavailable (" << e.what()
              << "): saturated joints shown by index, no fidelity\n";
  }
  return {names, mocap};
}

int Run(const DashboardConfig& config) {
  auto [joint_names, mocap] = DbJoints();
  mt::DashboardModel model(config.window_s, std::move(joint_names), mn::MonotonicNs(), std::move(mocap));
  mn::Participant participant(config.dds);
  mn::Reader<mn::MarkersTopic> markers(participant, [&](const auto& m, int64_t rx) { model.OnMarkers(m, rx); });
  // body poses of either ownership (a hot standby writes them exclusive: observer_reader.h)
  mn::ObserverReader<mn::BodyPoseTopic> poses(participant,
                                              [&](const auto& m, int64_t rx) { model.OnBodyPose(m, rx); });
  mn::Reader<mn::JointCommandTopic> commands(participant,
                                             [&](const auto& m, int64_t rx) { model.OnJointCommand(m, rx); });
  mn::Reader<mn::PlantStateTopic> plant(participant, [&](const auto& m, int64_t rx) { model.OnPlantState(m, rx); });
  mn::Reader<mn::LatencyTopic> latency(participant, [&](const auto& m, int64_t rx) { model.OnLatency(m, rx); });
  mn::Reader<mn::ModelTopic> performer(participant, [&](const auto& m, int64_t rx) { model.OnModel(m, rx); });
  // a ping a second to every node; their pongs give the clock offsets (nodes/clock_probe.h)
  const uint64_t requester = (static_cast<uint64_t>(getpid()) << 32) ^ static_cast<uint64_t>(mn::MonotonicNs());
  mn::Writer<mn::ClockPingTopic> pings(participant);
  mn::Reader<mn::ClockPongTopic> pongs(participant, [&](const mimic_msgs::msg::ClockProbe& p, int64_t rx) {
    if (p.requester() == requester) model.OnClockPong(p, rx);
  });
  mimic_msgs::msg::ClockProbe ping;
  ping.requester(requester);
  int64_t next_ping_ns = 0;
  auto maybe_ping = [&](int64_t now) {
    if (now < next_ping_ns) return;
    ping.seq(ping.seq() + 1);
    ping.t1_ns(mn::MonotonicNs());
    pings.Write(ping);
    next_ping_ns = now + mn::kNsPerSecond;
  };
  auto update_writers = [&] {
    model.SetWriters(mt::Stream::kMarkers, markers.alive_writers(), markers.matched());
    model.SetWriters(mt::Stream::kBodyPose, poses.alive_writers(), poses.matched());
    model.SetWriters(mt::Stream::kJointCommand, commands.alive_writers(), commands.matched());
    model.SetWriters(mt::Stream::kPlantState, plant.alive_writers(), plant.matched());
    model.SetWriters(mt::Stream::kLatency, latency.alive_writers(), latency.matched());
    model.SetWriters(mt::Stream::kModel, performer.alive_writers(), performer.matched());
  };

  const int64_t start_ns = mn::MonotonicNs();
  const int64_t stop_ns = config.duration > 0 ? start_ns + mn::SecondsToNs(config.duration) : INT64_MAX;
  mt::RenderOptions opts;
  opts.ascii = config.ascii;
  opts.refresh_hz = config.refresh_hz;
  opts.dds = "domain " + std::to_string(config.dds.domain) + " " + config.dds.transport;

  if (config.lines || !isatty(STDOUT_FILENO)) {
    // for logs: one summary line per second, on whole seconds from the start, until the stop
    int64_t next = start_ns + mn::kNsPerSecond;
    while (!mn::StopRequested()) {
      const int64_t now = mn::MonotonicNs();
      if (now >= stop_ns) break;
      maybe_ping(now);
      if (now >= next) {
        update_writers();
        std::printf("%s\n", mt::SummaryLine(model.Snapshot(now)).c_str());
        std::fflush(stdout);
        next += mn::kNsPerSecond;
      }
      mn::SleepUntilNs(std::min({next, stop_ns, now + 100'000'000}));
    }
    return 0;
  }

  Terminal terminal;
  const int64_t period_ns = mn::SecondsToNs(1.0 / config.refresh_hz);
  int64_t next_ns = start_ns;
  while (!mn::StopRequested() && mn::MonotonicNs() < stop_ns) {
    const bool resized = g_resized.exchange(false);
    if (resized) std::tie(opts.cols, opts.rows) = Terminal::Size();
    const int64_t now = mn::MonotonicNs();
    maybe_ping(now);
    if (resized || now >= next_ns) {
      update_writers();
      terminal.Draw(mt::RenderScreen(model.Snapshot(now), opts), resized);
      while (next_ns <= now) next_ns += period_ns;
    }
    const int64_t wait_ms = std::max<int64_t>(0, (std::min(next_ns, stop_ns) - mn::MonotonicNs()) / 1'000'000);
    if (terminal.WaitForQuit(static_cast<int>(std::min<int64_t>(wait_ms, 100)))) break;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  DashboardConfig config;
  config.dds.name = "mimic-dashboard";
  mn::Flags flags("mimic-dashboard",
                  "Live terminal view of a running mimic pipeline: topic rates, lost and out-of-order samples, "
                  "per-stage latency, solver, limiter, plant, fidelity (robot vs performer), bad poses, live nodes. "
                  "'q' quits. When stdout is not a terminal, prints one summary line per second.");
  flags.Double("refresh", &config.refresh_hz, "screen refreshes per second", 0.2, 30);
  flags.Double("window", &config.window_s, "sliding window of the latency, solver and fidelity statistics, s", 1,
               600);
  flags.Bool("ascii", &config.ascii, "ASCII sparklines (terminals without UTF-8)");
  flags.Bool("lines", &config.lines, "one summary line per second even on a terminal");
  flags.Double("duration", &config.duration, "stop after this long, s (0: at 'q', SIGINT or SIGTERM)", 0, 1e7);
  flags.String("transport", &config.dds.transport, "DDS transport", {"shm", "udp"});
  flags.Int("domain", &config.dds.domain, "DDS domain id", 0, 232);
  flags.String("qos", &config.dds.qos_file, "QoS profiles file (default nodes/qos/mimic_qos.xml)");
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-dashboard: " << e.what() << "\n";
    return 2;
  }
  mn::InstallStopHandler();
  try {
    return Run(config);
  } catch (const std::exception& e) {
    std::cerr << "mimic-dashboard: " << e.what() << "\n";
    return 1;
  }
}
