#pragma once
/// The sweep coordinator's decisions as a pure state machine: members seen and lost,
/// results and ticks go in; orders to send, results to persist and what to report come out.
/// No DDS, disk or clock inside (time is passed in), so every interleaving of failures is a
/// unit test; updraft-farm wires it to DDS and to its run log.
///
/// Rules:
/// - Orders are addressed along a route (atmosphere -> glider -> worker instances), at most
///   `orders_per_worker` outstanding per worker, `chunk` runs each, rounded to a multiple of
///   the worker's lanes. Alphas may come in groups (the variants of a study, each with its
///   own runs per alpha): an order never holds runs of two groups.
/// - A member whose liveliness is lost takes its outstanding orders with it: their runs not
///   yet in go back to the front of the queue. So does an order overdue by the timeout.
/// - An overdue order marks the links of its route (atmosphere -> glider, glider -> worker)
///   as failing: two live members that do not reach each other (a DDS match that never
///   completed) would otherwise get the same order again and again. Routes avoid failing
///   links while another route has none; a link that carries an order through is good again.
/// - A result counts only from a worker instance that holds or has held the run under that
///   order id; anything else is refused. The first result of a run counts; a later one from
///   another holder is compared byte for byte (the computation is deterministic) and a
///   difference is an integrity error naming both.

#include <chrono>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "experiment/run_key.h"
#include "farm/presence.h"

namespace updraft::farm {

struct CoordinatorOptions {
  unsigned chunk = 64;             ///< runs per order (rounded down to a multiple of the lanes)
  unsigned orders_per_worker = 2;  ///< outstanding orders per worker (the pipeline's depth)
  /// An order is overdue after max(min_order_timeout, timeout_turnarounds x the mean time
  /// an order took so far): a lost sample without a lost member is re-issued, not waited for.
  std::chrono::milliseconds min_order_timeout{30'000};
  double timeout_turnarounds = 20.0;
  /// A member lost this long ago is forgotten, with everything kept of it (its holdings,
  /// load, links, control sets): a late result from it is then refused, not compared.
  std::chrono::milliseconds forget_lost_after{60'000};
};

/// The instances that carry an order, end to end.
struct Route {
  Instance atmosphere;
  Instance glider;
  Instance worker;
  bool involves(const Instance& i) const { return atmosphere == i || glider == i || worker == i; }
};

struct Order {
  std::uint64_t id = 0;
  Route route;
  std::vector<experiment::RunKey> runs;
  std::vector<std::uint32_t> control_alphas;  ///< alphas whose control set the worker lacks
};

enum class Verdict {
  kCounted,         ///< first result of the run: persist it
  kSame,            ///< a second holder's result, identical byte for byte
  kIntegrityError,  ///< a second holder's result that differs from the counted one
  kNotHolder,       ///< from an instance that never held the run under that order
};

struct ResultOutcome {
  Verdict verdict = Verdict::kNotHolder;
  Instance counted_from;  ///< kSame, kIntegrityError: the worker whose result counted ("" = the run log)
};

/// Orders taken back (from a lost member or overdue) and the runs that went back to the queue.
struct Reissue {
  std::vector<std::uint64_t> orders;
  std::size_t runs = 0;
};

class Coordinator {
 public:
  Coordinator(std::size_t alphas, std::uint32_t runs_per_alpha, CoordinatorOptions options = {});
  /// Alphas with their own number of runs each, in groups (group_of_alpha: one per alpha,
  /// non-decreasing) that no order mixes.
  Coordinator(std::vector<std::uint32_t> runs_per_alpha, std::vector<std::size_t> group_of_alpha,
              CoordinatorOptions options = {});

  /// A run persisted by an earlier coordinator (resume): done, never handed out. False when
  /// it was done already (a record logged twice).
  bool restore(const experiment::RunKey& key, std::vector<double> outputs);

  PresenceBook::Change member_seen(const Member& m, Time now);
  PresenceBook::Change member_alive(const Instance& instance, Time now);
  /// Liveliness lost: every outstanding order routed through the member is re-issued.
  Reissue member_lost(const Instance& instance, Time now);

  /// One run's result from `worker` under `order_id`.
  ResultOutcome result(const Instance& worker, std::uint64_t order_id, const experiment::RunKey& key,
                       std::vector<double> outputs, Time now);

  /// Re-issues the orders overdue at `now`, and forgets members lost long ago.
  Reissue expire(Time now);
  /// The orders to send now, filling every live worker's pipeline from the queue.
  std::vector<Order> assign(Time now);

  std::size_t total() const { return done_.size(); }
  std::size_t done() const { return done_count_; }
  bool complete() const { return done_count_ == done_.size(); }
  /// Runs waiting to be handed out.
  std::size_t pending() const { return done_.size() - done_count_ - in_orders_; }
  std::size_t outstanding() const { return outstanding_.size(); }
  /// Orders that hold nothing left to do but whose worker has not answered yet.
  std::size_t draining() const;
  /// What is kept per instance (presence, load, control sets, links) and of holdings: for
  /// checks that memory stays bounded.
  std::size_t instances_kept() const;
  std::size_t holdings_kept() const { return holdings_; }
  /// Outstanding orders routed through `instance` (as atmosphere, glider or worker).
  std::size_t orders_through(const Instance& instance) const;
  /// Worker, atmosphere or glider instance that load_ counts an order against.
  unsigned load_of(const Instance& i) const { return load(i); }
  /// outputs[alpha][run] of every run done so far (empty where not done).
  const std::vector<std::vector<std::vector<double>>>& outputs() const { return outputs_; }
  const PresenceBook& presence() const { return presence_; }
  /// The role the sweep waits for (no live member of it while work remains), if any.
  std::optional<Role> waiting_for() const;
  /// How many worker instances had results counted: a process restarted is counted once for
  /// each of its lives, and so is one forgotten (lost past forget_lost_after) that came back
  /// and counted again. A count, not a set: over hours of restarts nothing grows but it.
  std::size_t contributors() const { return contributors_; }
  std::size_t integrity_errors() const { return integrity_errors_; }
  /// The current order timeout.
  std::chrono::milliseconds order_timeout() const;
  /// Overdue orders through the link from `upstream` to `downstream` since it last carried one.
  unsigned link_failures(const Instance& upstream, const Instance& downstream) const { return failures(upstream, downstream); }

 private:
  struct Holding {
    Instance worker;
    std::uint64_t order_id;
  };
  struct Outstanding {
    Order order;
    Time issued;
    std::size_t remaining;  ///< its runs not yet counted (0: draining, see the rules)
  };
  std::size_t index(const experiment::RunKey& k) const { return first_run_[k.alpha_index] + k.run_index; }
  void take_back(std::uint64_t order_id, Reissue& into);
  /// Drops what is kept of forgotten instances.
  void forget(const std::vector<Instance>& instances);
  /// Drops the queue's entries of runs done since (restore() leaves them, for O(1) a run).
  void purge_pending();
  /// The member of `role` for a link from/to `peer`: fewest failures of that link, then on
  /// `prefer_host`, then least loaded.
  const Member* pick(Role role, const std::string& prefer_host, const Instance& peer) const;
  unsigned failures(const Instance& a, const Instance& b) const;
  unsigned load(const Instance& i) const;

  const std::vector<std::uint32_t> runs_per_alpha_;
  const std::vector<std::size_t> group_of_alpha_;
  std::vector<std::size_t> first_run_;  ///< per alpha: index() of its run 0
  const CoordinatorOptions options_;
  PresenceBook presence_;
  std::vector<std::vector<std::vector<double>>> outputs_;
  std::vector<bool> done_;
  std::vector<Instance> counted_by_;
  std::vector<std::vector<Holding>> holders_;
  std::size_t done_count_ = 0;
  std::vector<experiment::RunKey> pending_;  ///< a queue; front = back of the vector (see assign); may hold done runs
  bool pending_dirty_ = false;               ///< restored runs are still in pending_
  std::size_t in_orders_ = 0;                ///< the sum of the outstanding orders' `remaining`
  std::size_t holdings_ = 0;
  std::map<std::uint64_t, Outstanding> outstanding_;
  std::map<Instance, unsigned> load_;                     ///< outstanding orders through each member
  std::map<Instance, std::vector<bool>> has_control_;     ///< per worker: alphas it has returned a result for
  std::size_t contributors_ = 0;
  std::map<std::pair<Instance, Instance>, unsigned> link_failures_;  ///< (upstream, downstream)
  std::size_t integrity_errors_ = 0;
  std::uint64_t next_order_id_ = 1;
  double mean_turnaround_s_ = 0.0;
  std::size_t turnarounds_ = 0;
};

}  // namespace updraft::farm
