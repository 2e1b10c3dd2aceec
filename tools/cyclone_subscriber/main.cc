// mimic-cyclone-subscriber: an external program that subscribes to mimic's topics with Eclipse Cyclone
// DDS (not Fast DDS, which mimic itself uses), from types that Cyclone's idlc compiled out of the same
// idl/*.idl files. It knows nothing of mimic's code: only the topic names, the types and the QoS
// documented in README.md, "Topics". It prints joint commands and latency records (or any mimic topic),
// for people (--format text) or as one canonical line of every field per sample (--format values),
// which the interop test compares with what Fast DDS delivered.
//
//   export CYCLONEDDS_URI=file://$PWD/tools/cyclone_subscriber/cyclonedds-loopback.xml
//   mimic-cyclone-subscriber --domain 0 --topics joint_command,latency --every 20
//
// --ros2-names subscribes to the ROS 2 spelling of the same topics (rt/mimic/..., type names
// mimic_msgs::msg::dds_::JointCommand_), which mimic's nodes publish with MIMIC_ROS2_NAMES=1.
#include <atomic>
#include <cinttypes>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <time.h>

#include "body_pose.h"
#include "dds/dds.h"
#include "joint_command.h"
#include "latency_record.h"
#include "marker_frame.h"
#include "performer_model.h"
#include "plant_state.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

// DB's joints in mimic's order (sim/db/README.md), for the text format.
const char* const kJointNames[30] = {
    "waist_pitch",     "waist_roll",     "waist_yaw",      "neck_pitch",      "neck_roll",      "neck_yaw",
    "l_eye_pan",       "l_eye_tilt",     "r_eye_pan",      "r_eye_tilt",      "l_shoulder_flex", "l_shoulder_abd",
    "l_shoulder_rot",  "l_elbow",        "l_wrist_flex",   "l_wrist_dev",     "r_shoulder_flex", "r_shoulder_abd",
    "r_shoulder_rot",  "r_elbow",        "r_wrist_flex",   "r_wrist_dev",     "l_hip_flex",     "l_hip_abd",
    "l_knee",          "l_ankle",        "r_hip_flex",     "r_hip_abd",       "r_knee",         "r_ankle"};

struct Options {
  int domain = 0;
  std::vector<std::string> topics = {"joint_command", "latency"};
  bool ros2_names = false;
  bool values = false;   // --format values
  long count = 0;        // stop once every topic has this many samples, the model 1 (0: never)
  double duration = 0;   // stop after this long, s (0: never)
  long every = 1;        // text format: print every Nth sample of a topic
};

void Usage(FILE* out) {
  std::fprintf(out,
               "usage: mimic-cyclone-subscriber [--domain N] [--topics LIST] [--format text|values] [--every N]\n"
               "                                [--count N] [--duration S] [--ros2-names]\n"
               "Subscribes to mimic's topics with Eclipse Cyclone DDS and prints their samples.\n"
               "  --domain N        DDS domain id (default 0)\n"
               "  --topics LIST     comma-separated: markers, body_pose, joint_command, plant_state, latency, model\n"
               "                    (default joint_command,latency)\n"
               "  --format F        text (for people, default) or values (every field, one line per sample)\n"
               "  --every N         text format: print every Nth sample of each topic (default 1)\n"
               "  --count N         exit once every topic has N samples, the model 1 (exit 0); with --duration,\n"
               "                    exit 3 if they did not come in time\n"
               "  --duration S      exit after S seconds\n"
               "  --ros2-names      ROS 2 names: topics rt/mimic/..., types mimic_msgs::msg::dds_::<Name>_\n"
               "  -h, --help        this text\n"
               "Network: Cyclone reads its configuration from $CYCLONEDDS_URI (see cyclonedds-loopback.xml).\n");
}

bool ParseArgs(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "mimic-cyclone-subscriber: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    auto number = [&](const char* text, double lo, double hi) {
      char* end = nullptr;
      const double v = std::strtod(text, &end);
      if (!end || *end || v < lo || v > hi) {
        std::fprintf(stderr, "mimic-cyclone-subscriber: %s: expected a number in [%g, %g], got '%s'\n", a.c_str(), lo,
                     hi, text);
        std::exit(2);
      }
      return v;
    };
    if (a == "--domain") {
      o.domain = static_cast<int>(number(value(), 0, 230));
    } else if (a == "--topics") {
      o.topics.clear();
      std::string list = value();
      for (size_t start = 0; start <= list.size();) {
        const size_t comma = list.find(',', start);
        const std::string t = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (!t.empty()) o.topics.push_back(t);
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    } else if (a == "--format") {
      const std::string f = value();
      if (f != "text" && f != "values") {
        std::fprintf(stderr, "mimic-cyclone-subscriber: --format: expected text or values, got '%s'\n", f.c_str());
        std::exit(2);
      }
      o.values = f == "values";
    } else if (a == "--every") {
      o.every = static_cast<long>(number(value(), 1, 1e9));
    } else if (a == "--count") {
      o.count = static_cast<long>(number(value(), 0, 1e12));
    } else if (a == "--duration") {
      o.duration = number(value(), 0, 1e7);
    } else if (a == "--ros2-names") {
      o.ros2_names = true;
    } else if (a == "-h" || a == "--help") {
      Usage(stdout);
      std::exit(0);
    } else {
      std::fprintf(stderr, "mimic-cyclone-subscriber: unknown argument '%s'\n", a.c_str());
      Usage(stderr);
      return false;
    }
  }
  return true;
}

// ---- canonical lines of every field (--format values); doubles with 17 digits (exact round trip)

void Put(std::string& s, const char* format, ...) __attribute__((format(printf, 2, 3)));
void Put(std::string& s, const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  s += buf;
}
void PutDoubles(std::string& s, const char* name, const double* v, uint32_t n) {
  Put(s, " %s=", name);
  for (uint32_t i = 0; i < n; ++i) Put(s, i ? ",%.17g" : "%.17g", v[i]);
}
void PutStamps(std::string& s, const mimic_msgs_msg_StageStamps& t) {
  Put(s, " stamps=%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64, t.capture_ns,
      t.publish_ns, t.ik_start_ns, t.ik_done_ns, t.limiter_done_ns, t.plant_receive_ns, t.plant_apply_ns);
}
uint32_t Joints(uint32_t n) { return n < 32 ? n : 32; }

std::string Values(const mimic_msgs_msg_MarkerFrame& m) {
  std::string s;
  Put(s, "markers seq=%" PRIu64 " frame=%" PRIu64 " loop=%" PRIu32 " model_seq=%" PRIu64 " rate_hz=%.17g", m.seq,
      m.frame, m.loop, m.model_seq, m.rate_hz);
  PutStamps(s, m.stamps);
  Put(s, " num_markers=%" PRIu32, m.num_markers);
  for (uint32_t i = 0; i < m.num_markers && i < 128; ++i) {
    const auto& k = m.markers[i];
    Put(s, " m%u=%.17g,%.17g,%.17g,%d,%" PRId64, i, k.p_world[0], k.p_world[1], k.p_world[2], k.visible ? 1 : 0,
        k.strobe_offset_ns);
  }
  return s;
}
std::string Values(const mimic_msgs_msg_BodyPose& p) {
  std::string s;
  Put(s, "body_pose seq=%" PRIu64 " source_seq=%" PRIu64, p.seq, p.source_seq);
  PutStamps(s, p.stamps);
  PutDoubles(s, "r_world_body", p.r_world_body, 3);
  PutDoubles(s, "q_world_body", p.q_world_body, 4);
  PutDoubles(s, "p_world_body", p.p_world_body, 3);
  Put(s, " num_joints=%" PRIu32, p.num_joints);
  PutDoubles(s, "joint_angles", p.joint_angles, Joints(p.num_joints));
  Put(s, " residual=%.17g,%.17g,%.17g markers_used=%" PRIu32 " iterations=%" PRIu32 " solve_ns=%" PRId64
         " status=%u frames_dropped=%" PRIu64 " flipped=%" PRIu32 " flips=%" PRIu64,
      p.residual_median, p.residual_rms, p.residual_max, p.markers_used, p.iterations, p.solve_ns, p.status,
      p.frames_dropped, p.flipped, p.flips);
  return s;
}
std::string Values(const mimic_msgs_msg_JointCommand& c) {
  std::string s;
  Put(s, "joint_command seq=%" PRIu64 " source_seq=%" PRIu64 " pose_seq=%" PRIu64, c.seq, c.source_seq, c.pose_seq);
  PutStamps(s, c.stamps);
  Put(s, " period_ns=%" PRId64 " num_joints=%" PRIu32, c.period_ns, c.num_joints);
  PutDoubles(s, "position", c.position, Joints(c.num_joints));
  PutDoubles(s, "velocity", c.velocity, Joints(c.num_joints));
  Put(s, " status=%u saturated=%" PRIu32 " saturations=%" PRIu64, c.status, c.saturated, c.saturations);
  return s;
}
std::string Values(const mimic_msgs_msg_PlantState& p) {
  std::string s;
  Put(s, "plant_state seq=%" PRIu64 " tick_ns=%" PRId64 " wake_ns=%" PRId64 " sim_time=%.17g command_seq=%" PRIu64
         " source_seq=%" PRIu64,
      p.seq, p.tick_ns, p.wake_ns, p.sim_time, p.command_seq, p.source_seq);
  PutStamps(s, p.stamps);
  Put(s, " holding=%d transition=%d transitions=%" PRIu64 " num_joints=%" PRIu32, p.holding ? 1 : 0,
      p.transition ? 1 : 0, p.transitions, p.num_joints);
  const uint32_t n = Joints(p.num_joints);
  PutDoubles(s, "position", p.position, n);
  PutDoubles(s, "velocity", p.velocity, n);
  PutDoubles(s, "torque", p.torque, n);
  PutDoubles(s, "reference", p.reference, n);
  PutDoubles(s, "tracking_error", p.tracking_error, n);
  Put(s, " tracking_error_rms=%.17g missed_deadlines=%" PRIu64 " torque_saturations=%" PRIu64
         " commands_received=%" PRIu64 " commands_clamped=%" PRIu64 " commands_rejected=%" PRIu64,
      p.tracking_error_rms, p.missed_deadlines, p.torque_saturations, p.commands_received, p.commands_clamped,
      p.commands_rejected);
  return s;
}
std::string Values(const mimic_msgs_msg_LatencyRecord& r) {
  std::string s;
  Put(s, "latency seq=%" PRIu64 " source_seq=%" PRIu64 " pose_seq=%" PRIu64 " command_seq=%" PRIu64
         " pd_tick=%" PRIu64 " superseded=%d",
      r.seq, r.source_seq, r.pose_seq, r.command_seq, r.pd_tick, r.superseded ? 1 : 0);
  PutStamps(s, r.stamps);
  return s;
}
std::string Values(const mimic_msgs_msg_PerformerModel& m) {
  std::string s;
  Put(s, "model seq=%" PRIu64 " stamp_ns=%" PRId64 " name=%s source=%s rate_hz=%.17g num_markers=%" PRIu32 " markers=",
      m.seq, m.stamp_ns, m.name, m.source, m.rate_hz, m.num_markers);
  for (uint32_t i = 0; i < m.num_markers && i < 128; ++i) Put(s, i ? ",%s:%d" : "%s:%d", m.markers[i].name, m.markers[i].part);
  // the model file's text: its length and FNV-1a hash
  uint64_t hash = 1469598103934665603ull;
  const size_t len = strnlen(m.model_yaml, sizeof(m.model_yaml));
  for (size_t i = 0; i < len; ++i) hash = (hash ^ static_cast<unsigned char>(m.model_yaml[i])) * 1099511628211ull;
  Put(s, " model_yaml_bytes=%zu model_yaml_fnv1a=%016" PRIx64, len, hash);
  return s;
}

// ---- lines for people (--format text)

double Ms(int64_t from, int64_t to) { return from && to ? static_cast<double>(to - from) * 1e-6 : 0.0; }

std::string Text(const mimic_msgs_msg_JointCommand& c) {
  std::string s;
  const char* status = c.status == mimic_msgs_msg_COMMAND_TRACKING  ? "tracking"
                       : c.status == mimic_msgs_msg_COMMAND_HOLDING ? "HOLDING"
                                                                    : "TRANSITION";
  Put(s, "joint_command %" PRIu64 " (frame %" PRIu64 ") %s", c.seq, c.source_seq, status);
  if (c.status == mimic_msgs_msg_COMMAND_TRACKING) {
    Put(s, ", capture->limited %.3f ms", Ms(c.stamps.capture_ns, c.stamps.limiter_done_ns));
  }
  Put(s, ", %d saturated, deg:", __builtin_popcount(c.saturated));
  for (uint32_t j = 0; j < Joints(c.num_joints); ++j) Put(s, " %.1f", c.position[j] * 180.0 / 3.14159265358979323846);
  return s;
}
std::string Text(const mimic_msgs_msg_LatencyRecord& r) {
  const auto& t = r.stamps;
  std::string s;
  Put(s,
      "latency frame %" PRIu64 " -> command %" PRIu64 " -> tick %" PRIu64 ": capture->applied %.3f ms = publish %.3f"
      " + to ik %.3f + solve %.3f + limiter %.3f + to plant %.3f + to tick %.3f%s",
      r.source_seq, r.command_seq, r.pd_tick, Ms(t.capture_ns, t.plant_apply_ns), Ms(t.capture_ns, t.publish_ns),
      Ms(t.publish_ns, t.ik_start_ns), Ms(t.ik_start_ns, t.ik_done_ns), Ms(t.ik_done_ns, t.limiter_done_ns),
      Ms(t.limiter_done_ns, t.plant_receive_ns), Ms(t.plant_receive_ns, t.plant_apply_ns),
      r.superseded ? " (superseded)" : "");
  return s;
}
std::string Text(const mimic_msgs_msg_MarkerFrame& m) {
  uint32_t visible = 0;
  for (uint32_t i = 0; i < m.num_markers && i < 128; ++i) visible += m.markers[i].visible;
  std::string s;
  Put(s, "markers %" PRIu64 " (trial frame %" PRIu64 ", loop %" PRIu32 "): %" PRIu32 "/%" PRIu32 " visible at %.1f Hz",
      m.seq, m.frame, m.loop, visible, m.num_markers, m.rate_hz);
  return s;
}
std::string Text(const mimic_msgs_msg_BodyPose& p) {
  std::string s;
  Put(s, "body_pose %" PRIu64 " (frame %" PRIu64 "): status %u, %" PRIu32 " iterations, residual median %.2f mm, "
         "solve %.3f ms, %" PRIu64 " flips",
      p.seq, p.source_seq, p.status, p.iterations, p.residual_median * 1e3, static_cast<double>(p.solve_ns) * 1e-6,
      p.flips);
  return s;
}
std::string Text(const mimic_msgs_msg_PlantState& p) {
  std::string s;
  Put(s, "plant_state tick %" PRIu64 " (sim %.3f s): %s, tracking error rms %.3f deg, %" PRIu64 " missed deadlines",
      p.seq, p.sim_time, p.holding ? "HOLDING" : p.transition ? "TRANSITION" : "tracking", p.tracking_error_rms * 180.0 / 3.14159265358979323846,
      p.missed_deadlines);
  return s;
}
std::string Text(const mimic_msgs_msg_PerformerModel& m) {
  std::string s;
  Put(s, "model %" PRIu64 ": \"%s\" from %s, %" PRIu32 " markers at %.1f Hz", m.seq, m.name, m.source, m.num_markers,
      m.rate_hz);
  return s;
}

// ---- one subscribed topic

struct Subscription {
  std::string name;            // short name
  dds_entity_t reader = 0;
  dds_entity_t condition = 0;
  long received = 0;
  uint32_t matched = 0;
  std::string (*print)(const void* sample, bool values) = nullptr;
};

template <class T>
std::string Print(const void* sample, bool values) {
  return values ? Values(*static_cast<const T*>(sample)) : Text(*static_cast<const T*>(sample));
}

struct TopicSpec {
  const char* name;
  const char* dds_name;
  const char* ros2_type;
  const dds_topic_descriptor_t* desc;
  std::string (*print)(const void*, bool);
};
const TopicSpec kTopics[] = {
    {"markers", "mimic/markers", "mimic_msgs::msg::dds_::MarkerFrame_", &mimic_msgs_msg_MarkerFrame_desc,
     Print<mimic_msgs_msg_MarkerFrame>},
    {"body_pose", "mimic/body_pose", "mimic_msgs::msg::dds_::BodyPose_", &mimic_msgs_msg_BodyPose_desc,
     Print<mimic_msgs_msg_BodyPose>},
    {"joint_command", "mimic/joint_command", "mimic_msgs::msg::dds_::JointCommand_", &mimic_msgs_msg_JointCommand_desc,
     Print<mimic_msgs_msg_JointCommand>},
    {"plant_state", "mimic/plant_state", "mimic_msgs::msg::dds_::PlantState_", &mimic_msgs_msg_PlantState_desc,
     Print<mimic_msgs_msg_PlantState>},
    {"latency", "mimic/latency", "mimic_msgs::msg::dds_::LatencyRecord_", &mimic_msgs_msg_LatencyRecord_desc,
     Print<mimic_msgs_msg_LatencyRecord>},
    {"model", "mimic/model", "mimic_msgs::msg::dds_::PerformerModel_", &mimic_msgs_msg_PerformerModel_desc,
     Print<mimic_msgs_msg_PerformerModel>},
};

// The reader QoS that matches mimic's writers (README.md, "Topics"): streams best effort keep last 1;
// latency reliable keep last 256; model reliable, transient local, keep last 1.
dds_qos_t* ReaderQos(const std::string& name) {
  dds_qos_t* qos = dds_create_qos();
  if (name == "latency") {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 256);
  } else if (name == "model") {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  } else {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  }
  return qos;
}

int64_t NowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!ParseArgs(argc, argv, opt)) return 2;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(opt.domain), nullptr, nullptr);
  if (participant < 0) {
    std::fprintf(stderr, "mimic-cyclone-subscriber: domain %d: %s (check $CYCLONEDDS_URI)\n", opt.domain,
                 dds_strretcode(-participant));
    return 1;
  }
  const dds_entity_t waitset = dds_create_waitset(participant);
  std::vector<Subscription> subs;
  std::vector<dds_topic_descriptor_t> ros2_descs;  // must outlive the topics
  ros2_descs.reserve(sizeof(kTopics) / sizeof(kTopics[0]));
  for (const std::string& want : opt.topics) {
    const TopicSpec* spec = nullptr;
    for (const auto& t : kTopics) {
      if (want == t.name) spec = &t;
    }
    if (!spec) {
      std::fprintf(stderr, "mimic-cyclone-subscriber: --topics: unknown topic '%s'\n", want.c_str());
      dds_delete(participant);
      return 2;
    }
    const dds_topic_descriptor_t* desc = spec->desc;
    std::string dds_name = spec->dds_name;
    if (opt.ros2_names) {
      // the same type under ROS 2's DDS name: a copy of idlc's descriptor with another m_typename
      const dds_topic_descriptor_t& d = *spec->desc;
      ros2_descs.push_back({d.m_size, d.m_align, d.m_flagset, d.m_nkeys, spec->ros2_type, d.m_keys, d.m_nops, d.m_ops,
                            d.m_meta, d.type_information, d.type_mapping, d.restrict_data_representation});
      desc = &ros2_descs.back();
      dds_name = "rt/" + dds_name;
    }
    const dds_entity_t topic = dds_create_topic(participant, desc, dds_name.c_str(), nullptr, nullptr);
    dds_qos_t* qos = ReaderQos(spec->name);
    const dds_entity_t reader = topic < 0 ? topic : dds_create_reader(participant, topic, qos, nullptr);
    dds_delete_qos(qos);
    if (reader < 0) {
      std::fprintf(stderr, "mimic-cyclone-subscriber: %s: %s\n", dds_name.c_str(), dds_strretcode(-reader));
      dds_delete(participant);
      return 1;
    }
    Subscription s;
    s.name = spec->name;
    s.reader = reader;
    s.condition = dds_create_readcondition(reader, DDS_ANY_STATE);
    s.print = spec->print;
    dds_waitset_attach(waitset, s.condition, static_cast<dds_attach_t>(subs.size()));
    subs.push_back(s);
    std::printf("# subscribed %s type %s\n", dds_name.c_str(), desc->m_typename);
  }
  std::fflush(stdout);

  const int64_t start = NowNs();
  const int64_t stop = opt.duration > 0 ? start + static_cast<int64_t>(opt.duration * 1e9) : INT64_MAX;
  constexpr int kBatch = 16;
  void* samples[kBatch];
  dds_sample_info_t infos[kBatch];
  bool counts_reached = false;
  while (!g_stop.load() && NowNs() < stop) {
    dds_attach_t triggered[8];
    dds_waitset_wait(waitset, triggered, 8, DDS_MSECS(100));
    for (auto& s : subs) {
      // matches, so that a test knows when the writers see this program
      dds_subscription_matched_status_t m;
      if (dds_get_subscription_matched_status(s.reader, &m) == DDS_RETCODE_OK && m.current_count != s.matched) {
        s.matched = m.current_count;
        std::printf("# matched %s %u\n", s.name.c_str(), s.matched);
      }
      for (;;) {
        std::memset(samples, 0, sizeof(samples));
        const dds_return_t n = dds_take(s.reader, samples, infos, kBatch, kBatch);
        if (n <= 0) break;
        for (dds_return_t i = 0; i < n; ++i) {
          if (!infos[i].valid_data) continue;
          ++s.received;
          if (opt.values || (s.received - 1) % opt.every == 0) std::printf("%s\n", s.print(samples[i], opt.values).c_str());
        }
        dds_return_loan(s.reader, samples, n);
      }
    }
    std::fflush(stdout);
    if (opt.count > 0) {
      counts_reached = true;
      // the model comes once (on change): one is all there is
      for (const auto& s : subs) counts_reached = counts_reached && s.received >= (s.name == "model" ? 1 : opt.count);
      if (counts_reached) break;
    }
  }
  for (const auto& s : subs) std::printf("# received %s %ld\n", s.name.c_str(), s.received);
  std::fflush(stdout);
  dds_delete(participant);
  return opt.count > 0 && !counts_reached ? 3 : 0;
}
