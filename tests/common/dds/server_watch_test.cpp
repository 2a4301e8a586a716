// A Discovery Server lost and not regained.
#include "dds/server_watch.h"

#include <gtest/gtest.h>

using updraft::dds::ServerWatch;
using namespace std::chrono_literals;

namespace {
const std::string kServer0 = "4453005f4550524f53494d41";  // fast-discovery-server -i 0
const std::string kServer2 = "4453025f4550524f53494d41";  // -i 2
const std::string kPeer = "010fe9fe0244423e00000000";
const ServerWatch::Clock::time_point t0{};
}  // namespace

TEST(ServerWatch, KnowsTheServersPrefixesOfFastDdsAndItsOwnList) {
  EXPECT_TRUE(ServerWatch::is_default_server_prefix(kServer0));
  EXPECT_TRUE(ServerWatch::is_default_server_prefix(kServer2));
  EXPECT_FALSE(ServerWatch::is_default_server_prefix(kPeer));
  EXPECT_FALSE(ServerWatch::is_default_server_prefix("4453005f4550524f53494d"));  // one byte short
  EXPECT_FALSE(ServerWatch::is_default_server_prefix("4453005f4550524f53494d42"));
  const ServerWatch own({"0102030405060708090a0b0c"});
  EXPECT_TRUE(own.is_server("0102030405060708090a0b0c"));
  EXPECT_TRUE(own.is_server(kServer0));
  EXPECT_FALSE(own.is_server(kPeer));
}

TEST(ServerWatch, AServerLostAndNotBackIsReportedPastTheBound) {
  ServerWatch w;
  w.discovered(kServer0);
  w.discovered(kPeer);
  EXPECT_FALSE(w.lost_for(t0 + 1h, 5s)) << "a server known is not lost";
  w.removed(kServer0, t0);
  EXPECT_FALSE(w.lost_for(t0 + 5s, 5s));
  ASSERT_TRUE(w.lost_for(t0 + 5001ms, 5s));
  EXPECT_EQ(*w.lost_for(t0 + 7s, 5s), 7s);
}

TEST(ServerWatch, AServerBackInTimeIsNoLoss) {
  ServerWatch w;
  w.discovered(kServer0);
  w.removed(kServer0, t0);
  w.discovered(kServer0);  // back
  EXPECT_FALSE(w.lost_for(t0 + 1h, 5s));
}

TEST(ServerWatch, OneServerOfTwoLeftIsNoLossAndTheLossCountsFromTheLastOne) {
  ServerWatch w;
  w.discovered(kServer0);
  w.discovered(kServer2);
  w.removed(kServer0, t0);
  EXPECT_FALSE(w.lost_for(t0 + 1h, 5s));
  w.removed(kServer2, t0 + 10s);
  EXPECT_FALSE(w.lost_for(t0 + 14s, 5s));
  EXPECT_EQ(*w.lost_for(t0 + 16s, 5s), 6s);
}

TEST(ServerWatch, PeersThatAreNoServersAndAParticipantWithoutServersNeverCount) {
  ServerWatch w;
  w.discovered(kPeer);
  w.removed(kPeer, t0);
  w.removed(kServer0, t0);  // never known
  EXPECT_FALSE(w.lost_for(t0 + 1h, 5s));
}
