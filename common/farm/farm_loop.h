#pragma once
/// The farm's loop as pure code: what updraft-farm does with each event (a member seen,
/// alive again or lost; a results sample; a tick of its clock; a run read back from its run
/// log) as calls on its Coordinator, and what comes of them as effects on its process (send
/// an order, persist a run, count it, refuse a result, report an integrity error) and as
/// alphas whose runs are all in, to aggregate. No DDS, no disk, no clock: updraft-farm wires
/// the effects to DDS and its run logs, and the coordination simulator (tests/sim) drives
/// this same class on its simulated clock and network, so a defect here is one it can catch.

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "farm/coordinator.h"

namespace updraft::farm {

/// Deliberate defects planted in the loop, to show that the simulator's invariants catch
/// them. Only tests set one (FarmLoop::sabotage_for_tests); the farm runs with none.
enum class Sabotage {
  kNone,
  kLogDuplicates,    ///< persists a run again when a second holder's result matches
  kIgnoreLoss,       ///< never tells the coordinator that a member's lease ran out
  kCountDuplicates,  ///< counts a run again when a second holder's result matches
  kAggregateEarly,   ///< hands an alpha out as finished when all but its last run are in
  kPassMismatches,   ///< takes a second holder's differing result as the same
};

/// What the loop does to the world, through its process.
class FarmEffects {
 public:
  virtual ~FarmEffects() = default;
  /// Route `order` to its atmosphere.
  virtual void send(const Order& order) = 0;
  /// Persist a run's result the moment it counts (the run log).
  virtual void persist(const experiment::RunKey& key, const std::vector<double>& outputs) = 0;
  /// Everything persisted from one results sample is flushed (once per sample).
  virtual void flush() = 0;
  /// A run counted: from a worker, or read back from the run log.
  virtual void counted(const experiment::RunKey& key) = 0;
  /// A result from `worker` that the coordinator refused: the run is not held by it under
  /// `order_id`.
  virtual void refused(const Instance& worker, std::uint64_t order_id, const experiment::RunKey& key) = 0;
  /// Two holders' results of one run differ; `counted_from` is the one that counted ("" = the
  /// run log).
  virtual void integrity_error(const experiment::RunKey& key, const Instance& worker, const Instance& counted_from) = 0;
};

/// One run's result as a results sample carries it.
struct RunOutputs {
  experiment::RunKey key;
  std::vector<double> outputs;
};

/// What one results sample came to.
struct ResultsTally {
  std::size_t counted = 0, same = 0, refused = 0, integrity_errors = 0;
};

/// What one tick did.
struct TickOutcome {
  Reissue overdue;          ///< orders re-issued for want of results within the timeout
  std::size_t sent = 0;     ///< orders sent
};

class FarmLoop {
 public:
  /// The coordinator's alphas (runs of each, and the groups no order mixes) and options;
  /// `effects` outlives the loop.
  FarmLoop(std::vector<std::uint32_t> runs_per_alpha, std::vector<std::size_t> group_of_alpha,
           CoordinatorOptions options, FarmEffects& effects);

  /// A run read back from the run log at start: counted, never handed out. False (and
  /// nothing counted) when it was in already: the log holds it twice.
  bool restore(const experiment::RunKey& key, std::vector<double> outputs);

  PresenceBook::Change seen(const Member& m, Time now);
  PresenceBook::Change alive(const Instance& instance, Time now);
  /// Its lease ran out: its outstanding orders are re-issued. Nullopt when it was not alive
  /// (lost already, or never seen): nothing changes.
  std::optional<Reissue> lost(const Instance& instance, Time now);

  /// A results sample from `worker` under `order_id`: each run counted (persisted, then
  /// flushed once), matched, refused or found to differ.
  ResultsTally results(const Instance& worker, std::uint64_t order_id, std::vector<RunOutputs> runs, Time now);

  /// No order before `workers` workers are alive at once, or before `until` (so that the
  /// first orders are spread over the workers a launcher started together). Once either
  /// holds, orders go out for the rest of the sweep: a worker lost later, however soon,
  /// holds nothing back (its orders go to the others).
  void await_workers(unsigned workers, Time until);
  /// Still waiting for the workers of await_workers.
  bool awaiting() const { return awaiting_; }

  /// Re-issues what is overdue, and, unless awaiting workers, sends the orders that fill
  /// every live worker's pipeline.
  TickOutcome tick(Time now);

  /// An alpha whose runs are all counted, once each (in the order they completed).
  std::optional<std::size_t> take_finished_alpha();

  bool complete() const { return coordinator_.complete(); }
  const Coordinator& coordinator() const { return coordinator_; }
  /// Results of a second holder that matched the counted one, so far.
  std::size_t same() const { return same_; }

  void sabotage_for_tests(Sabotage s) { sabotage_ = s; }

 private:
  void count(const experiment::RunKey& key);

  Coordinator coordinator_;
  FarmEffects& effects_;
  std::vector<std::uint32_t> runs_per_alpha_;
  std::vector<std::uint32_t> counted_per_alpha_;
  std::deque<std::size_t> finished_;
  std::size_t same_ = 0;
  bool awaiting_ = false;
  unsigned await_workers_ = 0;
  Time await_until_{};
  Sabotage sabotage_ = Sabotage::kNone;
};

}  // namespace updraft::farm
