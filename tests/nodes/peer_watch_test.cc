// nodes/peer_watch.h: peers given with another domain's port, peers at which nothing is discovered
// within 5 s, participants of another domain; on a made-up clock.
#include "nodes/peer_watch.h"

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

constexpr int kDomain = 94;
constexpr int64_t kStart = 1'000'000'000;
constexpr int64_t kSecond = 1'000'000'000;

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(PeerWatch, DiscoveryPortsFollowTheRtpsPortMapping) {
  EXPECT_EQ(DiscoveryPort(0, 0), 7410u);
  EXPECT_EQ(DiscoveryPort(0, 1), 7412u);
  EXPECT_EQ(DiscoveryPort(94, 0), 30910u);
  const auto owner = DiscoveryPortOf(DiscoveryPort(95, 3));
  ASSERT_TRUE(owner);
  EXPECT_EQ(owner->domain, 95);
  EXPECT_EQ(owner->participant, 3);
  EXPECT_FALSE(DiscoveryPortOf(7400));   // domain 0's multicast discovery port
  EXPECT_FALSE(DiscoveryPortOf(7411));   // a user-data port
  EXPECT_FALSE(DiscoveryPortOf(80));
  EXPECT_FALSE(DiscoveryPortOf(DiscoveryPort(232, 0) + 250));  // beyond the last domain
}

TEST(PeerWatch, APeerPortOfAnotherDomainIsNamedAtOnce) {
  PeerWatchCore w({{"10.0.0.2", DiscoveryPort(95, 1)}, {"10.0.0.3", 30911}, {"10.0.0.4", DiscoveryPort(kDomain, 2)}},
                  kDomain, {"10.0.0.1"}, kStart);
  const auto m = w.StartMessages();
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(Contains(m[0], "peer 10.0.0.2:31162")) << m[0];
  EXPECT_TRUE(Contains(m[0], "domain mismatch")) << m[0];
  EXPECT_TRUE(Contains(m[0], "on domain 95")) << m[0];
  EXPECT_TRUE(Contains(m[0], "on domain 94")) << m[0];
  EXPECT_TRUE(Contains(m[1], "10.0.0.3:30911")) << m[1];
  EXPECT_TRUE(Contains(m[1], "no participant's discovery port")) << m[1];
}

TEST(PeerWatch, APeerWithNoParticipantIsNamedAfterFiveSecondsOnce) {
  PeerWatchCore w({{"10.0.0.1", 0}, {"10.0.0.2", 0}, {"10.0.0.3", 0}}, kDomain, {"127.0.0.1", "10.0.0.1"}, kStart);
  EXPECT_TRUE(w.StartMessages().empty());
  EXPECT_EQ(w.next_check_ns(), kStart + PeerWatchCore::kReportAfterNs);
  EXPECT_TRUE(w.OnDiscovered("mimic-ik", {{"10.0.0.2", DiscoveryPort(kDomain, 0)}}, kStart + kSecond).empty());
  EXPECT_TRUE(w.Check(kStart + 4 * kSecond).empty());  // not yet
  const auto m = w.Check(kStart + 5 * kSecond);
  // 10.0.0.1 is this host (no port given: nothing expected there); 10.0.0.2 was discovered
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(Contains(m[0], "no participant discovered at 10.0.0.3 after 5.0 s")) << m[0];
  EXPECT_TRUE(Contains(m[0], "domain 94")) << m[0];
  EXPECT_TRUE(w.Check(kStart + 9 * kSecond).empty());  // once
  EXPECT_EQ(w.next_check_ns(), INT64_MAX);
  // it turns up later: said too
  const auto late = w.OnDiscovered("mimic-plant", {{"10.0.0.3", DiscoveryPort(kDomain, 1)}}, kStart + 12 * kSecond);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_TRUE(Contains(late[0], "'mimic-plant' discovered at 10.0.0.3 after 12.0 s")) << late[0];
  EXPECT_EQ(w.discovered_peers(), 2);
}

TEST(PeerWatch, APeerWithAPortIsWatchedEvenOnThisHost) {
  PeerWatchCore w({{"127.0.0.1", DiscoveryPort(kDomain, 3)}}, kDomain, {"127.0.0.1"}, kStart);
  // a participant at another port of that host is not the one asked for
  EXPECT_TRUE(w.OnDiscovered("x", {{"127.0.0.1", DiscoveryPort(kDomain, 0)}}, kStart).empty());
  const auto m = w.Check(kStart + PeerWatchCore::kReportAfterNs);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(Contains(m[0], "no participant discovered at 127.0.0.1:30916")) << m[0];
}

TEST(PeerWatch, AParticipantOfAnotherDomainIsNamed) {
  PeerWatchCore w({{"10.0.0.2", DiscoveryPort(95, 0)}}, kDomain, {}, kStart);
  const auto m = w.OnDiscovered("mimic-plant", {{"10.0.0.2", DiscoveryPort(95, 0)}}, kStart + kSecond);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(Contains(m[0], "'mimic-plant' at 10.0.0.2:31160: domain mismatch")) << m[0];
  EXPECT_TRUE(Contains(m[0], "domain 95")) << m[0];
  EXPECT_TRUE(Contains(m[0], "domain 94")) << m[0];
}

}  // namespace
}  // namespace mimic::nodes
