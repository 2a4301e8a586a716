// The renewal watchdog's rules (dds/renewal_watch.h), on a participant that says what the
// test tells it: no DDS.
#include "dds/renewal_watch.h"

#include <gtest/gtest.h>

#include "dds/handshake_watch.h"

using updraft::dds::HandshakeWatch;
using updraft::dds::RenewalPolicy;
using namespace std::chrono_literals;

namespace {

/// What dds::Participant tells the watchdog, set by the test.
struct FakeParticipant {
  bool secure_ = true;
  std::optional<HandshakeWatch::Stall> stall;
  std::optional<std::chrono::milliseconds> lost;
  bool server = false;
  mutable int stall_asked = 0;

  bool secure() const { return secure_; }
  std::optional<HandshakeWatch::Stall> stalled_peer(std::chrono::milliseconds) const {
    ++stall_asked;
    return stall;
  }
  std::optional<std::chrono::milliseconds> server_lost_for(std::chrono::milliseconds) const { return lost; }
  bool has_server() const { return server; }
};

using Watch = updraft::dds::RenewalWatch<FakeParticipant>;
const Watch::Clock::time_point t0 = Watch::Clock::time_point{} + 24h;

/// One participant's watch and what it did: renewals asked, probes made.
struct Life {
  RenewalPolicy policy;
  std::deque<Watch::Clock::time_point> renewals;
  FakeParticipant participant;
  std::unique_ptr<FakeParticipant> probe;
  int probes_made = 0;
  int renewals_asked = 0;
  std::function<std::unique_ptr<FakeParticipant>()> make = [this] {
    ++probes_made;
    return std::make_unique<FakeParticipant>();
  };
  Watch watch{policy, renewals, participant, probe, make, [this] { ++renewals_asked; }, [] { FAIL() << "wedged"; }};

  explicit Life(unsigned already_this_minute) {
    policy.max_per_minute = 2;
    for (unsigned i = 0; i < already_this_minute; ++i) renewals.push_back(t0);
  }
};

const HandshakeWatch::Stall kHung{"010fe9fe0244423e00000000", 30s};

}  // namespace

TEST(RenewalWatch, AHungHandshakeWithinTheBudgetRenews) {
  Life life(0);
  life.participant.stall = kHung;
  EXPECT_FALSE(life.watch.look(t0 + 1s, 250ms)) << "this life is over";
  EXPECT_EQ(life.renewals_asked, 1);
  EXPECT_EQ(life.renewals.size(), 1u);
}

TEST(RenewalWatch, AfterGivingUpOnAHungHandshakeAFreezePastTheLeaseStillRenews) {
  Life life(2);  // the minute's budget spent
  life.participant.stall = kHung;
  EXPECT_TRUE(life.watch.look(t0 + 1s, 250ms)) << "it goes on with this participant, and keeps watching it";
  EXPECT_EQ(life.renewals_asked, 0);
  // A minute on, the budget is back; the process is frozen past its lease.
  EXPECT_FALSE(life.watch.look(t0 + 70s, 12s));
  EXPECT_EQ(life.renewals_asked, 1);
}

TEST(RenewalWatch, AfterGivingUpOnAHungHandshakeALostServerIsStillLookedFor) {
  Life life(2);
  life.participant.stall = kHung;
  ASSERT_TRUE(life.watch.look(t0 + 1s, 250ms));
  life.participant.lost = 6s;
  EXPECT_TRUE(life.watch.look(t0 + 70s, 250ms)) << "the old one goes on while the probe looks";
  EXPECT_EQ(life.probes_made, 1);
  life.probe->server = true;
  EXPECT_FALSE(life.watch.look(t0 + 71s, 250ms)) << "the probe found a server: it takes over";
  EXPECT_EQ(life.renewals_asked, 1);
}

TEST(RenewalWatch, AHandshakeGivenUpOnIsNotRenewedForAgainInThatLife) {
  Life life(2);
  life.participant.stall = kHung;
  ASSERT_TRUE(life.watch.look(t0 + 1s, 250ms));
  const int asked = life.participant.stall_asked;
  EXPECT_TRUE(life.watch.look(t0 + 70s, 250ms)) << "renewals that did not help then would not now";
  EXPECT_EQ(life.renewals_asked, 0);
  EXPECT_EQ(life.participant.stall_asked, asked) << "nor is it asked again (nor warned about at every look)";
}

TEST(RenewalWatch, AFreezeWithTheBudgetSpentGoesOnAndIsRenewedForOnceTheBudgetIsBack) {
  Life life(2);
  EXPECT_TRUE(life.watch.look(t0 + 1s, 12s));
  EXPECT_EQ(life.renewals_asked, 0);
  EXPECT_FALSE(life.watch.look(t0 + 61s, 12s));
  EXPECT_EQ(life.renewals_asked, 1);
}

TEST(RenewalWatch, APlainParticipantIsNeverAskedAboutHandshakes) {
  Life life(0);
  life.participant.secure_ = false;
  life.participant.stall = kHung;
  EXPECT_TRUE(life.watch.look(t0 + 1s, 250ms));
  EXPECT_EQ(life.participant.stall_asked, 0);
  EXPECT_EQ(life.renewals_asked, 0);
}
