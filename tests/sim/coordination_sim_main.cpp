// coordination_sim: the sweep's coordination under a seeded nemesis (coordination_sim.h).
//   coordination_sim --seed N            replays one seed and prints what it did
//   coordination_sim --events E          seeds 1, 2, ... until E simulated events in all
//   coordination_sim --first S --seeds K K seeds from S
// Exit 0 when every seed kept every invariant; 1, printing each failing seed, otherwise.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "sim/coordination_sim.h"

int main(int argc, char** argv) {
  CLI::App app{"coordination_sim: the farm's coordination under a seeded nemesis, deterministically"};
  std::optional<std::uint64_t> seed;
  std::uint64_t first = 1, seeds = 0, events = 0;
  std::string sabotage = "none";
  double faults_s = 30.0;
  bool faulty_worker = false;
  app.add_option("--seed", seed, "replay this seed alone, printing what it did");
  app.add_option("--first", first, "the first seed of a series")->capture_default_str();
  app.add_option("--seeds", seeds, "how many seeds");
  app.add_option("--events", events, "run seeds until this many simulated events in all");
  app.add_option("--faults-s", faults_s, "simulated seconds of faults per seed")->capture_default_str();
  app.add_option("--sabotage", sabotage, "a deliberate defect to show the invariants catch it")
      ->check(CLI::IsMember({"none", "log-duplicates", "ignore-loss", "count-duplicates", "aggregate-early",
                             "keep-lost-farms-orders", "compute-duplicates", "pass-mismatches"}));
  app.add_flag("--faulty-worker", faulty_worker, "worker-1 returns wrong bytes for every run (a genuine worker on a bad host)");
  CLI11_PARSE(app, argc, argv);
  if (!seed && seeds == 0 && events == 0) seeds = 100;
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("coordination_sim.{}", getpid());
  updraft::sim::SimOptions o;
  o.dir = dir.string();
  o.faults_for_s = faults_s;
  using updraft::sim::Sabotage;
  o.sabotage = sabotage == "log-duplicates"     ? Sabotage::kLogDuplicates
               : sabotage == "ignore-loss"      ? Sabotage::kIgnoreLoss
               : sabotage == "count-duplicates" ? Sabotage::kCountDuplicates
               : sabotage == "aggregate-early"  ? Sabotage::kAggregateEarly
               : sabotage == "pass-mismatches"  ? Sabotage::kPassMismatches
                                                : Sabotage::kNone;
  o.faulty_worker = faulty_worker;
  using updraft::sim::StageSabotage;
  o.stage_sabotage = sabotage == "keep-lost-farms-orders" ? StageSabotage::kKeepLostFarmsOrders
                     : sabotage == "compute-duplicates"   ? StageSabotage::kComputeDuplicates
                                                          : StageSabotage::kNone;
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t total_events = 0, total_faults = 0, failed = 0, ran = 0, wrong_counted = 0, integrity_errors = 0;
  double worst_settle_s = 0.0;
  for (std::uint64_t s = seed ? *seed : first;; ++s) {
    if (seed && s != *seed) break;
    if (!seed && seeds > 0 && ran >= seeds) break;
    if (!seed && seeds == 0 && total_events >= events) break;
    o.seed = s;
    const auto r = updraft::sim::simulate(o);
    ++ran;
    total_events += r.events;
    total_faults += r.faults;
    wrong_counted += r.wrong_counted;
    integrity_errors += r.integrity_errors;
    worst_settle_s = std::max(worst_settle_s, r.settled_in_s);
    if (seed || !r.ok)
      fmt::print("seed {}: {} events, {} faults ({} nemesis actions: {} crashes, {} farm crashes, {} torn or corrupt log tails, {} pauses, "
                 "{} partitions, {} forged results; {} messages lost, {} duplicated, {} held up); {} members lost, {} orders "
                 "taken back, {} results from a second holder, {} refused; sweep done at {:.1f} s simulated{}\n",
                 s, r.events, r.faults, r.nemesis_actions, r.crashes, r.farm_crashes, r.torn_logs, r.pauses, r.partitions, r.forged,
                 r.messages_lost, r.messages_duplicated, r.messages_delayed, r.members_lost, r.reissued_orders,
                 r.second_holders, r.refused, r.finished_at_s,
                 r.ok ? "" : fmt::format("\n  FAILED: {}\n  replay: {} --seed {}{}", r.failure, argv[0], s,
                                         (sabotage == "none" ? "" : " --sabotage " + sabotage) +
                                             (faulty_worker ? " --faulty-worker" : "")));
    if (!r.ok) ++failed;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("{} seeds, {} simulated events, {} faults injected, in {:.1f} s; worst time to finish after the faults "
             "stopped {:.1f} s simulated; {} seed(s) failed\n",
             ran, total_events, total_faults, wall_s, worst_settle_s, failed);
  if (faulty_worker) {
    fmt::print("the faulty worker: {} integrity errors raised where a second holder returned its runs; {} runs counted "
               "with its wrong bytes (with one holder per run, only a second holder can show them)\n",
               integrity_errors, wrong_counted);
  }
  return failed ? 1 : 0;
}
