// The mimic-limiter and mimic-plant executables: --help, flag errors that name the flag (exit 2),
// and a clean stop (exit 0, summary printed) on SIGINT and SIGTERM.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nodes/clock.h"

namespace mimic::nodes {
namespace {

const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin/";

struct Result {
  int status = -1;  // exit status, or 128 + signal
  std::string output;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Starts `args` with stdout and stderr into `log`.
pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Result RunToEnd(const std::vector<std::string>& args) {
  const std::string log = testing::TempDir() + "/node_process_" + std::to_string(getpid()) + ".log";
  Result r;
  r.status = Wait(Spawn(args, log));
  r.output = ReadFile(log);
  return r;
}

// Starts a node, waits for its first line, sends `sig`, and returns how it ended.
Result StopWith(const std::vector<std::string>& args, int sig) {
  const std::string log = testing::TempDir() + "/node_process_" + std::to_string(getpid()) + ".log";
  const pid_t pid = Spawn(args, log);
  const int64_t deadline = MonotonicNs() + 20 * kNsPerSecond;
  while (ReadFile(log).find("domain") == std::string::npos && MonotonicNs() < deadline) {
    SleepUntilNs(MonotonicNs() + 20'000'000);
  }
  SleepUntilNs(MonotonicNs() + 300'000'000);  // let it run a little
  kill(pid, sig);
  Result r;
  r.status = Wait(pid);
  r.output = ReadFile(log);
  return r;
}

TEST(NodeProcesses, HelpListsTheFlags) {
  const Result limiter = RunToEnd({kBin + "mimic-limiter", "--help"});
  EXPECT_EQ(limiter.status, 0);
  for (const char* flag : {"--domain", "--transport", "--qos", "--status-period", "--timeout", "--wrists", "--eyes"}) {
    EXPECT_NE(limiter.output.find(flag), std::string::npos) << flag;
  }
  const Result plant = RunToEnd({kBin + "mimic-plant", "--help"});
  EXPECT_EQ(plant.status, 0);
  for (const char* flag : {"--substeps", "--self-collisions", "--state-every", "--rt-priority", "--duration"}) {
    EXPECT_NE(plant.output.find(flag), std::string::npos) << flag;
  }
}

TEST(NodeProcesses, BadFlagsExitTwoNamingTheFlag) {
  Result r = RunToEnd({kBin + "mimic-plant", "--substeps", "0"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("mimic-plant: --substeps: expected an integer in [1, 64], got '0'"), std::string::npos)
      << r.output;
  r = RunToEnd({kBin + "mimic-limiter", "--transport", "tcp"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--transport"), std::string::npos) << r.output;
  r = RunToEnd({kBin + "mimic-limiter", "--no-such-flag"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--no-such-flag: unknown flag"), std::string::npos) << r.output;
  r = RunToEnd({kBin + "mimic-replayer", "--joints", "/nonexistent/show.csv", "--trial", "x.c3d"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--joints"), std::string::npos) << r.output;
  r = RunToEnd({kBin + "mimic-replayer", "--joints", "/nonexistent/show.csv", "--domain", "63"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("/nonexistent/show.csv"), std::string::npos) << r.output;
  r = RunToEnd({kBin + "mimic-plant", "--qos", "/nonexistent/qos.xml", "--domain", "60"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("/nonexistent/qos.xml"), std::string::npos) << r.output;
}

TEST(NodeProcesses, LimiterStopsCleanlyOnSigint) {
  const Result r = StopWith({kBin + "mimic-limiter", "--domain", "61", "--status-period", "0"}, SIGINT);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("mimic-limiter: 0 commands"), std::string::npos) << r.output;
}

TEST(NodeProcesses, PlantStopsCleanlyOnSigterm) {
  const Result r = StopWith(
      {kBin + "mimic-plant", "--domain", "62", "--status-period", "0", "--rt-priority", "0"}, SIGTERM);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(" ticks, "), std::string::npos) << r.output;
}

}  // namespace
}  // namespace mimic::nodes
