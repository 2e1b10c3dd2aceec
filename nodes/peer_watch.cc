#include "nodes/peer_watch.h"

#include <algorithm>
#include <cstdio>

namespace mimic::nodes {
namespace {

// RTPS 2.2 section 9.6.1.1: port base, domain gain, participant gain, metatraffic unicast offset
constexpr uint32_t kPortBase = 7400, kDomainGain = 250, kParticipantGain = 2, kMetatrafficUnicast = 10;
constexpr int kMaxDomain = 232;

std::string Seconds(int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", static_cast<double>(ns) * 1e-9);
  return buf;
}

}  // namespace

std::string PeerAddress::ToString() const { return port ? host + ":" + std::to_string(port) : host; }

uint32_t DiscoveryPort(int domain, int participant) {
  return kPortBase + kDomainGain * static_cast<uint32_t>(domain) + kMetatrafficUnicast +
         kParticipantGain * static_cast<uint32_t>(participant);
}

std::optional<DiscoveryPortOwner> DiscoveryPortOf(uint32_t port) {
  if (port < kPortBase + kMetatrafficUnicast) return std::nullopt;
  const uint32_t offset = port - kPortBase;
  const uint32_t domain = offset / kDomainGain, within = offset % kDomainGain;
  if (domain > kMaxDomain || within < kMetatrafficUnicast || (within - kMetatrafficUnicast) % kParticipantGain != 0) {
    return std::nullopt;
  }
  return DiscoveryPortOwner{static_cast<int>(domain), static_cast<int>((within - kMetatrafficUnicast) / kParticipantGain)};
}

PeerWatchCore::PeerWatchCore(std::vector<PeerAddress> peers, int domain, std::vector<std::string> local_hosts,
                             int64_t start_ns)
    : domain_(domain), start_ns_(start_ns) {
  for (PeerAddress& a : peers) {
    Peer p;
    p.address = std::move(a);
    // this host without a port: its other participants may or may not run; nothing to expect
    p.watched = p.address.port != 0 ||
                std::find(local_hosts.begin(), local_hosts.end(), p.address.host) == local_hosts.end();
    peers_.push_back(std::move(p));
  }
}

std::vector<std::string> PeerWatchCore::StartMessages() const {
  std::vector<std::string> out;
  for (const Peer& p : peers_) {
    if (p.address.port == 0) continue;
    const auto owner = DiscoveryPortOf(p.address.port);
    if (!owner) {
      out.push_back("peer " + p.address.ToString() + ": port " + std::to_string(p.address.port) +
                    " is no participant's discovery port (7410 + 250 domain + 2 participant); on domain " +
                    std::to_string(domain_) + " they are " + std::to_string(DiscoveryPort(domain_, 0)) + ", " +
                    std::to_string(DiscoveryPort(domain_, 1)) + ", ...");
    } else if (owner->domain != domain_) {
      out.push_back("peer " + p.address.ToString() + ": domain mismatch: port " + std::to_string(p.address.port) +
                    " is participant " + std::to_string(owner->participant) + "'s discovery port on domain " +
                    std::to_string(owner->domain) + ", but this participant is on domain " + std::to_string(domain_) +
                    " (its port there: " + std::to_string(DiscoveryPort(domain_, owner->participant)) + ")");
    }
  }
  return out;
}

std::vector<std::string> PeerWatchCore::OnDiscovered(const std::string& name, const std::vector<PeerAddress>& locators,
                                                     int64_t now_ns) {
  std::vector<std::string> out;
  for (const PeerAddress& l : locators) {
    const auto owner = DiscoveryPortOf(l.port);
    if (owner && owner->domain != domain_) {
      out.push_back("participant '" + name + "' at " + l.ToString() + ": domain mismatch: it listens on domain " +
                    std::to_string(owner->domain) + "'s discovery port, this participant is on domain " +
                    std::to_string(domain_) + " (run every host with the same --domain)");
      break;
    }
  }
  for (Peer& p : peers_) {
    if (p.discovered) continue;
    const bool match = std::any_of(locators.begin(), locators.end(), [&](const PeerAddress& l) {
      return l.host == p.address.host && (p.address.port == 0 || p.address.port == l.port);
    });
    if (!match) continue;
    p.discovered = true;
    if (p.reported) {
      out.push_back("participant '" + name + "' discovered at " + p.address.ToString() + " after " +
                    Seconds(now_ns - start_ns_));
    }
  }
  return out;
}

std::vector<std::string> PeerWatchCore::Check(int64_t now_ns) {
  std::vector<std::string> out;
  if (checked_ || now_ns < start_ns_ + kReportAfterNs) return out;
  checked_ = true;
  for (Peer& p : peers_) {
    if (!p.watched || p.discovered) continue;
    p.reported = true;
    out.push_back("no participant discovered at " + p.address.ToString() + " after " + Seconds(now_ns - start_ns_) +
                  " (domain " + std::to_string(domain_) +
                  (p.address.port ? "" : ", discovery ports " + std::to_string(DiscoveryPort(domain_, 0)) + "-" +
                                             std::to_string(DiscoveryPort(domain_, 3))) +
                  "): the host is unreachable, nothing runs there, or it runs on another domain");
  }
  return out;
}

int PeerWatchCore::discovered_peers() const {
  return static_cast<int>(std::count_if(peers_.begin(), peers_.end(), [](const Peer& p) { return p.discovered; }));
}

}  // namespace mimic::nodes
