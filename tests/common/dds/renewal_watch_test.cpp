// The renewal watchdog's rules (dds/renewal_watch.h), on a participant that says what the
// test tells it: no DDS.
#include "dds/renewal_watch.h"

#include <gtest/gtest.h>

#include <stdexcept>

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
  mutable std::chrono::milliseconds stall_bound{0};  ///< the patience last asked with

  bool secure() const { return secure_; }
  std::optional<HandshakeWatch::Stall> stalled_peer(std::chrono::milliseconds bound) const {
    ++stall_asked;
    stall_bound = bound;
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
  bool make_fails = false;
  std::function<std::unique_ptr<FakeParticipant>()> make = [this] {
    ++probes_made;
    if (make_fails) throw std::runtime_error("no transport");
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

TEST(RenewalWatch, AHandshakeGivenUpOnIsLetBeForTenMinutesThenWatchedForAgain) {
  Life life(2);
  life.participant.stall = kHung;
  ASSERT_TRUE(life.watch.look(t0 + 1s, 250ms));
  const int asked = life.participant.stall_asked;
  EXPECT_TRUE(life.watch.look(t0 + 70s, 250ms)) << "renewals that did not help then would not now";
  EXPECT_TRUE(life.watch.look(t0 + 600s, 250ms));
  EXPECT_EQ(life.renewals_asked, 0);
  EXPECT_EQ(life.participant.stall_asked, asked) << "nor is it asked again (nor warned about at every look)";
  // Ten minutes on, a handshake that hangs (the same peer's or a later one's) is renewed for.
  EXPECT_FALSE(life.watch.look(t0 + 601s, 250ms));
  EXPECT_EQ(life.renewals_asked, 1);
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

TEST(RenewalWatch, EachRenewalOfTheLastMinuteDoublesThePatienceWithAHandshake) {
  Life fresh(0);
  fresh.participant.stall = std::nullopt;
  EXPECT_TRUE(fresh.watch.look(t0 + 1s, 250ms));
  EXPECT_EQ(fresh.participant.stall_bound, fresh.policy.handshake_bound);
  Life once(1);
  EXPECT_TRUE(once.watch.look(t0 + 1s, 250ms));
  EXPECT_EQ(once.participant.stall_bound, 2 * once.policy.handshake_bound);
  // A minute on, that renewal no longer counts.
  EXPECT_TRUE(once.watch.look(t0 + 61s, 250ms));
  EXPECT_EQ(once.participant.stall_bound, once.policy.handshake_bound);
}

TEST(RenewalWatch, AFreezeDropsAProbeMadeBeforeItRatherThanTakeItOn) {
  Life life(0);
  life.participant.lost = 6s;
  ASSERT_TRUE(life.watch.look(t0 + 1s, 250ms));
  ASSERT_TRUE(life.probe);
  EXPECT_FALSE(life.watch.look(t0 + 2s, 12s));
  EXPECT_EQ(life.probe, nullptr) << "frozen as long as the old one: the next life makes a new one";
  EXPECT_EQ(life.renewals_asked, 1);
}

TEST(RenewalWatch, ALostServerWithTheBudgetSpentMakesNoProbeAndOneThatCannotBeMadeRenews) {
  Life spent(2);
  spent.participant.lost = 6s;
  EXPECT_TRUE(spent.watch.look(t0 + 1s, 250ms));
  EXPECT_EQ(spent.probes_made, 0);
  EXPECT_EQ(spent.renewals_asked, 0);
  Life failing(0);
  failing.participant.lost = 6s;
  failing.make_fails = true;
  EXPECT_FALSE(failing.watch.look(t0 + 1s, 250ms)) << "the main thread tries again after deleting the old one";
  EXPECT_EQ(failing.probes_made, 1);
  EXPECT_EQ(failing.renewals_asked, 1);
  EXPECT_EQ(failing.probe, nullptr);
}

TEST(RenewalWatch, AFreezeOfExactlyTheBoundIsNone) {
  Life life(0);
  EXPECT_TRUE(life.watch.look(t0 + 1s, life.policy.frozen_bound));
  EXPECT_EQ(life.renewals_asked, 0);
  EXPECT_FALSE(life.watch.look(t0 + 2s, life.policy.frozen_bound + 1ms));
}
