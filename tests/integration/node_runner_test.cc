// The flags every node shares work the same in all four (nodes/node_options.h, nodes/node_runner.h):
// each node, started with only $MIMIC_DDS_DOMAIN for its domain and --duration 1, says that domain
// on its first line, stops by itself and prints its summary with exit status 0; --domain out of
// range exits 2 naming the flag; a missing input file exits 1 naming the file.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "nodes/clock.h"
#include "tests/integration/process.h"

namespace mimic::nodes {
namespace {

constexpr int kDomain = 122;
const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin/";
const std::string kData = std::string(MIMIC_BINARY_DIR) + "/data/synthetic/";

struct Node {
  std::string name;
  std::vector<std::string> args;  // what it needs besides the shared flags
  std::string summary;            // a word of its summary line
};

std::vector<Node> Nodes() {
  return {{"plant", {}, "ticks"},
          {"limiter", {}, "commands"},
          {"ik", {"--model", kData + "performer.yaml"}, "poses"},
          {"replayer", {"--trial", kData + "dance.c3d", "--model", kData + "performer.yaml", "--wait", "0"}, "published"}};
}

// Runs mimic-`node` with `args` and `env` until it exits (at most `timeout` s, then killed: -1).
std::pair<int, std::string> RunNodeProcess(const Node& node, std::vector<std::string> args, const std::vector<std::string>& env,
                                double timeout) {
  std::vector<std::string> argv{kBin + "mimic-" + node.name};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, env, ::testing::TempDir() + "/node_runner_" + node.name + ".log");
  const int64_t end = MonotonicNs() + SecondsToNs(timeout);
  while (!p.Exited() && MonotonicNs() < end) SleepUntilNs(MonotonicNs() + 20'000'000);
  const int status = p.Stop();
  return {status, p.Output()};
}

TEST(NodeRunner, EveryNodeTakesItsDomainFromTheEnvironmentAndStopsAfterItsDuration) {
  for (const Node& node : Nodes()) {
    std::vector<std::string> args = node.args;
    args.insert(args.end(), {"--duration", "1", "--status-period", "0"});
    const auto [status, out] = RunNodeProcess(node, args, {"MIMIC_DDS_DOMAIN=" + std::to_string(kDomain)}, 30.0);
    EXPECT_EQ(status, 0) << node.name << ":\n" << out;
    EXPECT_NE(out.find("mimic-" + node.name + ": "), std::string::npos) << out;
    EXPECT_NE(out.find("domain " + std::to_string(kDomain)), std::string::npos)
        << node.name << " did not take $MIMIC_DDS_DOMAIN:\n" << out;
    EXPECT_NE(out.find("\nmimic-" + node.name + ": " + (node.name == "replayer" ? "published" : "")), std::string::npos)
        << out;
    EXPECT_NE(out.find(node.summary), std::string::npos) << node.name << " printed no summary:\n" << out;
  }
}

TEST(NodeRunner, ABadSharedFlagExits2NamingItAndAMissingFileExits1NamingIt) {
  for (const Node& node : Nodes()) {
    std::vector<std::string> args = node.args;
    args.insert(args.end(), {"--domain", "300"});
    const auto [status, out] = RunNodeProcess(node, args, {}, 10.0);
    EXPECT_EQ(status, 2) << node.name << ":\n" << out;
    EXPECT_NE(out.find("mimic-" + node.name + ": --domain"), std::string::npos) << out;
  }
  for (const Node& node : Nodes()) {
    if (node.args.empty()) continue;
    std::vector<std::string> args = node.args;
    args[1] = "/nonexistent/performer.yaml";
    const auto [status, out] = RunNodeProcess(node, args, {}, 10.0);
    EXPECT_EQ(status, 1) << node.name << ":\n" << out;
    EXPECT_NE(out.find("mimic-" + node.name + ": "), std::string::npos) << out;
    EXPECT_NE(out.find("/nonexistent/performer.yaml"), std::string::npos) << node.name << ":\n" << out;
  }
}

}  // namespace
}  // namespace mimic::nodes
