#include "sim/coordination_sim.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "support/subprocess.h"

using namespace updraft::sim;
using ::testing::HasSubstr;

namespace {

SimOptions options_in(const updraft::test::TempDir& dir, std::uint64_t seed) {
  SimOptions o;
  o.seed = seed;
  o.dir = dir.path() + "/log";
  return o;
}

}  // namespace

TEST(CoordinationSim, AMillionFaultsBreakNoInvariant) {
  // GIVEN seeds 1, 2, ... of the nemesis, until a million faults were injected
  updraft::test::TempDir dir;
  std::uint64_t events = 0, faults = 0, seeds = 0, crashes = 0, farm_crashes = 0, torn = 0, forged = 0, partitions = 0;
  std::uint64_t actions = 0, pauses = 0, after_the_faults = 0;
  double worst_settle_s = 0.0;
  for (std::uint64_t seed = 1; faults < 1'000'000; ++seed) {
    // WHEN each runs the sweep's coordination through them
    const auto r = simulate(options_in(dir, seed));
    // THEN every invariant held, and the sweep ended
    ASSERT_TRUE(r.ok) << "seed " << seed << ": " << r.failure << "\n  replay: coordination_sim --seed " << seed;
    ++seeds;
    events += r.events;
    faults += r.faults;
    crashes += r.crashes;
    farm_crashes += r.farm_crashes;
    torn += r.torn_logs;
    forged += r.forged;
    partitions += r.partitions;
    actions += r.nemesis_actions;
    pauses += r.pauses;
    if (r.settled_in_s > 0) ++after_the_faults;
    worst_settle_s = std::max(worst_settle_s, r.settled_in_s);
  }
  // ... and every kind of fault was among them, many times
  EXPECT_GT(crashes, 1000u);
  EXPECT_GT(farm_crashes, 200u);
  EXPECT_GT(torn, 100u);
  EXPECT_GT(forged, 1000u);
  EXPECT_GT(partitions, 1000u);
  EXPECT_GT(pauses, 1000u);
  // ... and many sweeps were still running when the faults stopped: the bound was tested
  EXPECT_GT(after_the_faults, seeds / 2);
  fmt::print("{} seeds: {} events, {} faults: {} nemesis actions ({} crashes, {} farm crashes, {} torn or corrupt log "
             "tails, {} pauses, {} partitions, {} forged results), the rest messages lost, duplicated or held up; {} "
             "sweeps still running when the faults stopped, the longest of them ended {:.1f} s after\n",
             seeds, events, faults, actions, crashes, farm_crashes, torn, pauses, partitions, forged, after_the_faults,
             worst_settle_s);
}

TEST(CoordinationSim, ASeedReplaysExactly) {
  updraft::test::TempDir dir;
  const auto a = simulate(options_in(dir, 77));
  const auto b = simulate(options_in(dir, 77));
  const auto c = simulate(options_in(dir, 78));
  ASSERT_TRUE(a.ok) << a.failure;
  EXPECT_EQ(a.events, b.events);
  EXPECT_EQ(a.faults, b.faults);
  EXPECT_EQ(a.messages_lost, b.messages_lost);
  EXPECT_EQ(a.finished_at_s, b.finished_at_s);
  EXPECT_NE(a.events, c.events);
}

namespace {

/// The first failure among seeds 1 ... `seeds` with `sabotage` planted in the farm's loop,
/// or `stage_sabotage` in the workers'.
std::string caught_with(const updraft::test::TempDir& dir, Sabotage sabotage,
                        StageSabotage stage_sabotage = StageSabotage::kNone, std::uint64_t seeds = 50) {
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    auto o = options_in(dir, seed);
    o.sabotage = sabotage;
    o.stage_sabotage = stage_sabotage;
    const auto r = simulate(o);
    if (!r.ok) return r.failure;
  }
  return "";
}

}  // namespace

TEST(CoordinationSim, TheInvariantsCatchEachDefectPlantedInTheFarmsOwnLoop) {
  updraft::test::TempDir dir;
  // A farm that logs a run again when a second holder's result matches: some seed shows it.
  EXPECT_THAT(caught_with(dir, Sabotage::kLogDuplicates), HasSubstr("was logged twice"));
  // A farm that never tells its coordinator of a lease that ran out.
  EXPECT_THAT(caught_with(dir, Sabotage::kIgnoreLoss), HasSubstr("order(s) routed through it"));
  // A farm that counts a duplicate again.
  EXPECT_THAT(caught_with(dir, Sabotage::kCountDuplicates), HasSubstr("was counted twice"));
  // A farm that aggregates an alpha before its last run is in.
  EXPECT_THAT(caught_with(dir, Sabotage::kAggregateEarly), HasSubstr("was aggregated before its last run"));
}

TEST(CoordinationSim, TheInvariantsCatchEachDefectPlantedInTheWorkersOwnLoop) {
  updraft::test::TempDir dir;
  // A worker that keeps the queued orders of a farm it lost, and computes them for nobody.
  // Rarer: a worker's queue is mostly empty by the time a farm's lease runs out (3 seeds of
  // the first 500 show it, the first at seed 50), so it gets 500 (2.4 s).
  EXPECT_THAT(caught_with(dir, Sabotage::kNone, StageSabotage::kKeepLostFarmsOrders, 500),
              ::testing::ContainsRegex("while holding [1-9][0-9]* of its orders, and its loop dropped 0"));
  // A worker that computes an order the network delivered twice, twice.
  EXPECT_THAT(caught_with(dir, Sabotage::kNone, StageSabotage::kComputeDuplicates), ::testing::ContainsRegex("computed order [0-9]+ of .* twice"));
}

TEST(CoordinationSim, AGenuineWorkerThatReturnsWrongBytesRaisesAnIntegrityErrorWhereverASecondHolderReturnsItsRun) {
  // GIVEN worker-1, every life of it, returning each run a unit in the last place off
  updraft::test::TempDir dir;
  std::uint64_t integrity_errors = 0, wrong_counted = 0, second_holders = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    auto o = options_in(dir, seed);
    o.faulty_worker = true;
    const auto r = simulate(o);
    // THEN every result whose bytes differ from those its run counted with raises exactly
    // one integrity error, and no other result does (checked at each result)
    ASSERT_TRUE(r.ok) << "seed " << seed << ": " << r.failure
                      << "\n  replay: coordination_sim --faulty-worker --seed " << seed;
    integrity_errors += r.integrity_errors;
    wrong_counted += r.wrong_counted;
    second_holders += r.second_holders;
  }
  // AND the faults gave second holders enough to see it, both ways: the faulty worker's runs
  // were checked, and runs it counted went unchecked (one holder per run cannot see them)
  EXPECT_GT(integrity_errors, 10u);
  EXPECT_GT(wrong_counted, 10u);
  EXPECT_GT(second_holders, 10u);
  // AND a farm that takes a differing result as the same is caught at once
  EXPECT_THAT(
      [&] {
        for (std::uint64_t seed = 1; seed <= 50; ++seed) {
          auto o = options_in(dir, seed);
          o.faulty_worker = true;
          o.sabotage = Sabotage::kPassMismatches;
          const auto r = simulate(o);
          if (!r.ok) return r.failure;
        }
        return std::string();
      }(),
      ::testing::ContainsRegex("raised 0 integrity error\\(s\\) where the farm held [1-9][0-9]* run"));
}
