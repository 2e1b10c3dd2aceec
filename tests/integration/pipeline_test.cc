// The whole pipeline as real processes over DDS (loopback, one host): mimic-plant,
// mimic-limiter, mimic-ik and mimic-replayer on the bundled synthetic clip for 10 s, watched by a
// DDS subscriber of this test.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "core/capture/c3d_writer.h"
#include "core/fidelity/fidelity.h"
#include "core/kinematics/kinematic_model.h"
#include "core/synthetic/synthetic_performer.h"
#include "sim/planning/collision_checker.h"
#include "sim/planning/joint_clip.h"
#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/participant.h"
#include "nodes/topics.h"

namespace mimic::nodes {
namespace {

constexpr int kDomain = 121;
constexpr double kReplaySeconds = 10.0;
constexpr double kTrackingRmsLimit = 2.0 * M_PI / 180.0;  // after the first second
constexpr double kLimitTolerance = 1e-9;            // rad
// The plant's status lines' fidelity (each over its period), pooled, against the whole run's from
// this test's own recording (core/fidelity, as mimic-fidelity computes it): the windows differ (the
// lines tile the run only roughly), so agreement is to this fraction.
constexpr double kFidelityAgreement = 0.35;

const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin/";
const std::string kData = std::string(MIMIC_BINARY_DIR) + "/data/synthetic/";

struct Process {
  std::string name;
  pid_t pid = -1;
  std::string log;
  int status = -1;
};

// Starts mimic-`name` with `args`, its output in a log of its own (`label`: a second process of the
// same node, e.g. "ik-standby").
Process Start(const std::string& name, const std::vector<std::string>& args, const std::string& label = "") {
  Process p{label.empty() ? name : label, -1,
            ::testing::TempDir() + "/pipeline_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() +
                "_" + (label.empty() ? name : label) + ".log",
            -1};
  std::vector<std::string> argv_s{kBin + "mimic-" + name};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  p.pid = fork();
  if (p.pid == 0) {
    // the child dies with the test, whatever way the test ends
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(p.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  EXPECT_GT(p.pid, 0) << "cannot start " << argv[0];
  return p;
}

// Waits for the process to exit within `seconds`; false if it is still running.
bool WaitExit(Process& p, double seconds) {
  const int64_t deadline = MonotonicNs() + SecondsToNs(seconds);
  while (MonotonicNs() < deadline) {
    if (waitpid(p.pid, &p.status, WNOHANG) == p.pid) return true;
    SleepUntilNs(MonotonicNs() + 20'000'000);
  }
  return false;
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The last line of `log` that starts with `prefix` (a node's summary is its last line); the test
// fails when there is none.
std::string LastLine(const std::string& log, const std::string& prefix) {
  std::istringstream in(log);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) last = line;
  }
  if (last.empty()) ADD_FAILURE() << "no line starting '" << prefix << "' in:\n" << log;
  return last;
}

// The number before `what` in `line` ("12 poses dropped": Count(line, "poses dropped") is 12).
uint64_t Count(const std::string& line, const std::string& what) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("([0-9]+) " + what))) {
    ADD_FAILURE() << "no '<number> " << what << "' in: " << line;
    return 0;
  }
  return std::stoull(m[1].str());
}

// Frames that did not reach the plant, as the nodes counted them (their summary lines). `certain`
// are frames that cannot have reached it: dropped or lost before the ik solved them (or before its
// first), poses lost on the way to the limiter or overwritten in its newest-pose slot, poses it
// rejected or found out of order, and the poses a planned transition consumed (the pose that
// starts it and those during it: the plant plays the transition, not them); commands the plant
// rejected. `possible` may have been frames or not: commands lost on the way to the plant (held and
// transition commands carry no frame), poses whose transition could not be planned.
struct Drops {
  uint64_t certain = 0, possible = 0;
  std::string detail;
};
// The number after `what` in `line` ("first pose 3": After(line, "first pose") is 3).
uint64_t After(const std::string& line, const std::string& what) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex(what + " ([0-9]+)"))) {
    ADD_FAILURE() << "no '" << what << " <number>' in: " << line;
    return 0;
  }
  return std::stoull(m[1].str());
}

// `published`: the samples the first node of the chain was given (markers for the ik, or poses
// for the limiter when there is no ik). Each node's head and tail count too: the samples before
// its first (published before its reader had matched) and after its last (not taken before it
// stopped).
Drops CountedDrops(uint64_t published, const std::string& ik_log, const std::string& limiter_log,
                   const std::string& plant_log) {
  Drops d;
  uint64_t poses = published;  // what the limiter was given
  if (!ik_log.empty()) {
    const std::string ik = LastLine(ik_log, "mimic-ik: ");
    const uint64_t last = After(ik, "last frame");
    d.certain += After(ik, "first frame") + Count(ik, "frames dropped") + Count(ik, "out of order") +
                 (published > last ? published - 1 - last : 0);
    poses = Count(ik, "poses,");
    d.detail += ik + "\n";
  }
  const std::string lim = LastLine(limiter_log, "mimic-limiter: ");
  const uint64_t last_pose = After(lim, "last pose");
  d.certain += After(lim, "first pose") + (poses > last_pose ? poses - 1 - last_pose : 0);
  d.certain += Count(lim, "poses dropped") + Count(lim, "rejected") + Count(lim, "out of order") +
               Count(lim, "transitions \\(") + Count(lim, "poses during them");
  d.possible += Count(lim, "failed plans");
  const std::string plant = LastLine(plant_log, "mimic-plant: ");
  d.certain += Count(plant, "rejected");
  d.possible += Count(plant, "lost");
  d.detail += lim.substr(0, 300) + "\n" + plant;
  return d;
}

// Stops the nodes on SIGINT, as a user's Ctrl-C does; one that does not stop within 10 s is killed
// and reported.
void StopNodes(std::vector<Process>& nodes) {
  for (Process& p : nodes) kill(p.pid, SIGINT);
  for (Process& p : nodes) {
    if (!WaitExit(p, 10.0)) {
      kill(p.pid, SIGKILL);
      WaitExit(p, 5.0);
      ADD_FAILURE() << p.name << " did not stop on SIGINT; log:\n" << Read(p.log);
    }
  }
}

// `args` and the flags that put a node on DDS domain `domain` over shared memory.
std::vector<std::string> OnDomain(int domain, std::vector<std::string> args) {
  for (const std::string& a : {std::string("--domain"), std::to_string(domain), std::string("--transport"),
                               std::string("shm")}) {
    args.push_back(a);
  }
  return args;
}

// The end of a run: waits up to `timeout` s for the replayer to end by itself, gives the last
// commands `settle` s to reach the plant, stops the other nodes (StopNodes) and kills a replayer
// that did not end. True when the replayer ended by itself.
bool EndRun(Process& replayer, std::vector<Process>& nodes, double timeout, double settle) {
  const bool ended = WaitExit(replayer, timeout);
  SleepUntilNs(MonotonicNs() + SecondsToNs(settle));
  StopNodes(nodes);
  if (!ended) {
    kill(replayer.pid, SIGKILL);
    WaitExit(replayer, 5.0);
  }
  return ended;
}

TEST(Pipeline, FourProcessesOnTheBundledClip) {
  ASSERT_EQ(access((kData + "performer.yaml").c_str(), R_OK), 0) << "the build generates " << kData;
  const KinematicModel db = KinematicModel::Db();

  // this test's own subscriber: latency records, joint commands, plant states
  ParticipantOptions o;
  o.domain = kDomain;
  o.name = "pipeline-test";
  Participant participant(o);
  std::mutex mutex;
  std::vector<msg::LatencyRecord> records;
  std::vector<std::pair<uint64_t, double>> tracking;  // (tick, rms)
  uint64_t commands = 0, outside_limits = 0;
  std::string first_outside;
  Reader<LatencyTopic> latency(participant, [&](const msg::LatencyRecord& r, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    records.push_back(r);
  });
  Reader<JointCommandTopic> command_reader(participant, [&](const msg::JointCommand& c, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    ++commands;
    for (int j = 0; j < db.num_joints(); ++j) {
      const double q = c.position()[j];
      if (q < db.joint(j).lower - kLimitTolerance || q > db.joint(j).upper + kLimitTolerance) {
        if (!outside_limits++) first_outside = db.joint(j).name + " = " + std::to_string(q);
      }
    }
  });
  // the performer (body poses) and the robot (plant states from the first tick applying a tracking
  // command) for fidelity, as mimic-fidelity reads a recording
  JointSeriesBuilder performer(db.num_joints()), robot(db.num_joints());
  bool robot_tracking = false;
  Reader<PlantStateTopic> state_reader(participant, [&](const msg::PlantState& s, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!s.holding() && !s.transition() && s.source_seq() > 0) tracking.emplace_back(s.seq(), s.tracking_error_rms());
    robot_tracking = robot_tracking || (s.stamps().capture_ns() != 0 && !s.transition());
    if (robot_tracking) robot.Add(s.tick_ns(), std::span<const double>(s.position().data(), db.num_joints()));
  });
  Reader<BodyPoseTopic> pose_reader(participant, [&](const msg::BodyPose& p, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    if (p.status() != msg::POSE_FAILED && p.stamps().capture_ns() != 0) {
      performer.Add(p.stamps().capture_ns(), std::span<const double>(p.joint_angles().data(), db.num_joints()));
    }
  });

  std::vector<Process> nodes;
  nodes.push_back(Start("plant", OnDomain(kDomain, {"--status-period", "2"})));
  nodes.push_back(Start("limiter", OnDomain(kDomain, {"--status-period", "2"})));
  nodes.push_back(Start(
      "ik", OnDomain(kDomain, {"--model", kData + "performer.yaml", "--strobe-correction", "--status-period", "2"})));
  Process replayer =
      Start("replayer", OnDomain(kDomain, {"--trial", kData + "dance.c3d", "--model", kData + "performer.yaml",
                                           "--noise-mm", "0.2", "--occlusion", "0.02", "--seconds",
                                           std::to_string(kReplaySeconds), "--wait", "20", "--status-period", "2"}));

  // the replay ends by itself; then every other node stops cleanly on SIGINT
  const bool replay_ended = EndRun(replayer, nodes, kReplaySeconds + 40.0, 0.5);
  ASSERT_TRUE(replay_ended) << "the replayer did not finish; log:\n" << Read(replayer.log);
  nodes.push_back(replayer);
  for (const Process& p : nodes) {
    EXPECT_TRUE(WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0)
        << p.name << " exit status " << p.status << "; log:\n" << Read(p.log);
  }

  // frames the replayer published, from its last line
  std::smatch m;
  const std::string rlog = Read(replayer.log);
  ASSERT_TRUE(std::regex_search(rlog, m, std::regex("published ([0-9]+) frames, ([0-9]+) refused"))) << rlog;
  const uint64_t published = std::stoull(m[1]) + std::stoull(m[2]);
  EXPECT_GE(published, static_cast<uint64_t>(0.9 * kReplaySeconds * 4600.0 / 48.0));

  std::lock_guard<std::mutex> lock(mutex);
  // every frame reaches the plant (by sequence number), with every stage stamp in order
  std::set<uint64_t> reached, complete;
  for (const msg::LatencyRecord& r : records) {
    reached.insert(r.source_seq());
    const auto& s = r.stamps();
    const int64_t chain[] = {s.capture_ns(),     s.publish_ns(),       s.ik_start_ns(),   s.ik_done_ns(),
                             s.limiter_done_ns(), s.plant_receive_ns(), s.plant_apply_ns()};
    bool ordered = chain[0] > 0;
    for (int i = 1; i < 7; ++i) ordered &= chain[i] >= chain[i - 1];
    if (ordered) complete.insert(r.source_seq());
  }
  RecordProperty("frames_published", std::to_string(published));
  RecordProperty("frames_reached_plant", std::to_string(reached.size()));
  std::string missing;  // the first frames that did not reach the plant, for the message
  for (uint64_t k = 0, shown = 0; k < published && shown < 20; ++k) {
    if (!reached.count(k)) missing += (shown++ ? ", " : "") + std::to_string(k);
  }
  // every frame either reached the plant or was counted by the node that lost it
  const uint64_t not_reached = published - std::min<uint64_t>(published, reached.size());
  const Drops drops = CountedDrops(published, Read(nodes[2].log), Read(nodes[1].log), Read(nodes[0].log));
  EXPECT_GE(not_reached, drops.certain) << "frames counted as dropped reached the plant:\n" << drops.detail;
  EXPECT_LE(not_reached, drops.certain + drops.possible)
      << "frames neither reached the plant nor were counted; first missing: " << missing << "\n" << drops.detail;
  EXPECT_GE(reached.size(), published / 2) << "most frames reach the plant";
  EXPECT_EQ(complete.size(), reached.size()) << "records with all stamps in order";

  // no command outside DB's limits
  EXPECT_GT(commands, published / 2);
  EXPECT_EQ(outside_limits, 0u) << "first: " << first_outside;

  // tracking error after the first second of tracking (420 ticks)
  ASSERT_FALSE(tracking.empty());
  const uint64_t first_tick = tracking.front().first;
  double sum = 0.0;
  int n = 0;
  for (const auto& [tick, rms] : tracking) {
    if (tick < first_tick + 420) continue;
    sum += rms * rms;
    ++n;
  }
  ASSERT_GT(n, 1000);
  const double rms = std::sqrt(sum / n);
  RecordProperty("tracking_rms_deg", std::to_string(rms * 180.0 / M_PI));
  EXPECT_LT(rms, kTrackingRmsLimit);
  std::printf("pipeline: %llu frames published, %zu reached the plant (missing: %s), %zu with all stamps in "
              "order, %llu commands, tracking RMS %.3f deg\n",
              static_cast<unsigned long long>(published), reached.size(), missing.empty() ? "none" : missing.c_str(),
              complete.size(), static_cast<unsigned long long>(commands), rms * 180.0 / M_PI);

  // the plant's status lines carry the robot's fidelity against the performer (issue 12), near the
  // figure of the whole run
  const std::string plant_log = Read(nodes[0].log);
  const std::regex fidelity_re("fidelity lag 0 RMS ([0-9.]+) deg, best lag ([0-9]+) ms");
  double sum_sq = 0.0;
  int lines = 0;
  for (auto it = std::sregex_iterator(plant_log.begin(), plant_log.end(), fidelity_re); it != std::sregex_iterator();
       ++it) {
    const double line_rms = std::stod((*it)[1]) * M_PI / 180.0;
    const double lag_ms = std::stod((*it)[2]);
    EXPECT_LE(lag_ms, 300.0) << it->str();
    sum_sq += line_rms * line_rms;
    ++lines;
  }
  ASSERT_GE(lines, 2) << "status lines with a fidelity figure; plant log:\n" << plant_log;
  const FidelityReport report = CompareJointSeries(db, performer.Build(), robot.Build(), MocapJoints(db));
  const double whole_run = report.at_zero.overall.rms, from_lines = std::sqrt(sum_sq / lines);
  RecordProperty("fidelity_rms0_deg", std::to_string(whole_run * 180.0 / M_PI));
  RecordProperty("status_fidelity_rms0_deg", std::to_string(from_lines * 180.0 / M_PI));
  EXPECT_NEAR(from_lines, whole_run, kFidelityAgreement * whole_run)
      << lines << " status lines; plant log:\n" << plant_log;
  std::printf("pipeline: fidelity robot vs performer at lag 0: %.2f deg over the run, %.2f deg from %d plant status "
              "lines\n", whole_run * 180.0 / M_PI, from_lines * 180.0 / M_PI, lines);
}


// Issue 8: the pipeline starts from DB's zero posture into a performance whose first frame has the
// arms raised; the limiter plans the transition, and the plant never touches itself on the way.
TEST(Pipeline, StartsIntoRaisedArmsWithoutSelfContact) {
  const KinematicModel db = KinematicModel::Db();
  // a performer standing with both arms raised in front, elbows bent, from the first frame on
  const PerformerModel truth = MakeSyntheticPerformer(db);
  SyntheticTrialOptions o;
  o.motion = SyntheticMotion::kZero;
  o.seconds = 6.0;
  o.reference_pose = Eigen::VectorXd::Zero(db.num_joints());
  for (const char* j : {"l_shoulder_flex", "r_shoulder_flex"}) o.reference_pose[db.JointIndex(j)] = 140 * M_PI / 180;
  for (const char* j : {"l_elbow", "r_elbow"}) o.reference_pose[db.JointIndex(j)] = 80 * M_PI / 180;
  const SyntheticTrial trial = MakeSyntheticTrial(truth, o);
  const std::string c3d = ::testing::TempDir() + "/raised_arms.c3d";
  WriteC3d(trial.markers, c3d);

  constexpr int kDomainRaised = 122;
  ParticipantOptions po;
  po.domain = kDomainRaised;
  po.name = "pipeline-test-raised";
  Participant participant(po);
  std::mutex mutex;
  std::vector<Eigen::VectorXd> plant_postures;
  uint64_t transition_commands = 0;
  bool transition_seen = false, tracking_after = false;
  // the plant's own account: ticks in a transition, then tracking after it
  uint64_t plant_transition_ticks = 0, plant_transitions = 0, transition_while_holding = 0;
  uint64_t tracking_ticks_after_transition = 0;
  Reader<JointCommandTopic> commands(participant, [&](const msg::JointCommand& c, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    if (c.status() == 2) {  // COMMAND_TRANSITION
      ++transition_commands;
      transition_seen = true;
    } else if (c.status() == 0 && transition_seen) {
      tracking_after = true;
    }
  });
  Reader<PlantStateTopic> states(participant, [&](const msg::PlantState& s, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    Eigen::VectorXd q(db.num_joints());
    for (int j = 0; j < db.num_joints(); ++j) q[j] = s.position()[j];
    plant_postures.push_back(q);
    plant_transition_ticks += s.transition();
    transition_while_holding += s.transition() && s.holding();
    plant_transitions = s.transitions();
    if (!s.transition() && !s.holding() && s.transitions() > 0) ++tracking_ticks_after_transition;
  });

  std::vector<Process> nodes;
  nodes.push_back(Start("plant", OnDomain(kDomainRaised, {"--status-period", "2"})));
  nodes.push_back(Start("limiter", OnDomain(kDomainRaised, {"--status-period", "2"})));
  nodes.push_back(Start("ik", OnDomain(kDomainRaised, {"--model", kData + "performer.yaml", "--status-period", "2"})));
  Process replayer = Start("replayer", OnDomain(kDomainRaised, {"--trial", c3d, "--model", kData + "performer.yaml",
                                                                "--wait", "20", "--status-period", "2"}));
  const bool replay_ended = EndRun(replayer, nodes, 60.0, 0.5);
  for (const Process& p : nodes) {
    EXPECT_TRUE(WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0) << p.name << "; log:\n" << Read(p.log);
  }
  ASSERT_TRUE(replay_ended) << Read(replayer.log);

  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_GT(transition_commands, 10u) << "the limiter planned no transition; log:\n" << Read(nodes[1].log);
  EXPECT_TRUE(tracking_after);
  // the plant state shows the transition while it is under way (71 commands at 95.8 Hz: 0.74 s,
  // about 300 ticks), exactly one, and tracking after it
  EXPECT_GT(plant_transition_ticks, 100u);
  EXPECT_EQ(plant_transitions, 1u);
  EXPECT_EQ(transition_while_holding, 0u);
  EXPECT_GT(tracking_ticks_after_transition, 420u);
  // every plant posture seen, from zero through the transition to the raised arms, is free of
  // self-contact (the plant simulates without self-collisions, so this checks the plan it followed)
  CollisionChecker checker(db);
  ASSERT_GT(plant_postures.size(), 420u);
  size_t in_contact = 0;
  for (const Eigen::VectorXd& q : plant_postures) in_contact += !checker.IsFree(q, 0.0);
  EXPECT_EQ(in_contact, 0u) << "of " << plant_postures.size() << " plant states";
  // and the robot did raise its arms
  EXPECT_GT(plant_postures.back()[db.JointIndex("l_shoulder_flex")], 100 * M_PI / 180);
  std::printf("raised arms: %llu transition commands, %zu plant states (%llu in a transition), %zu in self-contact\n",
              static_cast<unsigned long long>(transition_commands), plant_postures.size(),
              static_cast<unsigned long long>(plant_transition_ticks), in_contact);
}

// Issue 8, item 3: two clips joined by mimic-concat (with its planned transition between them) are
// played to the robot by `mimic-replayer --joints`, through the limiter and the plant, no ik. The
// limiter brings DB from zero to the first frame during the lead-in (the plant state shows it),
// then every frame of the file reaches the plant and DB follows the file.
TEST(Pipeline, PlaysAConcatenatedJointFileToThePlant) {
  const KinematicModel db = KinematicModel::Db();
  const std::string dir = ::testing::TempDir() + "/joint_playback";
  ASSERT_EQ(system(("mkdir -p " + dir).c_str()), 0);
  // the first 2 s of the T-pose truth and 3 s of the range of motion, as files of their own
  auto cut = [&](const std::string& name, double seconds) {
    JointClip c = ReadJointClipCsv(kData + name + "_truth.csv", db);
    size_t n = 0;
    while (n < c.time.size() && c.time[n] - c.time[0] <= seconds) ++n;
    c.time.resize(n);
    c.frame.resize(n);
    c.r.resize(n);
    c.d.resize(n);
    c.theta.resize(n);
    const std::string path = dir + "/" + name + ".csv";
    WriteJointClipCsv(c, db, path);
    return path;
  };
  const std::string a = cut("tpose", 2.0), b = cut("rom", 3.0), show = dir + "/show.csv";
  Process concat = Start("concat", {a, b, "--out", show, "--seed", "1"});
  ASSERT_TRUE(WaitExit(concat, 60.0));
  ASSERT_TRUE(WIFEXITED(concat.status) && WEXITSTATUS(concat.status) == 0) << Read(concat.log);
  const JointClip clip = ReadJointClipCsv(show, db);
  ASSERT_GT(clip.duration(), 5.0) << "two clips and a transition";

  constexpr int kDomainJoints = 123;
  constexpr double kLeadIn = 2.0;
  ParticipantOptions po;
  po.domain = kDomainJoints;
  po.name = "pipeline-test-joints";
  Participant participant(po);
  std::mutex mutex;
  std::set<uint64_t> reached;  // pose seqs (= published poses) with a latency record
  struct Seen {
    uint64_t source_seq;
    Eigen::VectorXd q;
  };
  std::vector<Seen> tracking;  // plant states while tracking
  Eigen::VectorXd last_q;
  Eigen::VectorXd last_command = Eigen::VectorXd::Zero(db.num_joints());
  uint64_t transition_ticks = 0, transitions = 0, outside_limits = 0;
  Reader<LatencyTopic> latency(participant, [&](const msg::LatencyRecord& r, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    reached.insert(r.source_seq());
  });
  Reader<JointCommandTopic> commands(participant, [&](const msg::JointCommand& c, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    for (int j = 0; j < db.num_joints(); ++j) last_command[j] = c.position()[j];
    for (int j = 0; j < db.num_joints(); ++j) {
      outside_limits += c.position()[j] < db.joint(j).lower - kLimitTolerance ||
                        c.position()[j] > db.joint(j).upper + kLimitTolerance;
    }
  });
  Reader<PlantStateTopic> states(participant, [&](const msg::PlantState& s, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    Eigen::VectorXd q(db.num_joints());
    for (int j = 0; j < db.num_joints(); ++j) q[j] = s.position()[j];
    transition_ticks += s.transition();
    transitions = s.transitions();
    if (!s.transition() && !s.holding() && s.source_seq() > 0) tracking.push_back({s.source_seq(), q});
    last_q = q;
  });

  std::vector<Process> nodes;
  nodes.push_back(Start("plant", OnDomain(kDomainJoints, {"--status-period", "2"})));
  nodes.push_back(Start("limiter", OnDomain(kDomainJoints, {"--status-period", "2"})));
  Process replayer = Start("replayer", OnDomain(kDomainJoints, {"--joints", show, "--lead-in", std::to_string(kLeadIn),
                                                                "--wait", "20", "--status-period", "2"}));
  const bool replay_ended = EndRun(replayer, nodes, clip.duration() + kLeadIn + 40.0, 0.7);  // DB settles
  ASSERT_TRUE(replay_ended) << Read(replayer.log);
  nodes.push_back(replayer);
  for (const Process& p : nodes) {
    EXPECT_TRUE(WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0) << p.name << "; log:\n" << Read(p.log);
  }

  std::lock_guard<std::mutex> lock(mutex);
  // the start-up transition (zero -> the T-pose's first frame) shows in the plant state, and it is
  // the only one: the transition mimic-concat planned between the clips is inside DB's limits
  EXPECT_GT(transition_ticks, 20u);
  EXPECT_EQ(transitions, 1u) << Read(nodes[1].log);
  EXPECT_EQ(outside_limits, 0u);
  // every frame of the file (after the lead-in) reached the plant
  const auto lead = static_cast<uint64_t>(std::llround(kLeadIn * clip.rate_hz()));
  const auto frames = static_cast<uint64_t>(clip.num_frames());
  size_t file_frames_reached = 0;
  for (uint64_t k : reached) file_frames_reached += k >= lead && k < lead + frames;
  // every pose either reached the plant or was counted by the node that lost it; the start-up
  // transition consumed lead-in poses only, so a file frame can be missing only as a counted drop
  std::smatch m;
  const std::string rlog = LastLine(Read(replayer.log), "mimic-replayer: published");
  ASSERT_TRUE(std::regex_search(rlog, m, std::regex("published ([0-9]+) poses, ([0-9]+) refused"))) << rlog;
  const uint64_t published = std::stoull(m[1].str()) + std::stoull(m[2].str());
  const uint64_t not_reached = published - std::min<uint64_t>(published, reached.size());
  const Drops drops = CountedDrops(published, "", Read(nodes[1].log), Read(nodes[0].log));
  EXPECT_GE(not_reached, drops.certain) << "poses counted as dropped reached the plant:\n" << drops.detail;
  EXPECT_LE(not_reached, drops.certain + drops.possible) << "poses neither reached nor counted:\n" << drops.detail;
  const std::string lim = LastLine(Read(nodes[1].log), "mimic-limiter: ");
  // (and the poses after the limiter's last: the replayer's final poses, lost when it exits at once)
  const uint64_t last_pose = After(lim, "last pose");
  const uint64_t counted_outside_transitions = Count(lim, "poses dropped") + Count(lim, "rejected") +
                                               Count(lim, "out of order") + drops.possible +
                                               (published > last_pose + 1 ? published - 1 - last_pose : 0);
  EXPECT_LE(frames - file_frames_reached, counted_outside_transitions)
      << "of " << frames << " file frames (after a " << lead << "-pose lead-in)\n" << drops.detail;
  // DB followed the file: the plant posture against the frame it was applying
  ASSERT_GT(tracking.size(), 420u * 4);
  double sum = 0.0;
  size_t n = 0;
  for (const Seen& t : tracking) {
    if (t.source_seq < lead) continue;
    const Eigen::VectorXd& want = clip.theta[std::min<size_t>(t.source_seq - lead, clip.theta.size() - 1)];
    for (int j = 0; j < db.num_joints(); ++j) {
      if (!db.joint(j).mocap) continue;  // wrists and eyes: the limiter's rule (held at 0)
      sum += (t.q[j] - want[j]) * (t.q[j] - want[j]);
      ++n;
    }
  }
  ASSERT_GT(n, 0u);
  const double rms = std::sqrt(sum / static_cast<double>(n));
  EXPECT_LT(rms, kTrackingRmsLimit);
  // and comes to rest where the limiter's last command holds it, near the file's last frame (the
  // file may end in mid-motion faster than DB may stop: the rate limits leave DB short of it)
  double worst_end = 0.0, worst_hold = 0.0;
  std::string worst_end_joint;
  for (int j = 0; j < db.num_joints(); ++j) {
    if (!db.joint(j).mocap) continue;
    worst_hold = std::max(worst_hold, std::abs(last_q[j] - last_command[j]));
    if (std::abs(last_q[j] - clip.theta.back()[j]) > worst_end) {
      worst_end = std::abs(last_q[j] - clip.theta.back()[j]);
      worst_end_joint = db.joint(j).name;
    }
  }
  EXPECT_LT(worst_hold, 0.2 * M_PI / 180.0);
  EXPECT_LT(worst_end, 10.0 * M_PI / 180.0) << worst_end_joint;
  std::printf("joint playback: %llu file frames, %zu reached the plant, %llu transition ticks, RMS %.3f deg to "
              "the file; at rest %.3f deg from the last command, %.3f deg from the last frame (%s)\n",
              static_cast<unsigned long long>(frames), file_frames_reached,
              static_cast<unsigned long long>(transition_ticks), rms * 180.0 / M_PI, worst_hold * 180.0 / M_PI,
              worst_end * 180.0 / M_PI, worst_end_joint.c_str());
}


// Issue 14: a hot standby. Two iks solve the same markers and write mimic/body_pose with exclusive
// ownership, strengths 2 and 1; the limiter follows the stronger. SIGKILL of the primary: the
// standby's poses reach the plant within 100 ms (the standby lease, kStandbyLeaseNs, plus a frame
// or two), and no frame is lost beyond that hand-over.
TEST(Pipeline, HotStandbyIkTakesOverWithin100Ms) {
  constexpr int kDomainStandby = 124;
  constexpr double kSeconds = 9.0, kKillAfter = 4.0;  // s of replay; s of reached frames before the kill
  ParticipantOptions po;
  po.domain = kDomainStandby;
  po.name = "pipeline-test-standby";
  Participant participant(po);
  std::mutex mutex;
  std::condition_variable arrived;
  std::vector<std::pair<int64_t, uint64_t>> reached;  // (capture_ns, source_seq) of each latency record
  Reader<LatencyTopic> latency(participant, [&](const msg::LatencyRecord& r, int64_t) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (r.stamps().capture_ns() > 0) reached.emplace_back(r.stamps().capture_ns(), r.source_seq());
    }
    arrived.notify_all();
  });
  const std::vector<std::string> ik_args{"--model", kData + "performer.yaml", "--status-period", "0"};
  auto with = [](std::vector<std::string> a, std::initializer_list<std::string> more) {
    a.insert(a.end(), more);
    return a;
  };
  std::vector<Process> nodes;
  nodes.push_back(Start("plant", OnDomain(kDomainStandby, {"--status-period", "0"})));
  nodes.push_back(Start("limiter", OnDomain(kDomainStandby, {"--exclusive-poses", "--status-period", "0"})));
  Process primary = Start("ik", OnDomain(kDomainStandby, with(ik_args, {"--ownership-strength", "2"})), "ik-primary");
  nodes.push_back(Start("ik", OnDomain(kDomainStandby, with(ik_args, {"--ownership-strength", "1"})), "ik-standby"));
  Process replayer = Start("replayer", OnDomain(kDomainStandby, {"--trial", kData + "dance.c3d", "--model",
                                                                 kData + "performer.yaml", "--seconds",
                                                                 std::to_string(kSeconds), "--wait", "20",
                                                                 "--status-period", "0"}));
  // the kill, once the plant has applied kKillAfter s of frames
  int64_t kill_capture_ns = 0;
  {
    std::unique_lock<std::mutex> lock(mutex);
    const bool running = arrived.wait_for(lock, std::chrono::seconds(60), [&] {
      return reached.size() > 2 && reached.back().first - reached.front().first > SecondsToNs(kKillAfter);
    });
    ASSERT_TRUE(running) << "the plant applied no " << kKillAfter << " s of frames; limiter log:\n"
                         << Read(nodes[1].log);
    kill_capture_ns = reached.back().first;
  }
  ASSERT_EQ(kill(primary.pid, SIGKILL), 0);
  ASSERT_TRUE(WaitExit(primary, 5.0));
  const bool replay_ended = EndRun(replayer, nodes, kSeconds + 40.0, 0.5);
  ASSERT_TRUE(replay_ended) << Read(replayer.log);

  std::lock_guard<std::mutex> lock(mutex);
  std::sort(reached.begin(), reached.end());
  // the standby took over: frames reached the plant until the replay's end
  ASSERT_FALSE(reached.empty());
  EXPECT_GT(reached.back().first - kill_capture_ns, SecondsToNs(kSeconds - kKillAfter - 2.0))
      << "the standby's poses did not reach the plant; standby log:\n" << Read(nodes[2].log);
  // the hand-over: the longest time between two frames that reached the plant, from 0.5 s before
  // the kill to 1 s after it
  int64_t longest = 0, longest_at = 0;
  for (size_t i = 1; i < reached.size(); ++i) {
    const int64_t t = reached[i].first;
    if (t < kill_capture_ns - SecondsToNs(0.5) || reached[i - 1].first > kill_capture_ns + SecondsToNs(1.0)) continue;
    if (t - reached[i - 1].first > longest) {
      longest = t - reached[i - 1].first;
      longest_at = reached[i - 1].first;
    }
  }
  EXPECT_LE(longest, 100'000'000) << "frames stopped reaching the plant for " << longest * 1e-6 << " ms, from "
                                  << (longest_at - kill_capture_ns) * 1e-6 << " ms after the kill";
  std::printf("hot standby: the primary ik killed; the longest time between frames that reached the plant around "
              "the kill %.1f ms (from %.1f ms after the kill); %zu frames reached the plant\n",
              longest * 1e-6, (longest_at - kill_capture_ns) * 1e-6, reached.size());
}

}  // namespace
}  // namespace mimic::nodes
