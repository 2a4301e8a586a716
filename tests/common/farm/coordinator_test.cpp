// The coordinator as a pure state machine: every interleaving of joins, losses, results
// and ticks below is a plain function call, no process and no clock.
#include "farm/coordinator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

using namespace updraft::farm;
using updraft::experiment::RunKey;
using namespace std::chrono_literals;

namespace {

Member member(Role role, const std::string& name, const std::string& instance, const std::string& host = "h1",
              unsigned lanes = 1) {
  return {role, name, instance, host, 100, lanes};
}

/// Outputs a deterministic worker would compute for a run.
std::vector<double> outputs_of(const RunKey& k, double salt = 0.0) {
  return {0.1 * static_cast<double>(k.alpha_index), 0.001 * k.run_index + salt, -0.5};
}

class CoordinatorTest : public ::testing::Test {
 protected:
  /// GIVEN a sweep of 2 alphas x 10 runs, orders of 4 runs, 2 in flight per worker, and
  /// one atmosphere and one glider.
  CoordinatorTest() : c_(2, 10, options()) {
    c_.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
    c_.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  }
  static CoordinatorOptions options() {
    CoordinatorOptions o;
    o.chunk = 4;
    o.orders_per_worker = 2;
    o.min_order_timeout = 30s;
    return o;
  }
  /// Delivers every run of `o` from its worker; returns the verdicts.
  std::vector<Verdict> deliver(const Order& o, double salt = 0.0) {
    std::vector<Verdict> v;
    for (const auto& k : o.runs) v.push_back(c_.result(o.route.worker, o.id, k, outputs_of(k, salt), t_).verdict);
    return v;
  }
  /// Orders handed out, remembered until delivered.
  std::vector<Order> assign() {
    auto orders = c_.assign(t_);
    in_flight_.insert(in_flight_.end(), orders.begin(), orders.end());
    return orders;
  }
  /// Runs the sweep to the end: every live worker delivers what it holds and what it gets.
  void finish() {
    for (int guard = 0; guard < 1000 && !c_.complete(); ++guard) {
      std::vector<Order> keep;
      for (const auto& o : in_flight_) {
        if (c_.presence().is_alive(o.route.worker)) {
          deliver(o);
        } else {
          keep.push_back(o);
        }
      }
      in_flight_ = keep;
      assign();
    }
  }
  std::vector<Order> in_flight_;
  Coordinator c_;
  Time t_{};
};

TEST_F(CoordinatorTest, WithoutAWorkerNothingIsAssignedAndTheSweepWaitsForOne) {
  EXPECT_TRUE(assign().empty());
  EXPECT_EQ(c_.waiting_for(), Role::kWorker);
}

TEST_F(CoordinatorTest, WithoutAGliderTheSweepWaitsForOne) {
  Coordinator c(1, 4, options());
  c.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
  EXPECT_TRUE(c.assign(t_).empty());
  EXPECT_EQ(c.waiting_for(), Role::kGlider);
  c.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  EXPECT_EQ(c.assign(t_).size(), 1u);
  EXPECT_EQ(c.waiting_for(), std::nullopt);
}

TEST_F(CoordinatorTest, OrdersFillEachWorkersPipelineFairlyInRunOrder) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto orders = assign();
  // 20 runs, 4 per order, 2 per worker in flight: 4 orders, alternating workers.
  ASSERT_EQ(orders.size(), 4u);
  EXPECT_EQ(orders[0].route.worker, "w1");
  EXPECT_EQ(orders[1].route.worker, "w2");
  EXPECT_EQ(orders[2].route.worker, "w1");
  EXPECT_EQ(orders[0].runs.front(), (RunKey{0, 0}));
  EXPECT_EQ(orders[1].runs.front(), (RunKey{0, 4}));
  for (const auto& o : orders) {
    EXPECT_EQ(o.runs.size(), 4u);
    EXPECT_EQ(o.route.atmosphere, "a1");
    EXPECT_EQ(o.route.glider, "g1");
  }
  EXPECT_TRUE(assign().empty()) << "pipelines are full";
  EXPECT_EQ(c_.outstanding(), 4u);
  EXPECT_EQ(c_.pending(), 4u);
}

TEST_F(CoordinatorTest, OrdersComeInMultiplesOfTheWorkersLanes) {
  Coordinator c(1, 20, [] {
    CoordinatorOptions o;
    o.chunk = 7;
    return o;
  }());
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
  c.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  c.member_seen(member(Role::kWorker, "w", "w1", "h1", 3), t_);
  const auto orders = c.assign(t_);
  ASSERT_EQ(orders.size(), 2u);
  EXPECT_EQ(orders[0].runs.size(), 6u);  // 7 rounded down to 2 x 3 lanes
  EXPECT_EQ(orders[1].runs.size(), 6u);
}

TEST_F(CoordinatorTest, TheGliderAndAtmosphereOnTheWorkersHostAreChosen) {
  c_.member_seen(member(Role::kAtmosphere, "atm", "a2", "h2"), t_);
  c_.member_seen(member(Role::kGlider, "gl", "g2", "h2"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2", "h2"), t_);
  for (const auto& o : assign()) {
    EXPECT_EQ(o.route.glider, "g2");
    EXPECT_EQ(o.route.atmosphere, "a2");
  }
}

TEST_F(CoordinatorTest, WorkSpreadsOverSeveralGlidersOfOneHost) {
  c_.member_seen(member(Role::kGlider, "gl", "g2"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  std::map<std::string, int> per_glider;
  for (const auto& o : assign()) ++per_glider[o.route.glider];
  EXPECT_EQ(per_glider["g1"], 2);
  EXPECT_EQ(per_glider["g2"], 2);
}

TEST_F(CoordinatorTest, TheFirstOrderOfAnAlphaCarriesItsControlSetUntilAResultProvesItArrived) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  auto first = assign();
  ASSERT_EQ(first.size(), 2u);
  EXPECT_THAT(first[0].control_alphas, ::testing::ElementsAre(0u));
  EXPECT_THAT(first[1].control_alphas, ::testing::ElementsAre(0u));  // not yet proven
  deliver(first[0]);
  deliver(first[1]);
  const auto next = assign();
  ASSERT_EQ(next.size(), 2u);
  // Runs 8, 9 of alpha 0 and 0, 1 of alpha 1: only alpha 1 is new to this worker.
  EXPECT_THAT(next[0].control_alphas, ::testing::ElementsAre(1u));
}

TEST_F(CoordinatorTest, AResultCountsOnceAndOnlyFromAHolder) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto orders = assign();
  const Order& o = orders[0];  // held by w1
  const RunKey k = o.runs[0];
  // WHEN another worker, or the holder under another order id, delivers it: refused.
  EXPECT_EQ(c_.result("w2", o.id, k, outputs_of(k), t_).verdict, Verdict::kNotHolder);
  EXPECT_EQ(c_.result("w1", o.id + 1, k, outputs_of(k), t_).verdict, Verdict::kNotHolder);
  EXPECT_EQ(c_.result("intruder", o.id, k, outputs_of(k), t_).verdict, Verdict::kNotHolder);
  EXPECT_EQ(c_.done(), 0u);
  // The holder's counts, once.
  EXPECT_EQ(c_.result("w1", o.id, k, outputs_of(k), t_).verdict, Verdict::kCounted);
  EXPECT_EQ(c_.result("w1", o.id, k, outputs_of(k), t_).verdict, Verdict::kSame);
  EXPECT_EQ(c_.done(), 1u);
  EXPECT_EQ(c_.outputs()[k.alpha_index][k.run_index], outputs_of(k));
}

TEST_F(CoordinatorTest, ALostWorkersOrdersGoToTheOthersFirst) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto orders = assign();
  deliver(orders[1]);  // w2's first order is in; w1 delivered nothing
  // WHEN w1's liveliness is lost
  const auto r = c_.member_lost("w1", t_);
  // THEN both its orders (8 runs) are re-issued, at the front of the queue, to w2
  EXPECT_EQ(r.orders.size(), 2u);
  EXPECT_EQ(r.runs, 8u);
  const auto again = assign();
  ASSERT_EQ(again.size(), 1u);  // w2 has one order in flight still
  EXPECT_EQ(again[0].route.worker, "w2");
  EXPECT_EQ(again[0].runs, orders[0].runs);
  finish();
  EXPECT_TRUE(c_.complete());
  EXPECT_EQ(c_.contributors(), 1u);  // w2 alone: w1 delivered nothing
}

TEST_F(CoordinatorTest, ARestartedWorkerUnderTheSameNameIsANewMemberTheOldLeaseNeverTouches) {
  c_.member_seen(member(Role::kWorker, "w1", "old"), t_);
  const auto before = assign();
  // A supervisor restarts w1 at once: the new instance joins before the old one's lease ran out.
  EXPECT_EQ(c_.member_seen(member(Role::kWorker, "w1", "new"), t_), PresenceBook::Change::kJoined);
  const auto to_new = assign();
  ASSERT_EQ(to_new.size(), 2u);
  for (const auto& o : to_new) EXPECT_EQ(o.route.worker, "new");
  // The old lease runs out: only the old instance's orders go back.
  const auto r = c_.member_lost("old", t_);
  EXPECT_EQ(r.orders.size(), 2u);
  EXPECT_TRUE(c_.presence().is_alive("new"));
  for (const auto& o : to_new) deliver(o);
  finish();
  EXPECT_TRUE(c_.complete());
  EXPECT_EQ(c_.contributors(), 1u);  // the new instance alone
}

TEST_F(CoordinatorTest, APausedWorkerLosesItsRunsComesBackAndNothingCountsTwice) {
  c_.member_seen(member(Role::kWorker, "w", "paused"), t_);
  c_.member_seen(member(Role::kWorker, "w", "other"), t_);
  const auto orders = assign();
  const Order held = orders[0];  // paused's
  ASSERT_EQ(held.route.worker, "paused");
  c_.member_lost("paused", t_);  // SIGSTOP longer than the lease
  finish();                      // the other worker does everything, the re-issued runs too
  ASSERT_TRUE(c_.complete());
  const std::size_t done = c_.done();
  // SIGCONT: it is alive again and delivers what it computed before the pause.
  EXPECT_EQ(c_.member_alive("paused", t_), PresenceBook::Change::kBack);
  for (const auto& v : deliver(held)) EXPECT_EQ(v, Verdict::kSame);
  EXPECT_EQ(c_.done(), done);
  EXPECT_EQ(c_.integrity_errors(), 0u);
}

TEST_F(CoordinatorTest, TwoHoldersThatDisagreeAreAnIntegrityErrorNamingTheCountedOne) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto orders = assign();
  const Order first = orders[0];  // w1's
  for (const auto& o : orders) {
    if (o.route.worker == "w2") deliver(o);
  }
  c_.member_lost("w1", t_);
  const auto again = assign();
  const auto it = std::find_if(again.begin(), again.end(), [&](const Order& o) { return o.runs == first.runs; });
  ASSERT_NE(it, again.end());
  deliver(*it);  // w2 counts
  c_.member_alive("w1", t_);
  const RunKey k = first.runs[0];
  const auto outcome = c_.result("w1", first.id, k, outputs_of(k, 1e-12), t_);
  EXPECT_EQ(outcome.verdict, Verdict::kIntegrityError);
  EXPECT_EQ(outcome.counted_from, "w2");
  EXPECT_EQ(c_.integrity_errors(), 1u);
  EXPECT_EQ(c_.outputs()[k.alpha_index][k.run_index], outputs_of(k)) << "the counted result stays";
}

TEST_F(CoordinatorTest, ALostGliderTakesTheOrdersRoutedThroughItBack) {
  c_.member_seen(member(Role::kGlider, "gl", "g2"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto orders = assign();
  std::size_t through_g1 = 0;
  for (const auto& o : orders) through_g1 += o.route.glider == "g1" ? 1 : 0;
  const auto r = c_.member_lost("g1", t_);
  EXPECT_EQ(r.orders.size(), through_g1);
  for (const auto& o : orders) {
    if (o.route.glider == "g2") deliver(o);
  }
  for (const auto& o : assign()) {
    EXPECT_EQ(o.route.glider, "g2");
    deliver(o);
  }
  finish();
  EXPECT_TRUE(c_.complete());
}

TEST_F(CoordinatorTest, AnOverdueOrderIsReissuedAfterTheTimeout) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const auto orders = assign();
  EXPECT_TRUE(c_.expire(t_ + 29s).orders.empty());
  const auto r = c_.expire(t_ + 31s);
  EXPECT_EQ(r.orders.size(), 2u);
  EXPECT_EQ(r.runs, 8u);
  // The late results of the first try still count: the worker held those runs.
  for (const auto& v : deliver(orders[0])) EXPECT_EQ(v, Verdict::kCounted);
}

TEST_F(CoordinatorTest, TheTimeoutGrowsWithHowLongOrdersTake) {
  Coordinator c(1, 400, [] {
    CoordinatorOptions o;
    o.chunk = 4;
    o.min_order_timeout = 1s;
    o.timeout_turnarounds = 20.0;
    return o;
  }());
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
  c.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  c.member_seen(member(Role::kWorker, "w", "w1"), t_);
  Time now = t_;
  for (int i = 0; i < 20; ++i) {
    for (const auto& o : c.assign(now)) {
      for (const auto& k : o.runs) c.result("w1", o.id, k, outputs_of(k), now + 500ms);
    }
    now += 500ms;
  }
  // Orders took 0.5 s each: 20 x 0.5 s = 10 s.
  EXPECT_NEAR(static_cast<double>(c.order_timeout().count()), 10000.0, 1.0);
}

TEST_F(CoordinatorTest, RestoredRunsAreNeverHandedOutNorCountedAgain) {
  for (std::uint32_t r = 0; r < 10; ++r) c_.restore({0, r}, outputs_of({0, r}));
  EXPECT_EQ(c_.done(), 10u);
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  std::set<std::size_t> alphas;
  const auto orders = assign();
  for (const auto& o : orders) {
    for (const auto& k : o.runs) alphas.insert(k.alpha_index);
  }
  EXPECT_THAT(alphas, ::testing::ElementsAre(1u));
  EXPECT_EQ(c_.result("w1", orders[0].id, {0, 3}, outputs_of({0, 3}), t_).verdict, Verdict::kNotHolder);
  finish();
  EXPECT_TRUE(c_.complete());
  EXPECT_EQ(c_.done(), 20u);
}

TEST_F(CoordinatorTest, ALossOfAnUnknownOrDeadInstanceChangesNothing) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  assign();
  EXPECT_TRUE(c_.member_lost("stranger", t_).orders.empty());
  EXPECT_EQ(c_.member_lost("w1", t_).orders.size(), 2u);
  EXPECT_TRUE(c_.member_lost("w1", t_).orders.empty()) << "lost twice: nothing more to take back";
}


TEST_F(CoordinatorTest, ALateFirstHolderDoesNotFreeTheRouteOfTheOrderStillBeingComputed) {
  // GIVEN an order to w1 that went overdue and was re-issued to w2
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const Order first = assign().front();
  c_.member_lost("w1", t_);  // paused: its orders go back
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  const auto again = assign();
  ASSERT_FALSE(again.empty());
  const Order second = again.front();
  ASSERT_EQ(second.runs, first.runs);
  EXPECT_EQ(c_.load_of("w2"), 2u);
  // WHEN w1 comes back and delivers the first order's runs before w2 has answered
  c_.member_alive("w1", t_);
  for (const auto& v : deliver(first)) EXPECT_EQ(v, Verdict::kCounted);
  // THEN w2's order holds nothing left to do, yet still loads w2 (it is computing it):
  // w2 gets no order beyond its depth
  EXPECT_EQ(c_.draining(), 1u);
  EXPECT_EQ(c_.load_of("w2"), 2u);
  for (const auto& o : assign()) EXPECT_NE(o.route.worker, "w2");
  // AND once w2 answers, its bytes are compared and its route is free again
  for (const auto& v : deliver(second)) EXPECT_EQ(v, Verdict::kSame);
  EXPECT_EQ(c_.draining(), 0u);
  EXPECT_EQ(c_.load_of("w2"), 1u);
  finish();
  EXPECT_TRUE(c_.complete());
  EXPECT_EQ(c_.integrity_errors(), 0u);
}

TEST_F(CoordinatorTest, ADrainingOrderWhoseWorkerIsLostIsDroppedNotReissued) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const Order first = assign().front();
  c_.member_lost("w1", t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  assign();
  c_.member_alive("w1", t_);
  deliver(first);
  ASSERT_EQ(c_.draining(), 1u);
  const auto back = c_.member_lost("w2", t_);
  EXPECT_EQ(c_.draining(), 0u);
  EXPECT_EQ(c_.load_of("w2"), 0u);
  EXPECT_EQ(c_.pending() + c_.done() + 4 * c_.outstanding(), 20u);  // the draining order's runs are done: not re-queued
}

TEST_F(CoordinatorTest, MembersLostLongAgoAreForgottenSoMemoryStaysBounded) {
  // GIVEN a long sweep through which 200 workers come, take an order, and die
  Coordinator c(1, 100'000, options());
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
  c.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  Time now = t_;
  std::size_t most_kept = 0, most_holdings = 0;
  for (int i = 0; i < 200; ++i) {
    const std::string w = "w" + std::to_string(i);
    c.member_seen(member(Role::kWorker, "w", w), now);
    for (const auto& o : c.assign(now)) {
      c.result(w, o.id, o.runs.front(), outputs_of(o.runs.front()), now);  // one result, then it dies
    }
    c.member_lost(w, now);
    now += 10s;
    c.expire(now);
    most_kept = std::max(most_kept, c.instances_kept());
    most_holdings = std::max(most_holdings, c.holdings_kept());
  }
  // THEN what is kept is that of the last minute's members (6 workers, the atmosphere and
  // the glider), not of all 200
  EXPECT_LE(most_kept, 9u);
  EXPECT_LE(most_holdings, 7u * 2 * 4);
  // AND every one of the 200 is still counted as a contributor (a count, not a set of them)
  EXPECT_EQ(c.contributors(), 200u);
  // AND a forgotten worker's late result is refused, not counted nor compared
  EXPECT_EQ(c.result("w0", 1, {0, 1}, outputs_of({0, 1}), now).verdict, Verdict::kNotHolder);
}

TEST_F(CoordinatorTest, RestoringAMillionRunsTakesOnePassNotOnePerRun) {
  // (Before, each restore erased its run from the queue: 1e6 runs took hours; now well
  // under a second. The test's time-out is the check.)
  Coordinator c(1000, 1000, options());
  for (std::size_t a = 0; a < 1000; ++a)
    for (std::uint32_t r = 0; r < 1000; ++r)
      if (r != 7) c.restore({a, r}, {});
  EXPECT_EQ(c.done(), 999'000u);
  EXPECT_EQ(c.pending(), 1000u);
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), t_);
  c.member_seen(member(Role::kGlider, "gl", "g1"), t_);
  c.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const auto orders = c.assign(t_);
  ASSERT_EQ(orders.size(), 2u);
  for (const auto& k : orders[0].runs) EXPECT_EQ(k.run_index, 7u);
}
}  // namespace

namespace {

/// GIVEN a plan of two variants swept together: variant 0 with 2 alphas x 3 runs, variant 1
/// with 1 alpha x 5 runs (plan-wide alphas 0, 1 | 2), orders of 4, one atmosphere and glider.
Coordinator two_variants() {
  CoordinatorOptions o;
  o.chunk = 4;
  o.orders_per_worker = 2;
  Coordinator c({3, 3, 5}, {0, 0, 1}, o);
  c.member_seen(member(Role::kAtmosphere, "atm", "a1"), Time{});
  c.member_seen(member(Role::kGlider, "gl", "g1"), Time{});
  return c;
}

std::size_t variant_of(std::size_t alpha) { return alpha < 2 ? 0 : 1; }

TEST(CoordinatorPlan, VariantsAreShardedTogetherButNoOrderMixesThem) {
  Coordinator c = two_variants();
  c.member_seen(member(Role::kWorker, "w", "w1"), Time{});
  c.member_seen(member(Role::kWorker, "w", "w2"), Time{});
  // WHEN the two workers' pipelines are filled
  const auto orders = c.assign(Time{});
  // THEN the 11 runs go out in plan order, cut where the variant changes: 4 + 2 of
  // variant 0, then 4 + 1 of variant 1, in flight at the same time as variant 0's
  ASSERT_EQ(orders.size(), 4u);
  std::vector<std::size_t> sizes;
  std::set<std::size_t> in_flight;
  for (const auto& o : orders) {
    sizes.push_back(o.runs.size());
    const std::size_t v = variant_of(o.runs.front().alpha_index);
    in_flight.insert(v);
    for (const auto& k : o.runs) EXPECT_EQ(variant_of(k.alpha_index), v) << "order " << o.id << " mixes variants";
    for (auto a : o.control_alphas) EXPECT_EQ(variant_of(a), v) << "order " << o.id << " asks another variant's control set";
  }
  EXPECT_THAT(sizes, ::testing::ElementsAre(4u, 2u, 4u, 1u));
  EXPECT_EQ(in_flight, (std::set<std::size_t>{0, 1}));
  EXPECT_EQ(orders[0].runs.back(), (RunKey{1, 0}));
  EXPECT_EQ(orders[1].runs.back(), (RunKey{1, 2}));
  EXPECT_EQ(orders[3].runs.back(), (RunKey{2, 4}));
  EXPECT_EQ(c.total(), 11u);
}

TEST(CoordinatorPlan, EachAlphaHasItsOwnNumberOfRuns) {
  Coordinator c = two_variants();
  c.member_seen(member(Role::kWorker, "w", "w1"), Time{});
  std::uint64_t holds_2_0 = 0;
  for (int guard = 0; guard < 20 && !c.complete(); ++guard) {
    for (const auto& o : c.assign(Time{})) {
      for (const auto& k : o.runs) {
        if (k == RunKey{2, 0}) holds_2_0 = o.id;
        c.result(o.route.worker, o.id, k, outputs_of(k), Time{});
      }
    }
  }
  ASSERT_TRUE(c.complete());
  EXPECT_EQ(c.outputs()[1].size(), 3u);
  EXPECT_EQ(c.outputs()[2].size(), 5u);
  EXPECT_EQ(c.outputs()[1][2], outputs_of({1, 2}));
  EXPECT_EQ(c.outputs()[2][4], outputs_of({2, 4}));
  // Alpha 1 has runs 0 ... 2 only: (1, 3) is nobody's, though its slot would follow (1, 2)
  // where (2, 0) is, held under `holds_2_0`.
  EXPECT_EQ(c.result("w1", holds_2_0, {1, 3}, outputs_of({1, 3}), Time{}).verdict, Verdict::kNotHolder);
  EXPECT_THROW(c.restore({1, 3}, outputs_of({1, 3})), std::out_of_range);
}

TEST(CoordinatorPlan, ARestoredVariantLeavesTheOtherAndOrdersAreStillCutAtTheBoundary) {
  Coordinator c = two_variants();
  // Variant 0 is in the run log but for run (1, 2); a record logged twice counts once.
  for (std::size_t a = 0; a < 2; ++a)
    for (std::uint32_t r = 0; r < 3; ++r)
      if (!(a == 1 && r == 2)) {
        EXPECT_TRUE(c.restore({a, r}, outputs_of({a, r})));
      }
  EXPECT_FALSE(c.restore({0, 1}, outputs_of({0, 1})));
  EXPECT_EQ(c.done(), 5u);
  c.member_seen(member(Role::kWorker, "w", "w1"), Time{});
  const auto orders = c.assign(Time{});
  ASSERT_EQ(orders.size(), 2u);
  EXPECT_THAT(orders[0].runs, ::testing::ElementsAre(RunKey{1, 2}));
  EXPECT_THAT(orders[0].control_alphas, ::testing::ElementsAre(1u));
  EXPECT_EQ(orders[1].runs.size(), 4u);
  EXPECT_EQ(orders[1].runs.front(), (RunKey{2, 0}));
  EXPECT_THAT(orders[1].control_alphas, ::testing::ElementsAre(2u));
}

TEST_F(CoordinatorTest, AWorkerTheGliderDoesNotReachGetsNoMoreOrdersWhileAnotherIsReached) {
  // GIVEN two workers, one of which never gets what the glider sends it (their DDS match
  // never completed: both are alive to the farm)
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w2"), t_);
  std::vector<Order> to_w1;
  for (const auto& o : assign()) {
    if (o.route.worker == "w1") to_w1.push_back(o);
    else deliver(o);
  }
  ASSERT_FALSE(to_w1.empty());
  // WHEN w1's orders are overdue
  t_ += 31s;
  const auto r = c_.expire(t_);
  EXPECT_EQ(r.orders.size(), to_w1.size());
  EXPECT_EQ(c_.link_failures("g1", "w1"), to_w1.size());
  EXPECT_EQ(c_.link_failures("g1", "w2"), 0u);
  // THEN what is left goes to w2 alone, and the sweep ends there
  for (int guard = 0; guard < 100 && !c_.complete(); ++guard) {
    for (const auto& o : c_.assign(t_)) {
      EXPECT_EQ(o.route.worker, "w2") << "order " << o.id << " sent to the unreached worker again";
      deliver(o);
    }
  }
  EXPECT_TRUE(c_.complete());
  EXPECT_EQ(c_.link_failures("a1", "g1"), 0u) << "the atmosphere-glider link carried orders since: good again";
}

TEST_F(CoordinatorTest, WithNoOtherRouteAFailingLinkIsTriedAgain) {
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const auto first = assign();
  ASSERT_FALSE(first.empty());
  t_ += 31s;
  c_.expire(t_);
  EXPECT_GT(c_.link_failures("g1", "w1"), 0u);
  // The only worker is still given the work (the timeout may have been a passing fault) ...
  const auto again = c_.assign(t_);
  ASSERT_FALSE(again.empty());
  EXPECT_EQ(again.front().route.worker, "w1");
  // ... and once an order gets through, the link counts as good.
  deliver(again.front());
  EXPECT_EQ(c_.link_failures("g1", "w1"), 0u);
}

TEST_F(CoordinatorTest, AGliderThatReachesTheWorkerIsPreferredToOneThatDoesNot) {
  c_.member_seen(member(Role::kGlider, "gl", "g2"), t_);
  c_.member_seen(member(Role::kWorker, "w", "w1"), t_);
  const auto first = assign();
  ASSERT_EQ(first.size(), 2u);
  // Both orders went out (one through each glider, least loaded); the one through g1 is lost.
  for (const auto& o : first) {
    if (o.route.glider == "g2") deliver(o);
  }
  t_ += 31s;
  c_.expire(t_);
  for (const auto& o : c_.assign(t_)) EXPECT_EQ(o.route.glider, "g2");
}

}  // namespace
