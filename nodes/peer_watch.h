#pragma once
/// Discovery across hosts, watched: the initial peers a UDP participant was given (its profile's
/// initialPeersList, tools/qos_with_peers.py) against the participants it discovers, so that a peer
/// that cannot be reached, or one on another domain, is named instead of met with silence.
///
/// * At start: a peer given with a port that is not a discovery port of this participant's domain
///   (RTPS's default port mapping: metatraffic unicast port 7400 + 250 domain + 10 + 2 participant)
///   is named with the domain and participant whose port it is, or as no discovery port at all.
/// * A participant discovered whose discovery port belongs to another domain (a peer list pointed
///   at it across domains: Fast DDS 2.9 does not compare domain ids) is named with both domains.
/// * kReportAfterNs after the start, each peer address (other than this host's own addresses when
///   no port is given) at which no participant has been discovered is named, once; if one appears
///   later, that is said too.
/// DDS-free (the clock and the discoveries are injected); Participant (participant.h) feeds it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mimic::nodes {

/// An IPv4 address and a UDP port (0: any participant's port on that host).
struct PeerAddress {
  std::string host;
  uint32_t port = 0;
  /// "HOST" or "HOST:PORT".
  std::string ToString() const;
};

/// The owner of a discovery (metatraffic unicast) port under RTPS's default port mapping.
struct DiscoveryPortOwner {
  int domain = 0;
  int participant = 0;
};
/// The metatraffic unicast port of participant `participant` on `domain`: 7410 + 250 domain + 2 participant.
uint32_t DiscoveryPort(int domain, int participant);
/// Whose discovery port `port` is (domain 0-232, participant 0-119), or nullopt for another port.
std::optional<DiscoveryPortOwner> DiscoveryPortOf(uint32_t port);

class PeerWatchCore {
 public:
  static constexpr int64_t kReportAfterNs = 5'000'000'000;

  /// `peers`: the initial peers; `domain`: this participant's; `local_hosts`: this host's IPv4
  /// addresses; `start_ns`: when the participant was created (any monotonic clock, ns).
  PeerWatchCore(std::vector<PeerAddress> peers, int domain, std::vector<std::string> local_hosts, int64_t start_ns);

  /// The start-up findings: peers whose port is not a discovery port of this domain.
  std::vector<std::string> StartMessages() const;
  /// A participant discovered at `now_ns`: its name and its metatraffic unicast locators. Returns
  /// what to say: its discovery port belongs to another domain, or it is a peer already reported
  /// as missing.
  std::vector<std::string> OnDiscovered(const std::string& name, const std::vector<PeerAddress>& locators,
                                        int64_t now_ns);
  /// At `now_ns`: once kReportAfterNs have passed, the peers with no participant discovered (each
  /// reported once).
  std::vector<std::string> Check(int64_t now_ns);
  /// When Check has something to do next (INT64_MAX: nothing more).
  int64_t next_check_ns() const { return checked_ ? INT64_MAX : start_ns_ + kReportAfterNs; }
  /// Peers at which a participant was discovered so far.
  int discovered_peers() const;

 private:
  struct Peer {
    PeerAddress address;
    bool watched = true;     // false: this host's own address without a port
    bool discovered = false;
    bool reported = false;   // named as missing
  };
  std::vector<Peer> peers_;
  int domain_;
  int64_t start_ns_;
  bool checked_ = false;
};

}  // namespace mimic::nodes
