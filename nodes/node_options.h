#pragma once
/// The flags every node shares, declared in one place:
///   --domain N          DDS domain id (0-232; default 0; $MIMIC_DDS_DOMAIN if set)
///   --transport shm|udp one host or across hosts (UDPv4)
///   --shared-memory B   with shm: through shared memory (true) or loopback UDP (false, default)
///   --qos FILE          QoS profiles (default $MIMIC_QOS_FILE or nodes/qos/mimic_qos.xml)
///   --secure DIR        DDS Security with the files of DIR (default $MIMIC_SECURITY_DIR; none if unset)
///   --status-period S   seconds between status lines (0: none)
///   --duration S        stop by itself after S seconds (0: run until SIGINT/SIGTERM)

#include <string>

#include "nodes/flags.h"
#include "nodes/participant.h"

namespace mimic::nodes {

struct NodeOptions {
  ParticipantOptions dds;     ///< domain, transport, QoS file, participant name
  double status_period = 5.0; ///< s between status lines; 0 disables them
  double duration = 0.0;      ///< s to run before stopping by itself; 0 = until a stop signal
};

/// Declares the shared flags on `flags`, writing into `options` (whose current values are the
/// defaults; the domain default comes from $MIMIC_DDS_DOMAIN when set and valid). `node` names the
/// participant.
void AddNodeFlags(Flags& flags, NodeOptions& options, const std::string& node);

/// Parses the command line; returns true to run, false after --help. On a bad flag prints
/// "<node>: <message naming the flag>" to stderr and exits with status 2.
bool ParseNodeFlags(Flags& flags, int argc, const char* const* argv, const std::string& node);

}  // namespace mimic::nodes
