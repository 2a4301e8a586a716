#pragma once
/// A deterministic simulation of the sweep's coordination, as FoundationDB tests its own:
/// the farm's own loop (farm::FarmLoop over its Coordinator, the class updraft-farm runs),
/// the workers' own loop (farm::StageLoop over a WorkerBook, the class updraft-worker runs),
/// the presence book, the run log and the supervisor's policy (the state machines
/// updraft-farm, updraft-worker and `updraft run` wire to DDS) run in one process on a
/// simulated clock and network. The farm's effects (orders sent, runs persisted and counted,
/// alphas finished) and what each worker computes are the simulator's, and checked; the
/// transport (presence leases, hops) and the time a compute takes are the simulator's,
/// written to do what the services do. A seeded nemesis loses,
/// duplicates, delays and reorders messages, partitions the processes, crashes them (a
/// restart is a new instance under the same name), pauses them past their lease, crashes
/// the farm and tears or corrupts its log's tail, and forges results from instances that
/// never held the run. Invariants are checked as it goes:
/// - a run counts once, with the bytes computed for it, and the log holds it once;
/// - a result whose bytes differ from those the farm counted its run with raises an
///   integrity error, and no other result does (shown with a faulty worker);
/// - an alpha is handed out to aggregate once, with all its runs counted;
/// - a worker computes an order once, and never one of a farm lost to it since the order came
///   (its orders are dropped at the loss: nobody would count them);
/// - no order stays routed through an instance dead (or stopped) for its lease, the longest
///   a message is held up and a tick (4.8 s), once the farm has run that long;
/// - once the faults stop, the sweep ends within a bound;
/// - the coordinator keeps no instance, and no holding of one, lost longer ago than it must
///   remember (its forget_lost_after).
/// Everything derives from the seed: a failing seed replays exactly.

#include <cstdint>
#include <string>

#include "farm/farm_loop.h"
#include "farm/stage_loop.h"

namespace updraft::sim {

/// The defects planted in the farm's own loop (farm::Sabotage), to show that the invariants
/// catch them.
using farm::Sabotage;
/// The defects planted in the workers' loop (farm::StageSabotage).
using farm::StageSabotage;

struct SimOptions {
  std::uint64_t seed = 1;
  std::size_t alphas = 4;
  std::uint32_t runs_per_alpha = 200;
  std::uint32_t grid_points = 4;
  unsigned atmospheres = 1, gliders = 2, workers = 3;
  double faults_for_s = 30.0;     ///< the nemesis acts this long (or until the sweep ends)
  double settle_bound_s = 120.0;  ///< after it stops, the sweep must end within this
  double mean_fault_interval_s = 0.3;
  std::string dir;  ///< for the farm's run log (a folder of its own)
  Sabotage sabotage = Sabotage::kNone;
  StageSabotage stage_sabotage = StageSabotage::kNone;
  /// worker-1, every life of it, returns wrong bytes for every run (one unit in the last
  /// place off): a genuine worker on a bad host. With one holder per run the farm can only
  /// see it where a second holder returns the run too, and there it must raise an integrity
  /// error, each time and only then.
  bool faulty_worker = false;
};

struct SimResult {
  bool ok = true;
  std::string failure;            ///< the invariant broken, with the simulated time
  std::uint64_t events = 0;       ///< everything the simulator processed
  /// What the nemesis injected: its actions (below) and every message it lost, duplicated
  /// or held up.
  std::uint64_t faults = 0;
  std::uint64_t nemesis_actions = 0;  ///< of them, the nemesis's own: the six kinds below
  std::uint64_t forged = 0, crashes = 0, pauses = 0, partitions = 0, farm_crashes = 0, loss_bursts = 0, torn_logs = 0;
  std::uint64_t messages_lost = 0, messages_duplicated = 0, messages_delayed = 0;
  /// What the coordination did about them: members it lost, orders it took back (lost
  /// members', overdue ones), results from a second holder that matched, genuine results
  /// it refused (from an instance it had forgotten).
  std::uint64_t members_lost = 0, reissued_orders = 0, second_holders = 0, refused = 0;
  /// With a faulty worker: runs counted with its wrong bytes, and integrity errors raised
  /// (a second holder's bytes differed from those a run counted with).
  std::uint64_t wrong_counted = 0, integrity_errors = 0;
  double finished_at_s = 0.0;     ///< when the sweep ended (simulated)
  double settled_in_s = 0.0;      ///< from the faults' end to the sweep's
};

SimResult simulate(const SimOptions& options);

}  // namespace updraft::sim
