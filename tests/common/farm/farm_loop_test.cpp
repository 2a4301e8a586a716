// The farm's loop as pure code: what updraft-farm does with each event, seen through its
// effects (recorded here), with no process, disk or clock.
#include "farm/farm_loop.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

using namespace updraft::farm;
using updraft::experiment::RunKey;
using ::testing::ElementsAre;
using namespace std::chrono_literals;

namespace {

/// Everything the loop asked of its process, in order.
class Recorder : public FarmEffects {
 public:
  void send(const Order& o) override { sent.push_back(o); }
  void persist(const RunKey& k, const std::vector<double>& y) override {
    persisted.push_back(k);
    persisted_outputs.push_back(y);
    sequence += "persist ";
  }
  void flush() override {
    ++flushes;
    sequence += "flush ";
  }
  void counted(const RunKey& k) override { ++counts[{k.alpha_index, k.run_index}]; }
  void refused(const Instance& worker, std::uint64_t order_id, const RunKey& k) override {
    refusals.push_back(fmt::format("{} {} ({}, {})", worker, order_id, k.alpha_index, k.run_index));
  }
  void integrity_error(const RunKey& k, const Instance& worker, const Instance& counted_from) override {
    errors.push_back(fmt::format("({}, {}) from {}, counted from {}", k.alpha_index, k.run_index, worker, counted_from));
  }

  std::vector<Order> sent;
  std::vector<RunKey> persisted;
  std::vector<std::vector<double>> persisted_outputs;
  int flushes = 0;
  std::string sequence;  ///< "persist persist flush ...": what reached the run log, in order
  std::map<std::pair<std::size_t, std::uint32_t>, int> counts;
  std::vector<std::string> refusals, errors;
};

std::vector<double> loop_outputs_of(const RunKey& k) { return {0.5 * static_cast<double>(k.alpha_index), 0.01 * k.run_index}; }

std::vector<RunOutputs> results_of(const Order& o, double salt = 0.0) {
  std::vector<RunOutputs> out;
  for (const auto& k : o.runs) {
    auto y = loop_outputs_of(k);
    y[0] += salt;
    out.push_back({k, y});
  }
  return out;
}

class FarmLoopTest : public ::testing::Test {
 protected:
  /// GIVEN a sweep of 2 alphas x 4 runs, orders of 2 runs, 2 in flight per worker, one
  /// atmosphere, one glider and two workers
  FarmLoopTest() : loop_({4, 4}, {0, 0}, options(), effects_) {
    loop_.seen({Role::kAtmosphere, "atm", "a1", "h1", 1, 1}, t_);
    loop_.seen({Role::kGlider, "gl", "g1", "h1", 2, 1}, t_);
    loop_.seen({Role::kWorker, "w1", "w1", "h1", 3, 1}, t_);
    loop_.seen({Role::kWorker, "w2", "w2", "h1", 4, 1}, t_);
  }
  static CoordinatorOptions options() {
    CoordinatorOptions o;
    o.chunk = 2;
    o.orders_per_worker = 2;
    return o;
  }
  Recorder effects_;
  FarmLoop loop_;
  Time t_{};
};

TEST_F(FarmLoopTest, ATickSendsEveryWorkersOrdersAndNoneWhileItWaitsForWorkers) {
  // waiting for a third worker (the two alive are not enough)
  loop_.await_workers(3, t_ + 10s);
  EXPECT_EQ(loop_.tick(t_).sent, 0u);
  EXPECT_EQ(loop_.tick(t_ + 9s).sent, 0u);
  EXPECT_TRUE(loop_.awaiting());
  EXPECT_TRUE(effects_.sent.empty());
  // ... until the bound: then the two alive get the work
  const auto t = loop_.tick(t_ + 10s);
  EXPECT_FALSE(loop_.awaiting());
  // 8 runs in orders of 2, two per worker: all four orders go out, each once
  EXPECT_EQ(t.sent, 4u);
  ASSERT_EQ(effects_.sent.size(), 4u);
  std::map<Instance, int> per_worker;
  for (const auto& o : effects_.sent) ++per_worker[o.route.worker];
  EXPECT_EQ(per_worker["w1"], 2);
  EXPECT_EQ(per_worker["w2"], 2);
  EXPECT_EQ(loop_.tick(t_).sent, 0u);  // their pipelines are full
}

TEST_F(FarmLoopTest, ACountedRunIsPersistedAndCountedOnceAndItsAlphaFinishesWithItsLastRun) {
  loop_.tick(t_);
  const auto orders = effects_.sent;
  // WHEN the orders of alpha 0 but its last run come in
  std::vector<Order> alpha0, alpha1;
  for (const auto& o : orders) (o.runs.front().alpha_index == 0 ? alpha0 : alpha1).push_back(o);
  ASSERT_EQ(alpha0.size(), 2u);
  const auto tally = loop_.results(alpha0[0].route.worker, alpha0[0].id, results_of(alpha0[0]), t_);
  EXPECT_EQ(tally.counted, 2u);
  EXPECT_EQ(effects_.sequence, "persist persist flush ");  // flushed once per sample, after its runs
  EXPECT_THAT(effects_.persisted, ElementsAre(alpha0[0].runs[0], alpha0[0].runs[1]));
  EXPECT_EQ(effects_.persisted_outputs[1], loop_outputs_of(alpha0[0].runs[1]));
  auto last = results_of(alpha0[1]);
  const auto missing = last.back();
  last.pop_back();
  loop_.results(alpha0[1].route.worker, alpha0[1].id, last, t_);
  // THEN alpha 0 is not finished with 3 of its 4 runs in
  EXPECT_EQ(loop_.take_finished_alpha(), std::nullopt);
  // WHEN its last run comes, and then again from the same holder (a duplicate sample)
  loop_.results(alpha0[1].route.worker, alpha0[1].id, {missing}, t_);
  const auto again = loop_.results(alpha0[1].route.worker, alpha0[1].id, {missing}, t_);
  // THEN it is finished once; the duplicate matched and was neither persisted nor counted
  EXPECT_EQ(loop_.take_finished_alpha(), std::optional<std::size_t>(0));
  EXPECT_EQ(loop_.take_finished_alpha(), std::nullopt);
  EXPECT_EQ(again.same, 1u);
  EXPECT_EQ(loop_.same(), 1u);
  EXPECT_EQ(effects_.persisted.size(), 4u);
  for (const auto& [key, n] : effects_.counts) EXPECT_EQ(n, 1) << "run (" << key.first << ", " << key.second << ")";
  EXPECT_FALSE(loop_.complete());
}

TEST_F(FarmLoopTest, AResultFromANonHolderIsRefusedAndDifferentBytesAreAnIntegrityError) {
  loop_.tick(t_);
  const Order o = effects_.sent.front();
  const Instance other = o.route.worker == "w1" ? "w2" : "w1";
  // a worker that never held these runs under this order
  const auto forged = loop_.results(other, o.id, results_of(o), t_);
  EXPECT_EQ(forged.refused, 2u);
  EXPECT_THAT(effects_.refusals,
              ElementsAre(fmt::format("{} {} ({}, {})", other, o.id, o.runs[0].alpha_index, o.runs[0].run_index),
                          fmt::format("{} {} ({}, {})", other, o.id, o.runs[1].alpha_index, o.runs[1].run_index)));
  EXPECT_TRUE(effects_.persisted.empty());
  // the holder's result counts; the same holder again with other bytes is an integrity error
  loop_.results(o.route.worker, o.id, results_of(o), t_);
  const auto differs = loop_.results(o.route.worker, o.id, results_of(o, 1.0), t_);
  EXPECT_EQ(differs.integrity_errors, 2u);
  ASSERT_EQ(effects_.errors.size(), 2u);
  EXPECT_THAT(effects_.errors[0], ::testing::HasSubstr("from " + o.route.worker + ", counted from " + o.route.worker));
  EXPECT_EQ(effects_.persisted.size(), 2u);
}

TEST_F(FarmLoopTest, ALostWorkersOrdersGoToTheOtherAndALossTwiceChangesNothing) {
  loop_.tick(t_);
  effects_.sent.clear();
  const auto lost = loop_.lost("w1", t_ + 1s);
  ASSERT_TRUE(lost.has_value());
  EXPECT_EQ(lost->orders.size(), 2u);
  EXPECT_EQ(lost->runs, 4u);
  EXPECT_EQ(loop_.lost("w1", t_ + 2s), std::nullopt);
  EXPECT_EQ(loop_.lost("never-seen", t_ + 2s), std::nullopt);
  // w2's pipeline is full: its runs wait until it answers
  EXPECT_EQ(loop_.tick(t_ + 2s).sent, 0u);
}

TEST_F(FarmLoopTest, RunsReadBackFromTheLogCountFinishTheirAlphaAndATwiceLoggedRunIsSaidSo) {
  for (std::uint32_t r = 0; r < 4; ++r) EXPECT_TRUE(loop_.restore({1, r}, loop_outputs_of({1, r})));
  EXPECT_FALSE(loop_.restore({1, 2}, loop_outputs_of({1, 2})));
  EXPECT_EQ(loop_.take_finished_alpha(), std::optional<std::size_t>(1));
  EXPECT_EQ(effects_.counts.size(), 4u);
  EXPECT_TRUE(effects_.persisted.empty());  // read back, not written again
  // only alpha 0's runs go out
  loop_.tick(t_);
  for (const auto& o : effects_.sent)
    for (const auto& k : o.runs) EXPECT_EQ(k.alpha_index, 0u);
}

TEST_F(FarmLoopTest, TheLastAwaitedWorkerToJoinStartsTheSweepBeforeTheBound) {
  loop_.await_workers(3, t_ + 10s);
  EXPECT_EQ(loop_.tick(t_).sent, 0u);
  loop_.seen({Role::kWorker, "w3", "w3", "h1", 5, 1}, t_ + 1s);
  EXPECT_EQ(loop_.tick(t_ + 1s).sent, 4u);  // 8 runs in orders of 2, to the three
  EXPECT_FALSE(loop_.awaiting());
}

TEST_F(FarmLoopTest, TheAwaitedWorkersStartTheSweepAndAWorkerLostSoonAfterHoldsNothingBack) {
  // GIVEN a farm that waits for two workers for 10 s: both are alive, so the orders go out
  loop_.await_workers(2, t_ + 10s);
  EXPECT_EQ(loop_.tick(t_).sent, 4u);
  EXPECT_FALSE(loop_.awaiting());
  // WHEN w1 is lost a second later, well within the 10 s, and w2 returns its own orders
  std::vector<Order> of_w2;
  for (const auto& o : effects_.sent)
    if (o.route.worker == "w2") of_w2.push_back(o);
  ASSERT_TRUE(loop_.lost("w1", t_ + 1s));
  for (const auto& o : of_w2) loop_.results("w2", o.id, results_of(o), t_ + 1s);
  effects_.sent.clear();
  // THEN w1's orders go to w2 at once: one worker alive does not hold the sweep again (it
  // did: a worker killed in a farm's first 10 s stopped every order until then)
  const auto t = loop_.tick(t_ + 1s);
  EXPECT_EQ(t.sent, 2u);
  for (const auto& o : effects_.sent) EXPECT_EQ(o.route.worker, "w2");
  // ... and orders overdue are re-issued as ever (30 s without results)
  EXPECT_EQ(loop_.tick(t_ + 40s).overdue.orders.size(), 2u);
}

TEST_F(FarmLoopTest, AnIntegrityErrorNamesTheHolderWhoseResultCounted) {
  loop_.tick(t_);
  std::vector<Order> of_w1, of_w2;
  for (const auto& o : effects_.sent) (o.route.worker == "w1" ? of_w1 : of_w2).push_back(o);
  // GIVEN w1 lost, w2 done with its own orders and given w1's, and w2's results of them in
  loop_.lost("w1", t_ + 1s);
  for (const auto& o : of_w2) loop_.results("w2", o.id, results_of(o), t_ + 1s);
  effects_.sent.clear();
  loop_.tick(t_ + 1s);
  ASSERT_EQ(effects_.sent.size(), 2u);
  for (const auto& o : effects_.sent) {
    ASSERT_EQ(o.route.worker, "w2");
    loop_.results("w2", o.id, results_of(o), t_ + 2s);
  }
  // WHEN w1's late results of its first order arrive, with other bytes
  const auto late = loop_.results("w1", of_w1[0].id, results_of(of_w1[0], 1.0), t_ + 3s);
  // THEN each is an integrity error naming w2, whose result counted
  EXPECT_EQ(late.integrity_errors, 2u);
  ASSERT_EQ(effects_.errors.size(), 2u);
  EXPECT_THAT(effects_.errors[0], ::testing::HasSubstr("from w1, counted from w2"));
}

TEST_F(FarmLoopTest, EachPlantedSabotageChangesWhatTheLoopDoes) {
  // (so that the simulator's catching them is about this code: tests/sim)
  loop_.sabotage_for_tests(Sabotage::kIgnoreLoss);
  EXPECT_EQ(loop_.lost("w1", t_), std::nullopt);
  loop_.sabotage_for_tests(Sabotage::kCountDuplicates);
  loop_.tick(t_);
  const Order o = effects_.sent.front();
  loop_.results(o.route.worker, o.id, results_of(o), t_);
  loop_.results(o.route.worker, o.id, results_of(o), t_);
  EXPECT_EQ((effects_.counts[{o.runs[0].alpha_index, o.runs[0].run_index}]), 2);
  loop_.sabotage_for_tests(Sabotage::kLogDuplicates);
  loop_.results(o.route.worker, o.id, results_of(o), t_);
  EXPECT_EQ(effects_.persisted.size(), 4u);
}

TEST(FarmLoopSabotage, AnAlphaHandedOutEarlyIsHandedOutOneRunBeforeItsLast) {
  Recorder effects;
  FarmLoop loop({3}, {0}, {}, effects);
  loop.sabotage_for_tests(Sabotage::kAggregateEarly);
  loop.restore({0, 0}, {1.0});
  EXPECT_EQ(loop.take_finished_alpha(), std::nullopt);
  loop.restore({0, 1}, {1.0});
  EXPECT_EQ(loop.take_finished_alpha(), std::optional<std::size_t>(0));
}

}  // namespace
