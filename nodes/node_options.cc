#include "nodes/node_options.h"

#include <cstdio>
#include <cstdlib>

namespace mimic::nodes {

void AddNodeFlags(Flags& flags, NodeOptions& options, const std::string& node) {
  options.dds.name = node;
  if (const char* env = std::getenv("MIMIC_DDS_DOMAIN")) {
    char* end = nullptr;
    const long d = std::strtol(env, &end, 10);
    if (*env && *end == '\0' && d >= 0 && d <= 232) options.dds.domain = static_cast<int>(d);
  }
  flags.Int("domain", &options.dds.domain, "DDS domain id; nodes talk only within one domain", 0, 232);
  flags.String("transport", &options.dds.transport,
               "shm: one host (loopback UDP, or shared memory with --shared-memory); udp: across hosts (UDPv4)", {"shm", "udp"});
  flags.Bool("shared-memory", &options.dds.shared_memory,
             "with --transport shm, exchange samples through shared memory with the nodes that also do (lowest "
             "latency); false: over loopback UDP, mapping no memory another process writes, so a node killed in "
             "mid-write cannot abort this one");
  flags.String("qos", &options.dds.qos_file, "QoS profiles file (unset: $MIMIC_QOS_FILE, else nodes/qos/mimic_qos.xml)");
  flags.String("secure", &options.dds.security_dir,
               "DDS Security: the directory of tools/security/make_certs.sh (CA, governance, this node's "
               "certificate and permissions, by its participant name); unset: $MIMIC_SECURITY_DIR, else none");
  flags.Double("status-period", &options.status_period, "seconds between status lines, 0 for none", 0.0, 3600.0);
  flags.Double("duration", &options.duration, "stop after this many seconds, 0 to run until SIGINT/SIGTERM", 0.0,
               1e7);
}

bool ParseNodeFlags(Flags& flags, int argc, const char* const* argv, const std::string& node) {
  try {
    return flags.Parse(argc, argv) == Flags::kRun;
  } catch (const FlagError& e) {
    std::fprintf(stderr, "%s: %s\n", node.c_str(), e.what());
    std::exit(2);
  }
}

}  // namespace mimic::nodes
