// mimic-report: turns a recording of mimic-record into a report: CSV tables of every recorded topic,
// the fidelity figures (tools/record_fidelity.h: the robot against the performer per joint, at lag 0
// and at the best lag, and the marker error of the robot's posture), PNG plots (latency CDF and time
// series per stage, per-frame marker residual as in the paper's Fig. 4, solver iterations per frame as
// in Fig. 5, joint targets vs plant angles, performer vs robot per joint and the error CDF) and one
// index.html showing them, with a short clip of the robot beside the performer made by mimic-render
// (when it and ffmpeg are there; the page says why otherwise). The plots are drawn by
// tools/report_plots.py with python3-matplotlib.
// --info only describes the recording (sessions, topics, counts, a truncated tail).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/kinematics/kinematic_model.h"
#include "nodes/flags.h"
#include "tools/dashboard_model.h"
#include "tools/record_fidelity.h"
#include "tools/record_format.h"
#include "tools/record_topics.h"
#include "core/resources/resource_path.h"

namespace mn = mimic::nodes;
namespace mt = mimic::tools;
namespace rec = mimic::tools::recording;
namespace msg = mimic_msgs::msg;

namespace {

/// The report's configuration; Validate() names the field of a bad value.
struct ReportConfig {
  std::string in;        ///< recording (mimic-record)
  std::string out;       ///< folder for the CSV files, PNGs and index.html
  std::string joints = "l_shoulder_flex,l_elbow,r_hip_flex,r_knee";  ///< joints to plot, DB names
  bool info = false;     ///< only describe the recording
  bool plots = true;     ///< run the plotting script after writing the CSV files
  std::string python = "/usr/bin/python3";  ///< Debian's python3 with python3-matplotlib
  std::string script = mimic::ResourcePath("tools/report_plots.py");
  std::string title;     ///< page title; empty: the recording's file name
  std::string model;     ///< performer model for the marker error; empty: the recording's mimic/model
  mimic::FidelityOptions fidelity;  ///< lag search of the fidelity figures
  bool clip = true;      ///< a clip of the robot beside the performer (mimic-render)
  double clip_seconds = 10;  ///< its length: the recording's first seconds
  std::string render;    ///< mimic-render; empty: the one beside mimic-report, else on PATH

  void Validate() const {
    if (in.empty()) throw std::invalid_argument("--in: the recording is required");
    if (!info && out.empty()) throw std::invalid_argument("--out: the report folder is required (or --info)");
    fidelity.Validate();
  }
};

/// The DDS type name without ROS 2's mangling ("mimic_msgs::msg::dds_::JointCommand_" ->
/// "mimic_msgs::msg::JointCommand").
std::string PlainTypeName(std::string type) {
  const std::string ros = "dds_::";
  if (const size_t pos = type.find(ros); pos != std::string::npos) {
    type.erase(pos, ros.size());
    if (!type.empty() && type.back() == '_') type.pop_back();
  }
  return type;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string RealtimeText(int64_t realtime_ns) {
  const time_t secs = static_cast<time_t>(realtime_ns / 1'000'000'000);
  tm tm_local = {};
  localtime_r(&secs, &tm_local);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S", &tm_local);
  return buf;
}

/// Per-topic CSV writing: a header once, then one row per sample.
class TopicTable {
 public:
  virtual ~TopicTable() = default;
  /// Decodes `payload` and writes its row; false if it is not a valid sample.
  virtual bool Add(int session, double t_s, std::span<const uint8_t> payload) = 0;
  uint64_t rows = 0;
  double first_t = 0, last_t = 0;
};

/// ms of an optional stage duration, or an empty field.
std::string StageMs(const std::optional<int64_t>& ns) {
  if (!ns) return "";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6f", static_cast<double>(*ns) * 1e-6);
  return buf;
}

void WriteStamps(std::ostream& o, const msg::StageStamps& s) {
  o << s.capture_ns() << ',' << s.publish_ns() << ',' << s.ik_start_ns() << ',' << s.ik_done_ns() << ','
    << s.limiter_done_ns() << ',' << s.plant_receive_ns() << ',' << s.plant_apply_ns();
  for (const auto& d : mt::StageDurations(s)) o << ',' << StageMs(d);
}

std::string StampsHeader() {
  return "capture_ns,publish_ns,ik_start_ns,ik_done_ns,limiter_done_ns,plant_receive_ns,plant_apply_ns,"
         "capture_publish_ms,publish_ikstart_ms,ik_solve_ms,ik_limiter_ms,limiter_plant_ms,receive_apply_ms,"
         "end_to_end_ms";
}

template <class T>
class Table : public TopicTable {
 public:
  using Msg = typename T::Msg;
  Table(const std::string& path, const std::vector<std::string>& joints)
      : out_(path), joints_(joints), msg_(std::make_unique<Msg>()) {
    if (!out_) throw std::runtime_error(path + ": cannot write");
    out_.precision(9);
    Header();
  }
  bool Add(int session, double t_s, std::span<const uint8_t> payload) override {
    if (!codec_.Deserialize(payload, *msg_)) return false;
    if (rows == 0) first_t = t_s;
    last_t = t_s;
    ++rows;
    out_ << session << ',' << t_s << ',';
    Row(*msg_);
    out_ << '\n';
    return true;
  }

 private:
  void JointColumns(const char* prefix) {
    for (const auto& j : joints_) out_ << ',' << prefix << j;
  }
  void JointValues(const double* v, uint32_t n) {
    for (size_t j = 0; j < joints_.size(); ++j) {
      out_ << ',';
      if (j < n) out_ << v[j];
    }
  }
  void Header();
  void Row(const Msg& m);

  std::ofstream out_;
  std::vector<std::string> joints_;
  mt::CdrCodec<T> codec_;
  std::unique_ptr<Msg> msg_;
};

template <>
void Table<mn::MarkersTopic>::Header() {
  out_ << "session,t_s,seq,frame,loop,model_seq,rate_hz,num_markers,visible," << StampsHeader() << '\n';
}
template <>
void Table<mn::MarkersTopic>::Row(const msg::MarkerFrame& m) {
  uint32_t visible = 0;
  for (uint32_t i = 0; i < std::min<uint32_t>(m.num_markers(), 128); ++i) visible += m.markers()[i].visible();
  out_ << m.seq() << ',' << m.frame() << ',' << m.loop() << ',' << m.model_seq() << ',' << m.rate_hz() << ','
       << m.num_markers() << ',' << visible << ',';
  WriteStamps(out_, m.stamps());
}

template <>
void Table<mn::BodyPoseTopic>::Header() {
  out_ << "session,t_s,seq,source_seq,status,iterations,residual_median_mm,residual_rms_mm,residual_max_mm,"
          "markers_used,solve_ms,frames_dropped,"
       << StampsHeader();
  JointColumns("angle_");
  out_ << '\n';
}
template <>
void Table<mn::BodyPoseTopic>::Row(const msg::BodyPose& p) {
  out_ << p.seq() << ',' << p.source_seq() << ',' << static_cast<int>(p.status()) << ',' << p.iterations() << ','
       << p.residual_median() * 1e3 << ',' << p.residual_rms() * 1e3 << ',' << p.residual_max() * 1e3 << ','
       << p.markers_used() << ',' << static_cast<double>(p.solve_ns()) * 1e-6 << ',' << p.frames_dropped() << ',';
  WriteStamps(out_, p.stamps());
  JointValues(p.joint_angles().data(), p.num_joints());
}

template <>
void Table<mn::JointCommandTopic>::Header() {
  out_ << "session,t_s,seq,source_seq,pose_seq,status,period_ms,saturated_now,saturations," << StampsHeader();
  JointColumns("target_");
  out_ << '\n';
}
template <>
void Table<mn::JointCommandTopic>::Row(const msg::JointCommand& c) {
  out_ << c.seq() << ',' << c.source_seq() << ',' << c.pose_seq() << ',' << static_cast<int>(c.status()) << ','
       << static_cast<double>(c.period_ns()) * 1e-6 << ',' << std::popcount(c.saturated()) << ',' << c.saturations()
       << ',';
  WriteStamps(out_, c.stamps());
  JointValues(c.position().data(), c.num_joints());
}

template <>
void Table<mn::PlantStateTopic>::Header() {
  out_ << "session,t_s,seq,tick_ns,wake_ns,sim_time,command_seq,source_seq,command_capture_ns,holding,transition,"
          "transitions,tracking_error_rms,"
          "missed_deadlines,torque_saturations,commands_received,commands_clamped";
  JointColumns("position_");
  JointColumns("reference_");
  out_ << '\n';
}
template <>
void Table<mn::PlantStateTopic>::Row(const msg::PlantState& s) {
  out_ << s.seq() << ',' << s.tick_ns() << ',' << s.wake_ns() << ',' << s.sim_time() << ',' << s.command_seq() << ','
       << s.source_seq() << ',' << s.stamps().capture_ns() << ',' << (s.holding() ? 1 : 0) << ',' << (s.transition() ? 1 : 0) << ','
       << s.transitions() << ',' << s.tracking_error_rms() << ','
       << s.missed_deadlines() << ',' << s.torque_saturations() << ',' << s.commands_received() << ','
       << s.commands_clamped();
  JointValues(s.position().data(), s.num_joints());
  JointValues(s.reference().data(), s.num_joints());
}

template <>
void Table<mn::LatencyTopic>::Header() {
  out_ << "session,t_s,seq,source_seq,pose_seq,command_seq,pd_tick,superseded," << StampsHeader() << '\n';
}
template <>
void Table<mn::LatencyTopic>::Row(const msg::LatencyRecord& r) {
  out_ << r.seq() << ',' << r.source_seq() << ',' << r.pose_seq() << ',' << r.command_seq() << ',' << r.pd_tick()
       << ',' << (r.superseded() ? 1 : 0) << ',';
  WriteStamps(out_, r.stamps());
}

template <>
void Table<mn::ModelTopic>::Header() {
  out_ << "session,t_s,seq,name,source,rate_hz,num_markers,markers\n";
}
template <>
void Table<mn::ModelTopic>::Row(const msg::PerformerModel& m) {
  std::string names;
  for (uint32_t i = 0; i < std::min<uint32_t>(m.num_markers(), 128); ++i) {
    if (i) names += ' ';
    names += m.markers()[i].name().c_str();
  }
  auto quoted = [](const std::string& s) {
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  out_ << m.seq() << ',' << quoted(m.name().to_string()) << ',' << quoted(m.source().to_string()) << ',' << m.rate_hz() << ','
       << m.num_markers() << ',' << quoted(names);
}

/// What a recording holds.
struct Contents {
  std::vector<rec::Session> sessions;
  std::map<std::string, uint64_t> samples;  // per DDS topic name
  std::map<std::string, std::string> types;
  uint64_t records = 0, file_size = 0, ignored_bytes = 0, undecodable = 0, unknown_channel = 0;
  int64_t first_ns = 0, last_ns = 0;
};

/// Reads the whole recording; with `tables` (keyed by plain type name) each sample is written there.
Contents ReadRecording(const std::string& path, std::map<std::string, std::unique_ptr<TopicTable>>* tables) {
  rec::RecordingReader reader(path);
  Contents c;
  std::map<uint16_t, rec::Channel> channels;  // of the current session
  rec::RecordKind kind;
  std::span<const uint8_t> body;
  bool first = true;
  while (reader.Next(&kind, &body)) {
    try {
      if (kind == rec::RecordKind::kSession) {
        c.sessions.push_back(rec::RecordingReader::DecodeSession(body));
        channels.clear();
      } else if (kind == rec::RecordKind::kChannel) {
        rec::Channel ch = rec::RecordingReader::DecodeChannel(body);
        c.types[ch.topic] = ch.type;
        c.samples.emplace(ch.topic, 0);
        channels[ch.id] = std::move(ch);
      } else {
        const rec::Sample s = rec::RecordingReader::DecodeSample(body);
        const auto it = channels.find(s.channel);
        if (it == channels.end()) {
          ++c.unknown_channel;
          continue;
        }
        if (first) c.first_ns = s.receive_ns;
        first = false;
        c.last_ns = s.receive_ns;
        ++c.samples[it->second.topic];
        if (!tables) continue;
        const auto table = tables->find(PlainTypeName(it->second.type));
        if (table == tables->end()) continue;
        const double t_s = static_cast<double>(s.receive_ns - c.first_ns) * 1e-9;
        if (!table->second->Add(static_cast<int>(c.sessions.size()) - 1, t_s, s.payload)) ++c.undecodable;
      }
    } catch (const std::out_of_range&) {
      ++c.undecodable;  // a record body shorter than its kind needs (CRC-correct, so written that way)
    }
  }
  c.records = reader.records();
  c.file_size = reader.file_size();
  c.ignored_bytes = reader.ignored_bytes();
  return c;
}

void PrintInfo(const std::string& path, const Contents& c) {
  std::printf("%s: %llu bytes, %llu records, %zu sessions, %.1f s of samples\n", path.c_str(),
              static_cast<unsigned long long>(c.file_size), static_cast<unsigned long long>(c.records),
              c.sessions.size(), static_cast<double>(c.last_ns - c.first_ns) * 1e-9);
  if (c.ignored_bytes > 0) {
    std::printf("  ignored %llu bytes at the end: a partial record (the recorder stopped while writing it)\n",
                static_cast<unsigned long long>(c.ignored_bytes));
  }
  for (size_t i = 0; i < c.sessions.size(); ++i) {
    const auto& s = c.sessions[i];
    std::printf("  session %zu: %s on %s, domain %u %s: %s\n", i, RealtimeText(s.realtime_ns).c_str(), s.host.c_str(),
                s.domain, s.transport.c_str(), s.command.c_str());
  }
  for (const auto& [topic, n] : c.samples) {
    std::printf("  %-22s %-40s %llu samples\n", topic.c_str(), c.types.at(topic).c_str(),
                static_cast<unsigned long long>(n));
  }
  if (c.undecodable) std::printf("  %llu samples could not be decoded\n", static_cast<unsigned long long>(c.undecodable));
}

/// `values` sorted, at `n` + 1 evenly spaced quantiles (0 to 1), nearest rank.
std::vector<double> Quantiles(std::vector<double> values, int n) {
  std::sort(values.begin(), values.end());
  std::vector<double> q;
  for (int i = 0; i <= n && !values.empty(); ++i) {
    const size_t k = static_cast<size_t>(std::llround(static_cast<double>(i) / n * (values.size() - 1)));
    q.push_back(values[k]);
  }
  return q;
}

/// The fidelity figures of the recording into out/fidelity.json (with "available": false and the
/// reason when they cannot be computed), fidelity_lag.csv (RMS against the lag) and fidelity_cdf.csv
/// (quantiles of the per-sample joint error and of the per-frame marker error). Returns the lines
/// for the summary.
std::vector<std::string> WriteFidelity(const ReportConfig& config, const mimic::KinematicModel& db) {
  constexpr double kDeg = 180.0 / M_PI;
  std::ofstream json(config.out + "/fidelity.json");
  json.precision(9);
  mt::RecordedFidelity f;
  try {
    const mt::RecordedFidelityInput in = mt::ReadFidelityInput(config.in, db.num_joints());
    std::optional<mimic::PerformerModel> model;
    std::string model_problem;
    try {
      model = mt::FidelityModel(in, config.model);
    } catch (const mimic::PerformerModelError& e) {
      model_problem = e.what();
    }
    f = mt::AnalyseFidelity(db, in, model, config.fidelity);
    if (!model_problem.empty()) f.markers_missing = model_problem;
  } catch (const mimic::FidelityError& e) {
    json << "{\"available\": false, \"reason\": " << JsonString(e.what()) << "}\n";
    return {std::string("not computed: ") + e.what()};
  }
  const mimic::FidelityReport& r = f.joints;
  const std::vector<std::string> lines = mt::RecordedFidelityText(f);
  json << "{\n  \"available\": true,\n  \"rms0_deg\": " << r.at_zero.overall.rms * kDeg
       << ",\n  \"max0_deg\": " << r.at_zero.overall.max * kDeg << ",\n  \"lag_ms\": " << r.at_best.lag * 1e3
       << ",\n  \"rms_best_deg\": " << r.at_best.overall.rms * kDeg
       << ",\n  \"max_best_deg\": " << r.at_best.overall.max * kDeg
       << ",\n  \"best_at_limit\": " << (r.best_at_limit ? "true" : "false") << ",\n  \"compared\": " << r.compared
       << ",\n  \"first_ns\": " << r.first_ns << ",\n  \"last_ns\": " << r.last_ns
       << ",\n  \"lag_max_ms\": " << r.options.lag_max * 1e3 << ",\n  \"joints\": [";
  for (size_t i = 0; i < r.joints.size(); ++i) {
    json << (i ? ",\n" : "\n") << "    {\"name\": " << JsonString(r.joint_names[i])
         << ", \"rms0_deg\": " << r.at_zero.joints[i].rms * kDeg << ", \"max0_deg\": " << r.at_zero.joints[i].max * kDeg
         << ", \"rms_best_deg\": " << r.at_best.joints[i].rms * kDeg
         << ", \"max_best_deg\": " << r.at_best.joints[i].max * kDeg << "}";
  }
  json << "\n  ],\n  \"markers\": ";
  if (f.markers_zero && f.markers_zero->frames > 0) {
    json << "{\"frames\": " << f.markers_zero->frames << ", \"median0_mm\": " << f.markers_zero->median * 1e3
         << ", \"p95_0_mm\": " << f.markers_zero->p95 * 1e3 << ", \"max0_mm\": " << f.markers_zero->max * 1e3
         << ", \"median_best_mm\": " << f.markers_best->median * 1e3
         << ", \"p95_best_mm\": " << f.markers_best->p95 * 1e3
         << ", \"ik_median_mm\": " << f.markers_zero->ik_median * 1e3 << "}";
  } else {
    json << "null,\n  \"markers_missing\": " << JsonString(f.markers_missing);
  }
  json << ",\n  \"lines\": [";
  for (size_t i = 0; i < lines.size(); ++i) json << (i ? ", " : "") << JsonString(lines[i]);
  json << "]\n}\n";

  std::ofstream lag(config.out + "/fidelity_lag.csv");
  lag << "lag_ms,rms_deg\n";
  for (size_t i = 0; i < r.lags.size(); ++i) lag << r.lags[i] * 1e3 << ',' << r.rms_by_lag[i] * kDeg << '\n';

  // quantiles: the per-sample RMS over the joints (deg), the per-frame marker error (mm)
  constexpr int kQuantiles = 200;
  const std::vector<double> e0 = Quantiles(f.errors_zero.rms, kQuantiles);
  const std::vector<double> eb = Quantiles(f.errors_best.rms, kQuantiles);
  std::vector<double> m0, mb;
  if (f.markers_zero && f.markers_zero->frames > 0) {
    m0 = Quantiles(f.markers_zero->per_frame, kQuantiles);
    mb = Quantiles(f.markers_best->per_frame, kQuantiles);
  }
  std::ofstream cdf(config.out + "/fidelity_cdf.csv");
  cdf << "quantile,joint_rms_lag0_deg,joint_rms_best_deg,marker_lag0_mm,marker_best_mm\n";
  for (int i = 0; i <= kQuantiles; ++i) {
    cdf << static_cast<double>(i) / kQuantiles << ',' << e0[i] * kDeg << ',' << eb[i] * kDeg << ',';
    if (!m0.empty()) cdf << m0[i] * 1e3 << ',' << mb[i] * 1e3;
    else cdf << ',';
    cdf << '\n';
  }
  return lines;
}

/// The full path of `program` on PATH, or "".
std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (!dir.empty() && ::access((dir + "/" + program).c_str(), X_OK) == 0) return dir + "/" + program;
  }
  return "";
}

/// Runs argv[0] with `args`, its output into `log`; its exit status (128 + signal when killed).
int RunLogged(std::vector<std::string> args, const std::string& log) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start " + args[0]);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    execv(argv[0], argv.data());
    std::perror(argv[0]);
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// The clip: mimic-render --recording (the plant beside the performer) of the recording's first
/// --clip-seconds into out/clip.mp4, and out/clip.json saying what it shows or why there is none.
/// Returns the line for the summary.
std::string WriteClip(const ReportConfig& config) {
  const std::string video = config.out + "/clip.mp4", log = config.out + "/clip.log";
  std::filesystem::remove(video);
  std::string reason, render = config.render;
  if (!config.clip) {
    reason = "not asked for (--clip=false)";
  } else if (render.empty()) {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    const std::filesystem::path beside = self.parent_path() / "mimic-render";
    render = !ec && ::access(beside.c_str(), X_OK) == 0 ? beside.string() : FindOnPath("mimic-render");
    if (render.empty()) {
      reason = "mimic-render is neither beside mimic-report nor on PATH (it is built where the EGL and OSMesa headers "
               "are: libegl-dev, libosmesa6-dev)";
    }
  } else if (::access(render.c_str(), X_OK) != 0) {
    reason = "--render " + render + ": not an executable";
  }
  if (reason.empty()) {
    char seconds[32];
    std::snprintf(seconds, sizeof(seconds), "%g", config.clip_seconds);
    const int rc = RunLogged({render, "--recording", config.in, "--out", video, "--duration", seconds, "--preset", "veryfast"}, log);
    if (rc != 0) {
      // mimic-render's own message (its last line naming itself): what is missing and how to get it
      std::ifstream in(log);
      std::string last;
      for (std::string line; std::getline(in, line);) {
        if (line.rfind("mimic-render: ", 0) == 0) last = line.substr(14);
      }
      reason = "mimic-render failed (exit " + std::to_string(rc) + ")" + (last.empty() ? "" : ": " + last);
    }
  }
  std::filesystem::remove(log);
  std::ofstream json(config.out + "/clip.json");
  if (!reason.empty()) {
    json << "{\"available\": false, \"reason\": " << JsonString(reason) << "}\n";
    return "no clip: " + reason;
  }
  json << "{\"available\": true, \"file\": \"clip.mp4\", \"seconds\": " << config.clip_seconds << "}\n";
  return "clip.mp4: the recording's first " + std::to_string(static_cast<int>(std::ceil(config.clip_seconds))) +
         " s, the plant beside the performer (mimic-render)";
}

int RunPlots(const ReportConfig& config, const std::string& out_dir) {
  std::vector<std::string> args = {config.python, config.script, "--dir", out_dir, "--joints", config.joints};
  if (!config.title.empty()) {
    args.push_back("--title");
    args.push_back(config.title);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start " + config.python);
  if (pid == 0) {
    execv(argv[0], argv.data());
    std::perror(argv[0]);
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int Run(const ReportConfig& config) {
  if (config.info) {
    PrintInfo(config.in, ReadRecording(config.in, nullptr));
    return 0;
  }
  // the joints to plot, checked against DB's names
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  std::vector<std::string> all_joints;
  for (const auto& j : db.joints()) all_joints.push_back(j.name);
  std::stringstream list(config.joints);
  for (std::string name; std::getline(list, name, ',');) {
    if (!name.empty() && db.JointIndex(name) < 0) {
      throw std::invalid_argument("--joints: DB has no joint '" + name + "' (sim/db/README.md lists them)");
    }
  }

  std::filesystem::create_directories(config.out);
  std::map<std::string, std::unique_ptr<TopicTable>> tables;
  std::map<std::string, std::string> csv_names;
  mt::ForEachTopic([&](auto topic, std::string_view name, std::string_view) {
    using T = typename decltype(topic)::type;
    const std::string csv = std::string(name) + ".csv";
    tables[mt::CdrCodec<T>().type_name()] = std::make_unique<Table<T>>(config.out + "/" + csv, all_joints);
    csv_names[mt::CdrCodec<T>().type_name()] = csv;
  });
  const Contents c = ReadRecording(config.in, &tables);

  // summary.json: what the page says about the recording
  std::ofstream json(config.out + "/summary.json");
  json << "{\n  \"recording\": " << JsonString(std::filesystem::absolute(config.in).string()) << ",\n";
  json << "  \"title\": " << JsonString(config.title.empty() ? std::filesystem::path(config.in).filename().string()
                                                             : config.title)
       << ",\n";
  json << "  \"file_size\": " << c.file_size << ",\n  \"records\": " << c.records
       << ",\n  \"ignored_bytes\": " << c.ignored_bytes << ",\n  \"undecodable\": " << c.undecodable
       << ",\n  \"duration_s\": " << static_cast<double>(c.last_ns - c.first_ns) * 1e-9 << ",\n  \"sessions\": [";
  for (size_t i = 0; i < c.sessions.size(); ++i) {
    const auto& s = c.sessions[i];
    json << (i ? ",\n" : "\n") << "    {\"start\": " << JsonString(RealtimeText(s.realtime_ns))
         << ", \"host\": " << JsonString(s.host) << ", \"domain\": " << s.domain
         << ", \"transport\": " << JsonString(s.transport) << ", \"command\": " << JsonString(s.command) << "}";
  }
  json << "\n  ],\n  \"topics\": [";
  bool first = true;
  for (const auto& [topic, n] : c.samples) {
    const std::string type = c.types.at(topic);
    const auto csv = csv_names.find(PlainTypeName(type));
    json << (first ? "\n" : ",\n") << "    {\"topic\": " << JsonString(topic) << ", \"type\": " << JsonString(type)
         << ", \"samples\": " << n << ", \"csv\": " << JsonString(csv == csv_names.end() ? "" : csv->second) << "}";
    first = false;
  }
  json << "\n  ],\n  \"joints\": " << JsonString(config.joints) << "\n}\n";
  json.close();
  tables.clear();  // flush the CSV files

  std::printf("mimic-report: %s: %zu sessions, %.1f s; CSV files in %s\n", config.in.c_str(), c.sessions.size(),
              static_cast<double>(c.last_ns - c.first_ns) * 1e-9, config.out.c_str());
  for (const std::string& line : WriteFidelity(config, db)) std::printf("mimic-report: fidelity: %s\n", line.c_str());
  if (c.ignored_bytes > 0) {
    std::printf("mimic-report: ignored %llu bytes of a partial last record\n",
                static_cast<unsigned long long>(c.ignored_bytes));
  }
  if (!config.plots) return 0;
  std::printf("mimic-report: %s\n", WriteClip(config).c_str());
  const int rc = RunPlots(config, config.out);
  if (rc != 0) {
    std::cerr << "mimic-report: " << config.script << " failed (exit " << rc << ")\n";
    return 1;
  }
  std::printf("mimic-report: %s/index.html\n", config.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ReportConfig config;
  mn::Flags flags("mimic-report",
                  "Turns a mimic-record recording into CSV tables, the fidelity figures (robot vs performer per "
                  "joint at lag 0 and the best lag, marker error of the robot's posture), PNG plots (latency CDF and "
                  "time series per stage, marker residual and solver iterations per frame, joint targets vs plant "
                  "angles, performer vs robot, the error CDF) and an index.html with a clip of the robot beside the performer "
                  "(mimic-render, when it and ffmpeg are there); --info describes the recording.");
  flags.String("in", &config.in, "recording written by mimic-record");
  flags.String("out", &config.out, "folder for the report (created)");
  flags.String("joints", &config.joints, "joints to plot, comma-separated DB names");
  flags.Bool("info", &config.info, "only describe the recording: sessions, topics, counts, a partial tail");
  flags.Bool("plots", &config.plots, "draw the plots and the page (--plots=false: CSV files only)");
  flags.String("python", &config.python, "python3 with matplotlib (Debian's python3-matplotlib)");
  flags.String("script", &config.script, "the plotting script");
  flags.String("title", &config.title, "title of the page (default: the recording's file name)");
  flags.String("model", &config.model,
               "performer model for the marker error of the robot's posture (default: the recording's mimic/model)");
  flags.Double("lag-max", &config.fidelity.lag_max, "fidelity: the largest lag searched, s", 0, 10);
  flags.Bool("clip", &config.clip, "a video clip on the page: the plant beside the performer, by mimic-render (--clip=false: none)");
  flags.Double("clip-seconds", &config.clip_seconds, "the clip's length: the recording's first seconds", 0.5, 600);
  flags.String("render", &config.render, "mimic-render for the clip (default: the one beside mimic-report, else on PATH)");
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
    config.Validate();
  } catch (const std::exception& e) {
    std::cerr << "mimic-report: " << e.what() << "\n";
    return 2;
  }
  try {
    return Run(config);
  } catch (const std::exception& e) {
    std::cerr << "mimic-report: " << e.what() << "\n";
    return 1;
  }
}
