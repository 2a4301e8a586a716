// Secure peers whose handshake never ends.
#include "dds/handshake_watch.h"

#include <gtest/gtest.h>

#include <string>

using updraft::dds::HandshakeWatch;
using namespace std::chrono_literals;

namespace {
/// The stalled peer's name, or "" when none is.
std::string stalled_peer(const HandshakeWatch& w, HandshakeWatch::Clock::time_point now, std::chrono::milliseconds bound) {
  const auto stall = w.stalled(now, bound);
  return stall ? stall->peer : "";
}
}  // namespace

TEST(HandshakeWatch, ASecurePeerThatNeverSettlesIsStalledPastTheBound) {
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("p1", true, t0);
  w.discovered("p2", true, t0 + 1s);
  EXPECT_FALSE(w.stalled(t0 + 9s, 10s));
  w.settled("p1", t0 + 9s);  // authenticated after a while
  // Two peers known: the bound is 14 s, from p1's handshake ending.
  EXPECT_FALSE(w.stalled(t0 + 22900ms, 10s));
  EXPECT_EQ(stalled_peer(w, t0 + 23100ms, 10s), "p2");
  EXPECT_EQ(w.pending(), 1u);
}

TEST(HandshakeWatch, APeerWaitingBehindHandshakesThatStillEndIsSlowNotStalled) {
  // 30 participants started at once: this one settles a handshake every 2 s, for a minute.
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  for (int i = 0; i < 30; ++i) w.discovered("p" + std::to_string(i), true, t0);
  for (int i = 0; i < 29; ++i) {
    const auto now = t0 + std::chrono::seconds(2 * (i + 1));
    EXPECT_FALSE(w.stalled(now - 1ms, 4s)) << "at " << 2 * (i + 1) << " s";
    w.settled("p" + std::to_string(i), now);
  }
  // The last one does not end: stalled once the bound (28 s with 30 peers known) passed with
  // no handshake ending.
  EXPECT_FALSE(w.stalled(t0 + 85900ms, 4s));
  EXPECT_EQ(stalled_peer(w, t0 + 86100ms, 4s), "p29");
}

TEST(HandshakeWatch, OfAHangingPairTheLowerIdRenewsFirstAndTheOtherEndLater) {
  const HandshakeWatch::Clock::time_point t0{};
  HandshakeWatch low;
  low.set_self("0a");
  low.discovered("0b", true, t0);
  HandshakeWatch high;
  high.set_self("0b");
  high.discovered("0a", true, t0);
  // One peer known: 4.8 s for the lower end, a quarter as long again (6 s) for the higher.
  EXPECT_FALSE(low.stalled(t0 + 4700ms, 4s));
  EXPECT_EQ(stalled_peer(low, t0 + 4900ms, 4s), "0b");
  EXPECT_FALSE(high.stalled(t0 + 5900ms, 4s));
  // Should the lower end never see it (a pair hanging on one side only), the higher one mends it.
  EXPECT_EQ(stalled_peer(high, t0 + 6100ms, 4s), "0a");
}

TEST(HandshakeWatch, TheBoundGrowsWithTheSecurePeersKnown) {
  // Ten peers known, five of them settled at once: three times the bound, from then.
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  for (int i = 0; i < 10; ++i) w.discovered("p" + std::to_string(i), true, t0);
  for (int i = 5; i < 10; ++i) w.settled("p" + std::to_string(i), t0 + 1s);
  EXPECT_FALSE(w.stalled(t0 + 9900ms, 3s));
  EXPECT_EQ(stalled_peer(w, t0 + 10100ms, 3s), "p0");
}

TEST(HandshakeWatch, PlainPeersRefusedOnesAndOnesThatLeftAreNotWaitedFor) {
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("plain", false, t0);   // no identity token: never authenticates, not our business
  w.discovered("foreign", true, t0);  // another PKI: refused, which settles it
  w.settled("foreign", t0);
  w.discovered("gone", true, t0);
  w.removed("gone");
  EXPECT_FALSE(w.stalled(t0 + 1h, 10s));
  // A settled peer's announcements (every second) do not start a new wait.
  w.discovered("foreign", true, t0 + 2h);
  EXPECT_FALSE(w.stalled(t0 + 3h, 10s));
  EXPECT_EQ(w.pending(), 0u);
}

TEST(HandshakeWatch, TheLongestWaitingPeerIsNamedFirst) {
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("late", true, t0 + 5s);
  w.discovered("early", true, t0);
  w.discovered("early", true, t0 + 3s);  // announced again: the wait started at t0
  EXPECT_EQ(stalled_peer(w, t0 + 20s, 10s), "early");
}

TEST(HandshakeWatch, APeersNewParticipantSupersedesItsOldOneThatLeftWithoutAWord) {
  // A peer's process renewed its participant while our handshake with the old one was
  // pending: nothing says the old one left, but the new one comes from the same process.
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("old", true, t0, "host-b/412");
  w.discovered("other", true, t0, "host-c/77");
  w.settled("other", t0 + 1s);
  w.discovered("new", true, t0 + 3s, "host-b/412");
  EXPECT_EQ(w.pending(), 1u);
  EXPECT_FALSE(w.stalled(t0 + 8500ms, 4s));  // two peers known: 5.6 s, from the new one's discovery
  EXPECT_EQ(stalled_peer(w, t0 + 8700ms, 4s), "new");  // the new one is waited for, not the old
  w.settled("new", t0 + 9s);
  EXPECT_EQ(stalled_peer(w, t0 + 1h, 4s), "");
  // Another process on the same host, and a peer that announced no process, supersede nothing.
  w.discovered("neighbour", true, t0 + 2h, "host-b/413");
  w.discovered("foreign", true, t0 + 2h);
  w.discovered("foreign2", true, t0 + 2h);
  EXPECT_EQ(w.pending(), 3u);
  EXPECT_EQ(w.settled_count(), 2u);
}

TEST(HandshakeWatch, ARefusedPeerIsNoProgress) {
  // A participant of another PKI is refused again at each announcement: that must not keep
  // a hung handshake from being seen.
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("hung", true, t0);
  for (int s = 1; s <= 10; ++s) w.settled("foreign", t0 + std::chrono::seconds(s), false);
  EXPECT_FALSE(w.stalled(t0 + 5500ms, 4s));
  EXPECT_EQ(stalled_peer(w, t0 + 5700ms, 4s), "hung");  // two peers known: 5.6 s, from t0
}
