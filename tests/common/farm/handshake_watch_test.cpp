// Secure peers whose handshake never ends.
#include "farm/handshake_watch.h"

#include <gtest/gtest.h>

using updraft::farm::HandshakeWatch;
using namespace std::chrono_literals;

TEST(HandshakeWatch, ASecurePeerThatNeverSettlesIsStalledPastTheBound) {
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("p1", true, t0);
  w.discovered("p2", true, t0 + 1s);
  EXPECT_FALSE(w.stalled(t0 + 9s, 10s));
  w.settled("p1");  // authenticated after a while
  EXPECT_FALSE(w.stalled(t0 + 10500ms, 10s));
  EXPECT_EQ(w.stalled(t0 + 11500ms, 10s), "p2");
  EXPECT_EQ(w.pending(), 1u);
}

TEST(HandshakeWatch, PlainPeersRefusedOnesAndOnesThatLeftAreNotWaitedFor) {
  HandshakeWatch w;
  const HandshakeWatch::Clock::time_point t0{};
  w.discovered("plain", false, t0);   // no identity token: never authenticates, not our business
  w.discovered("foreign", true, t0);  // another PKI: refused, which settles it
  w.settled("foreign");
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
  EXPECT_EQ(w.stalled(t0 + 20s, 10s), "early");
}
