#include "sim/coordination_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <queue>
#include <set>
#include <tuple>

#include "experiment/run_log.h"
#include "farm/farm_loop.h"
#include "farm/stage_loop.h"
#include "farm/worker_book.h"
#include "util/error.h"
#include "util/rng.h"
#include "util/supervisor.h"

namespace updraft::sim {
namespace {

namespace fs = std::filesystem;
using experiment::RunKey;
using farm::Instance;
using farm::Role;

// The farm's and the processes' timing, scaled down from the real one (the same rules):
// presence every 100 ms and a 1.5 s lease, as updraft's services; orders overdue after
// 3 s (30 s in updraft-farm), members forgotten 10 s after they are lost (60 s).
constexpr double kHeartbeat_s = 0.1;
constexpr double kLease_s = 1.5;
constexpr double kTick_s = 0.1;
constexpr double kComputePerRun_s = 0.05;
constexpr double kHop_s = 0.002;
constexpr double kMaxSpike_s = 3.0;  ///< the longest a message is held up
constexpr double kForgetAfter_s = 10.0;
/// A member gone this long has its orders taken back: its lease, the longest a message
/// of it can still arrive, and the farm's tick.
constexpr double kLossNoticed_s = kLease_s + kMaxSpike_s + 3 * kTick_s;

struct RunResult {
  RunKey key;
  std::vector<double> outputs;
};

struct Message {
  enum class Kind { kPresence, kOrder, kResults } kind = Kind::kPresence;
  std::string to;        ///< process name
  Instance to_instance;  ///< the incarnation it is for ("" = whichever is up)
  farm::Member member;   ///< kPresence
  Instance farm;         ///< kOrder, kResults: the farm instance it belongs to
  farm::Order order;     ///< kOrder; kResults: its id
  Instance from_worker;  ///< kResults
  std::vector<RunResult> results;
  bool forged = false;
};

struct Process {
  std::string name;
  Role role = Role::kWorker;
  bool up = false, paused = false, term_pending = false;
  Instance instance;
  unsigned incarnation = 0;
  double started_at = 0.0;
  std::vector<Message> held;  ///< arrived while paused
  // A worker's state: its loop (the one updraft-worker runs), what it computes, and the
  // farms it hears.
  std::unique_ptr<farm::StageLoop<farm::WorkerBook>> loop;
  std::optional<farm::OrderData> current;
  bool done_while_paused = false;
  std::map<Instance, double> farms_heard;  ///< farm instances alive to this worker, last heard
  // What the simulator watches of it, by this incarnation's event count: when each order
  // was taken into its book and when each farm was last lost to it, and what it computed.
  std::uint64_t events = 0;
  std::map<std::pair<Instance, std::uint64_t>, std::uint64_t> admitted_at;
  std::map<Instance, std::uint64_t> farm_lost_at;
  std::map<std::pair<Instance, std::uint64_t>, std::uint64_t> computed_at;
  std::set<std::pair<Instance, std::uint64_t>> queued;  ///< taken in, not yet taken out
};

std::string process_of(const Instance& i) { return i.substr(0, i.find('#')); }

/// What a run computes: a function of its key alone, as the real training is.
std::vector<double> expected_outputs(const RunKey& k, std::uint32_t grid_points) {
  std::vector<double> v(grid_points);
  for (std::uint32_t j = 0; j < grid_points; ++j)
    v[j] = std::sin(0.7 * static_cast<double>(k.alpha_index) + 0.013 * k.run_index + 0.1 * j);
  return v;
}

/// What the faulty worker (SimOptions::faulty_worker) returns for a run: its true outputs
/// with the first one a bit off (one unit in the last place), as a bad host's would be.
std::vector<double> faulty_outputs(const RunKey& k, std::uint32_t grid_points) {
  auto v = expected_outputs(k, grid_points);
  v[0] = std::nextafter(v[0], 2.0);
  return v;
}

constexpr const char* kFaultyWorker = "worker-1";

class Simulation : farm::FarmEffects {
 public:
  explicit Simulation(const SimOptions& o)
      : o_(o), nemesis_(derive_seed(o.seed, 1)), network_(derive_seed(o.seed, 2)), supervisor_(children(o), policy()) {
    total_runs_ = o.alphas * o.runs_per_alpha;
    persisted_.assign(total_runs_, {});
    shape_ = {fmt::format("sim-{}", o.seed), static_cast<std::uint32_t>(o.alphas), o.runs_per_alpha, o.grid_points};
    for (const auto& c : children(o)) {
      Process p;
      p.name = c.name;
      p.role = role_of_name(c.name);
      procs_.push_back(std::move(p));
    }
    fs::remove_all(o.dir);
    fs::create_directories(o.dir);
  }

  SimResult run() {
    act(supervisor_.start(time(0.0)));
    at(0.0, [this] { farm_tick(); });
    at(0.0, [this] { supervisor_tick(); });
    schedule_fault();
    at(o_.faults_for_s, [this] { heal(); });
    while (!queue_.empty() && result_.ok && !finished_) {
      Event e = queue_.top();
      queue_.pop();
      now_ = e.t;
      ++result_.events;
      e.fn();
      if (now_ > o_.faults_for_s + o_.settle_bound_s + 1.0 && result_.ok && !finished_) {
        fail(fmt::format("the sweep did not end within {} s after the faults stopped ({} of {} runs done)",
                         o_.settle_bound_s, loop_ ? loop_->coordinator().done() : 0, total_runs_));
      }
    }
    if (result_.ok && !finished_) fail("the simulation ran out of events before the sweep ended");
    if (result_.ok && exit_code_ != 0) fail(fmt::format("the run ended with code {} ({})", exit_code_, supervisor_.cause()));
    if (result_.ok) final_checks();
    return result_;
  }

 private:
  struct Event {
    double t;
    std::uint64_t seq;
    std::function<void()> fn;
  };
  struct Later {
    bool operator()(const Event& a, const Event& b) const { return a.t != b.t ? a.t > b.t : a.seq > b.seq; }
  };
  struct Partition {
    std::set<std::string> side;
    double until;
    bool one_way = false;  ///< only what leaves `side` is lost (a route that works one way)
  };

  static std::vector<SupervisedChild> children(const SimOptions& o) {
    std::vector<SupervisedChild> c{{"farm", "farm", true}};
    for (unsigned i = 1; i <= o.atmospheres; ++i) c.push_back({fmt::format("atmosphere-{}", i), "atmosphere", false});
    for (unsigned i = 1; i <= o.gliders; ++i) c.push_back({fmt::format("glider-{}", i), "glider", false});
    for (unsigned i = 1; i <= o.workers; ++i) c.push_back({fmt::format("worker-{}", i), "worker", false});
    return c;
  }
  static SupervisorOptions policy() {
    SupervisorOptions s;
    s.restarts.max_restarts_per_minute = 1000;  // the nemesis crashes far more often than a cluster does
    return s;
  }
  static Role role_of_name(const std::string& name) {
    if (name == "farm") return Role::kFarm;
    if (name.rfind("atmosphere", 0) == 0) return Role::kAtmosphere;
    if (name.rfind("glider", 0) == 0) return Role::kGlider;
    return Role::kWorker;
  }

  farm::Time time(double t_s) const {
    return farm::Time{} + std::chrono::hours(1) + std::chrono::duration_cast<farm::Clock::duration>(std::chrono::duration<double>(t_s));
  }
  void at(double t_s, std::function<void()> fn) { queue_.push({t_s, seq_++, std::move(fn)}); }
  void fail(const std::string& why) {
    if (!result_.ok) return;
    result_.ok = false;
    result_.failure = fmt::format("t={:.3f} s, event {}: {}", now_, result_.events, why);
  }
  Process* find(const std::string& name) {
    for (auto& p : procs_)
      if (p.name == name) return &p;
    return nullptr;
  }
  std::size_t index(const RunKey& k) const { return k.alpha_index * o_.runs_per_alpha + k.run_index; }

  // --- the network --------------------------------------------------------------------
  bool blocked(const std::string& a, const std::string& b) const {
    for (const auto& p : partitions_) {
      if (now_ >= p.until || p.side.count(a) == p.side.count(b)) continue;
      if (!p.one_way || p.side.count(a)) return true;
    }
    return false;
  }
  void send(const std::string& from, const Message& m) {
    if (blocked(from, m.to) || network_.uniform01() < loss_rate_) {
      ++result_.messages_lost;
      ++result_.faults;
      return;
    }
    const int copies = network_.uniform01() < duplicate_rate_ ? 2 : 1;
    if (copies == 2) {
      ++result_.messages_duplicated;
      ++result_.faults;
    }
    for (int c = 0; c < copies; ++c) {
      double delay = kHop_s * (1.0 + 4.0 * network_.uniform01());
      if (network_.uniform01() < spike_rate_) {  // held up: overtaken by later ones
        delay += network_.uniform(0.2, kMaxSpike_s);
        ++result_.messages_delayed;
        ++result_.faults;
      }
      at(now_ + delay, [this, from, m] { deliver(from, m); });
    }
  }
  void deliver(const std::string& from, const Message& m) {
    Process* p = find(m.to);
    if (!p || !p->up) return;
    if (blocked(from, m.to)) {
      ++result_.messages_lost;
      ++result_.faults;
      return;
    }
    if (!m.to_instance.empty() && m.to_instance != p->instance) return;  // for an incarnation that is gone
    if (p->paused) {
      p->held.push_back(m);
      return;
    }
    handle(*p, m);
  }

  // --- processes ----------------------------------------------------------------------
  void start_process(const std::string& name) {
    Process& p = *find(name);
    p.up = true;
    p.paused = p.term_pending = p.done_while_paused = false;
    p.held.clear();
    p.current.reset();
    p.farms_heard.clear();
    p.events = 0;
    p.admitted_at.clear();
    p.farm_lost_at.clear();
    p.computed_at.clear();
    p.queued.clear();
    ++p.incarnation;
    p.instance = fmt::format("{}#{}", p.name, p.incarnation);
    p.started_at = now_;
    if (p.role == Role::kFarm) {
      start_farm(p);
    } else {
      if (p.role == Role::kWorker) {
        p.loop = std::make_unique<farm::StageLoop<farm::WorkerBook>>();
        p.loop->sabotage_for_tests(o_.stage_sabotage);
      }
      heartbeat(p.name, p.incarnation);
    }
  }
  void heartbeat(const std::string& name, unsigned incarnation) {
    Process& p = *find(name);
    if (!p.up || p.incarnation != incarnation) return;
    if (!p.paused) {
      Message m;
      m.kind = Message::Kind::kPresence;
      m.to = "farm";
      m.member = {p.role, p.name, p.instance, p.role == Role::kWorker ? "host-b" : "host-a", p.incarnation, 4};
      send(p.name, m);
      // A farm not heard for its lease is lost to a worker, as Fast DDS's liveliness tells
      // updraft-worker; its loop drops the farm's queued orders.
      for (auto it = p.farms_heard.begin(); it != p.farms_heard.end();) {
        if (now_ - it->second <= kLease_s) {
          ++it;
          continue;
        }
        std::size_t held = 0;
        for (auto q = p.queued.begin(); q != p.queued.end();) {
          if (q->first != it->first) {
            ++q;
            continue;
          }
          ++held;
          q = p.queued.erase(q);
        }
        const auto dropped = p.loop->lost(it->first, time(now_));
        if (!dropped || *dropped != held)
          fail(fmt::format("{} lost {} while holding {} of its orders, and its loop dropped {}", p.instance, it->first, held,
                           dropped ? std::to_string(*dropped) : "none: it did not see a farm lost"));
        p.farm_lost_at[it->first] = ++p.events;
        it = p.farms_heard.erase(it);
      }
      if (p.loop) p.loop->tick(time(now_));
    }
    at(now_ + kHeartbeat_s, [this, name, incarnation] { heartbeat(name, incarnation); });
  }
  /// The process ended (crash, signal or done): the supervisor hears of it at once.
  void exit_process(Process& p, int code) {
    if (!p.up) return;
    p.up = false;
    p.paused = false;
    died_at_[p.instance] = now_;
    paused_at_.erase(p.instance);
    if (p.role == Role::kFarm) stop_farm();
    act(supervisor_.exited(p.name, code, time(now_)));
  }
  void pause(Process& p, double for_s) {
    p.paused = true;
    const unsigned inc = p.incarnation;
    paused_at_[p.instance] = now_;
    at(now_ + for_s, [this, name = p.name, inc] { resume(name, inc); });
  }
  void resume(const std::string& name, unsigned incarnation) {
    Process& p = *find(name);
    if (!p.up || p.incarnation != incarnation || !p.paused) return;
    p.paused = false;
    p.started_at = std::max(p.started_at, now_);  // (for the farm: running again since now)
    paused_at_.erase(p.instance);
    if (p.term_pending) {
      exit_process(p, 128 + SIGTERM);
      return;
    }
    auto held = std::move(p.held);
    p.held.clear();
    for (const auto& m : held) {
      if (!p.up || p.incarnation != incarnation) return;
      handle(p, m);
    }
    if (p.done_while_paused) finish_compute(p);
  }
  void signal(const std::string& name, int sig) {
    Process& p = *find(name);
    if (!p.up) return;
    if (sig == SIGKILL) {
      exit_process(p, 128 + SIGKILL);
    } else if (p.paused) {
      p.term_pending = true;  // a stopped process acts on SIGTERM when it runs again
    } else {
      at(now_ + 0.01, [this, name, inc = p.incarnation] {
        Process& q = *find(name);
        if (q.up && q.incarnation == inc) exit_process(q, 128 + SIGTERM);
      });
    }
  }
  void act(const std::vector<Supervisor::Action>& actions) {
    for (const auto& a : actions) {
      switch (a.kind) {
        case Supervisor::Action::Kind::kStart: start_process(a.child); break;
        case Supervisor::Action::Kind::kSignal: signal(a.child, a.signal); break;
        case Supervisor::Action::Kind::kFinish:
          finished_ = true;
          exit_code_ = a.exit_code;
          break;
        case Supervisor::Action::Kind::kLog: break;
      }
    }
  }
  void supervisor_tick() {
    if (finished_) return;
    act(supervisor_.tick(time(now_)));
    at(now_ + kTick_s, [this] { supervisor_tick(); });
  }

  void handle(Process& p, const Message& m) {
    switch (p.role) {
      case Role::kFarm:
        if (m.kind == Message::Kind::kPresence) farm_presence(m.member);
        if (m.kind == Message::Kind::kResults) farm_results(m);
        break;
      case Role::kAtmosphere:
      case Role::kGlider: {
        if (m.kind != Message::Kind::kOrder) break;
        // The order's next hop: the atmosphere's air goes to the glider, the glider's
        // flight to the worker.
        Message next = m;
        next.to_instance = p.role == Role::kAtmosphere ? m.order.route.glider : m.order.route.worker;
        next.to = process_of(next.to_instance);
        at(now_ + kHop_s, [this, name = p.name, inc = p.incarnation, m, next] {
          Process& q = *find(name);
          if (!q.up || q.incarnation != inc) return;
          if (q.paused) {
            q.held.push_back(m);  // stopped while computing it: it goes on when it runs again
            return;
          }
          send(name, next);
        });
        break;
      }
      case Role::kWorker:
        if (m.kind == Message::Kind::kPresence) {
          p.farms_heard[m.member.instance] = now_;
          p.loop->seen(m.member, time(now_));
        }
        worker_order(p, m);
        break;
      default: break;
    }
  }

  // --- a worker -------------------------------------------------------------------------
  void worker_order(Process& p, const Message& m) {
    if (m.kind != Message::Kind::kOrder) return;
    farm::OrderData d;
    d.farm = m.farm;
    d.atmosphere = m.order.route.atmosphere;
    d.glider = m.order.route.glider;
    d.order_id = m.order.id;
    d.runs = m.order.runs;
    d.teacher_m_s.resize(d.runs.size());
    d.flown.resize(d.runs.size());
    for (std::uint32_t a : m.order.control_alphas) d.control.push_back({a, experiment::FlightView{}});
    const std::pair<Instance, std::uint64_t> key{d.farm, d.order_id};
    if (p.loop->admit(std::move(d)) == farm::Intake::kQueued) {
      p.admitted_at[key] = ++p.events;
      p.queued.insert(key);
    }
    maybe_compute(p);
  }
  void maybe_compute(Process& p) {
    if (p.current || p.paused || !p.up) return;
    auto next = p.loop->next();
    if (!next) return;
    // A lost farm's orders leave the book, and so does the memory of them (it would grow
    // with every sweep): an order that comes again after its farm was lost may be
    // computed again.
    const std::pair<Instance, std::uint64_t> key{next->farm, next->order_id};
    const auto lost = p.farm_lost_at.find(key.first);
    const std::uint64_t lost_at = lost == p.farm_lost_at.end() ? 0 : lost->second;
    const auto before = p.computed_at.find(key);
    if (before != p.computed_at.end() && before->second > lost_at)
      fail(fmt::format("{} computed order {} of {} twice", p.instance, key.second, key.first));
    p.queued.erase(key);
    const auto admitted = p.admitted_at.find(key);
    if (admitted == p.admitted_at.end()) {
      fail(fmt::format("{} computed order {} of {}, which it never took in", p.instance, key.second, key.first));
    } else if (lost_at > admitted->second) {
      fail(fmt::format("{} computed order {} of {}, which it had lost since the order came", p.instance, key.second, key.first));
    }
    p.computed_at[key] = ++p.events;
    const double took = kComputePerRun_s * static_cast<double>(next->runs.size());
    p.current = std::move(next);
    at(now_ + took, [this, name = p.name, inc = p.incarnation] {
      Process& q = *find(name);
      if (!q.up || q.incarnation != inc || !q.current) return;
      if (q.paused) {
        q.done_while_paused = true;
        return;
      }
      finish_compute(q);
    });
  }
  void finish_compute(Process& p) {
    p.done_while_paused = false;
    if (!p.current) return;
    Message m;
    m.kind = Message::Kind::kResults;
    m.to = "farm";
    m.farm = p.current->farm;
    m.order.id = p.current->order_id;
    m.from_worker = p.instance;
    const bool faulty = o_.faulty_worker && p.name == kFaultyWorker;
    for (const auto& k : p.current->runs)
      m.results.push_back({k, faulty ? faulty_outputs(k, o_.grid_points) : expected_outputs(k, o_.grid_points)});
    p.current.reset();
    send(p.name, m);
    maybe_compute(p);
  }

  // --- the farm ---------------------------------------------------------------------------
  void start_farm(Process& p) {
    farm::CoordinatorOptions c;
    c.chunk = 8;
    c.orders_per_worker = 2;
    c.min_order_timeout = std::chrono::milliseconds(3000);
    c.forget_lost_after = std::chrono::milliseconds(static_cast<long long>(kForgetAfter_s * 1000));
    // The farm's own loop, as updraft-farm runs it, with this simulator as its effects.
    loop_ = std::make_unique<farm::FarmLoop>(std::vector<std::uint32_t>(o_.alphas, o_.runs_per_alpha),
                                             std::vector<std::size_t>(o_.alphas, 0), c,
                                             static_cast<farm::FarmEffects&>(*this));
    loop_->sabotage_for_tests(o_.sabotage);
    farm_instance_ = p.instance;
    last_heard_.clear();
    lost_at_.clear();
    assigned_.clear();
    assigned_to_.clear();
    logged_.assign(total_runs_, 0);
    counted_.assign(total_runs_, 0);
    held_.assign(total_runs_, {});
    aggregated_.assign(o_.alphas, 0);
    try {
      log_ = std::make_unique<experiment::RunLog>(
          o_.dir, shape_,
          [&](std::size_t alpha, std::uint32_t run, std::vector<double> outputs) {
            const RunKey k{alpha, run};
            if (outputs != persisted_[index(k)])
              fail(fmt::format("the run log gave run ({}, {}) other bytes than were persisted", alpha, run));
            ++logged_[index(k)];
            held_[index(k)] = outputs;
            if (!loop_->restore(k, std::move(outputs)))
              fail(fmt::format("the run log holds run ({}, {}) twice", alpha, run));
          },
          experiment::RunLogOptions{false});
    } catch (const std::exception& e) {
      fail(fmt::format("the farm could not reopen its run log: {}", e.what()));
      return;
    }
    if (header_bytes_ == 0) header_bytes_ = fs::file_size(log_->path());
    if (log_->cut_bytes() > 0) ++cut_logs_;
  }
  void stop_farm() {
    loop_.reset();
    log_.reset();
  }
  bool farm_running() {
    Process* f = find("farm");
    return f && f->up && !f->paused && loop_;
  }
  void farm_presence(const farm::Member& m) {
    last_heard_[m.instance] = now_;
    if (loop_->seen(m, time(now_)) != farm::PresenceBook::Change::kNone) lost_at_.erase(m.instance);
  }
  void log_run(const RunKey& k, const std::vector<double>& outputs) {
    if (logged_[index(k)]++ > 0) fail(fmt::format("run ({}, {}) was logged twice", k.alpha_index, k.run_index));
    persisted_[index(k)] = outputs;
    log_->append(k.alpha_index, k.run_index, outputs);
  }
  // The farm loop's effects: what updraft-farm does with them, the simulator does here, and
  // checks.
  void send(const farm::Order& order) override {
    for (const auto& k : order.runs) {
      assigned_.insert({order.route.worker, order.id, index(k)});
      ++assigned_to_[order.route.worker];
    }
    Message m;
    m.kind = Message::Kind::kOrder;
    m.to_instance = order.route.atmosphere;
    m.to = process_of(m.to_instance);
    m.farm = farm_instance_;
    m.order = order;
    send("farm", m);
  }
  void persist(const RunKey& k, const std::vector<double>& outputs) override {
    // What counts is what the result being handled carries for the run, which a worker
    // computed.
    const auto carried = carried_now_.find(index(k));
    if (carried == carried_now_.end() || outputs != carried->second || !computed(k, outputs))
      fail(fmt::format("run ({}, {}) counted with other bytes than computed", k.alpha_index, k.run_index));
    if (outputs != expected_outputs(k, o_.grid_points)) ++result_.wrong_counted;
    held_[index(k)] = outputs;
    log_run(k, outputs);
  }
  /// Bytes some worker computed for run `k`: the true ones, or the faulty worker's.
  bool computed(const RunKey& k, const std::vector<double>& outputs) const {
    return outputs == expected_outputs(k, o_.grid_points) ||
           (o_.faulty_worker && outputs == faulty_outputs(k, o_.grid_points));
  }
  void flush() override { log_->flush(); }
  void counted(const RunKey& k) override {
    if (counted_[index(k)]++ > 0) fail(fmt::format("run ({}, {}) was counted twice", k.alpha_index, k.run_index));
  }
  void refused(const Instance&, std::uint64_t, const RunKey& k) override { refused_now_.insert(index(k)); }
  void integrity_error(const RunKey& k, const Instance&, const Instance&) override {
    // Only a faulty worker's bytes differ from another holder's; farm_results checks that
    // each such run raised one, and no other did.
    if (!o_.faulty_worker)
      fail(fmt::format("integrity error on run ({}, {}): two holders' bytes differ", k.alpha_index, k.run_index));
    raised_now_.insert(index(k));
    ++result_.integrity_errors;
  }
  /// The alphas the loop hands out as finished: each once, with every run of it counted.
  void aggregate_finished_alphas() {
    while (const auto a = loop_->take_finished_alpha()) {
      if (aggregated_[*a]++ > 0) fail(fmt::format("alpha {} was aggregated twice", *a));
      std::uint32_t in = 0;
      for (std::uint32_t r = 0; r < o_.runs_per_alpha; ++r) in += counted_[index({*a, r})] > 0 ? 1 : 0;
      if (in < o_.runs_per_alpha)
        fail(fmt::format("alpha {} was aggregated before its last run: {} of its {} runs in", *a, in, o_.runs_per_alpha));
    }
  }

  void farm_results(const Message& m) {
    if (m.farm != farm_instance_) return;  // another farm's order (the wire check refuses it)
    std::vector<farm::RunOutputs> runs;
    for (const auto& r : m.results) runs.push_back({r.key, r.outputs});
    // Runs the farm holds with other bytes than these: each must raise an integrity error,
    // unless its result is refused (the sender does not hold it).
    std::set<std::size_t> differ;
    carried_now_.clear();
    for (const auto& r : m.results) {
      const auto& held = held_[index(r.key)];
      if (!held.empty() && held != r.outputs) differ.insert(index(r.key));
      carried_now_[index(r.key)] = r.outputs;
    }
    refused_now_.clear();
    raised_now_.clear();
    const auto tally = loop_->results(m.from_worker, m.order.id, std::move(runs), time(now_));
    std::set<std::size_t> should_raise;
    for (const auto i : differ)
      if (refused_now_.count(i) == 0) should_raise.insert(i);
    if (raised_now_ != should_raise || tally.integrity_errors != should_raise.size()) {
      fail(fmt::format("a result from {} under order {} raised {} integrity error(s) where the farm held {} run(s) "
                       "of it with other bytes",
                       m.from_worker, m.order.id, tally.integrity_errors, should_raise.size()));
    }
    if (m.forged && tally.refused != m.results.size()) {
      fail(fmt::format("a forged result for run ({}, {}) from {} under order {} was not refused",
                       m.results.front().key.alpha_index, m.results.front().key.run_index, m.from_worker, m.order.id));
    }
    if (!m.forged) {
      result_.second_holders += tally.same;
      result_.refused += tally.refused;
    }
    aggregate_finished_alphas();
    if (loop_->complete()) {
      // Every alpha was handed out to aggregate in this farm's life, once.
      for (std::size_t a = 0; a < o_.alphas; ++a) {
        if (aggregated_[a] != 1) fail(fmt::format("the sweep ended with alpha {} handed out {} times", a, aggregated_[a]));
      }
      result_.finished_at_s = now_;
      result_.settled_in_s = std::max(0.0, now_ - o_.faults_for_s);
      exit_process(*find("farm"), 0);
    }
  }
  void farm_tick() {
    if (finished_) return;
    at(now_ + kTick_s, [this] { farm_tick(); });
    if (!farm_running()) return;
    const auto t = time(now_);
    for (const auto& [instance, heard] : last_heard_) {
      if (now_ - heard <= kLease_s) continue;
      if (const auto lost = loop_->lost(instance, t)) {
        result_.reissued_orders += lost->orders.size();
        lost_at_[instance] = now_;
        ++result_.members_lost;
      }
    }
    result_.reissued_orders += loop_->tick(t).overdue.orders.size();
    aggregate_finished_alphas();
    for (const auto& q : procs_) {
      if (q.role != Role::kWorker) continue;
      Message m;
      m.kind = Message::Kind::kPresence;
      m.to = q.name;
      m.member = {Role::kFarm, "farm", farm_instance_, "host-a", 0, 1};
      send("farm", m);
    }
    const auto waiting = loop_->coordinator().waiting_for();
    act(supervisor_.need(waiting ? farm::role_name(*waiting) : "", t));
    check_invariants();
  }

  void check_invariants() {
    if (!farm_running()) return;
    check_memory();
    // The farm must have been running for as long as a loss takes to be noticed.
    if (now_ - find("farm")->started_at < kLossNoticed_s) return;
    // No order stays routed through an instance that died (or stopped) that long ago.
    for (auto it = died_at_.begin(); it != died_at_.end();) {
      if (now_ - it->second > kLossNoticed_s + kForgetAfter_s) {
        it = died_at_.erase(it);
        continue;
      }
      if (now_ - it->second > kLossNoticed_s && loop_->coordinator().orders_through(it->first) > 0)
        fail(fmt::format("{} died {:.1f} s ago and still has {} order(s) routed through it", it->first, now_ - it->second,
                         loop_->coordinator().orders_through(it->first)));
      ++it;
    }
    for (const auto& [instance, since] : paused_at_)
      if (now_ - since > kLossNoticed_s && loop_->coordinator().orders_through(instance) > 0)
        fail(fmt::format("{} has been stopped for {:.1f} s and still has order(s) routed through it", instance, now_ - since));
  }
  void check_memory() {
    // What is kept of instances and holdings: no more than of members alive or lost lately.
    std::size_t kept = 0, holdings = 0;
    for (const auto& [instance, heard] : last_heard_) {
      const auto lost = lost_at_.find(instance);
      const bool recent = lost == lost_at_.end() || now_ - lost->second <= kForgetAfter_s + 2 * kTick_s;
      if (!recent) continue;
      ++kept;
      const auto a = assigned_to_.find(instance);
      if (a != assigned_to_.end()) holdings += a->second;
    }
    if (loop_->coordinator().instances_kept() > kept)
      fail(fmt::format("the coordinator keeps {} instances; {} are alive or were lost in the last {} s",
                       loop_->coordinator().instances_kept(), kept, kForgetAfter_s));
    if (loop_->coordinator().holdings_kept() > holdings)
      fail(fmt::format("the coordinator keeps {} holdings; those of members alive or lost lately are {}",
                       loop_->coordinator().holdings_kept(), holdings));
  }

  // --- the nemesis ------------------------------------------------------------------------
  void schedule_fault() {
    const double dt = -o_.mean_fault_interval_s * std::log(1.0 - nemesis_.uniform01());
    if (now_ + dt >= o_.faults_for_s) return;
    at(now_ + dt, [this] {
      if (finished_ || healed_) return;
      inject();
      schedule_fault();
    });
  }
  Process* pick_up(bool farm_too) {
    std::vector<Process*> up;
    for (auto& p : procs_)
      if (p.up && (farm_too || p.role != Role::kFarm)) up.push_back(&p);
    return up.empty() ? nullptr : up[nemesis_.below(up.size())];
  }
  void inject() {
    const auto before = result_.crashes + result_.farm_crashes + result_.pauses + result_.partitions + result_.forged +
                        result_.loss_bursts;
    act_nemesis();
    const auto after = result_.crashes + result_.farm_crashes + result_.pauses + result_.partitions + result_.forged +
                       result_.loss_bursts;
    result_.faults += after - before;
    result_.nemesis_actions += after - before;
  }
  void act_nemesis() {
    const double u = nemesis_.uniform01();
    if (u < 0.22) {  // a process crashes; its supervisor restarts it under its name
      if (Process* p = pick_up(false)) {
        ++result_.crashes;
        exit_process(*p, 128 + SIGKILL);
      }
    } else if (u < 0.25) {  // the farm crashes; the tail of its log may be torn or corrupt
      Process* f = find("farm");
      if (!f || !f->up) return;
      ++result_.farm_crashes;
      const std::string path = log_ ? log_->path() : "";
      exit_process(*f, 128 + SIGKILL);
      if (!path.empty()) damage_tail(path);
    } else if (u < 0.46) {  // a process is stopped (SIGSTOP), often past its lease
      Process* p = pick_up(true);
      if (p && !p->paused) {
        ++result_.pauses;
        // Mostly a few seconds; now and then past the time a lost member is forgotten.
        pause(*p, nemesis_.uniform01() < 0.1 ? nemesis_.uniform(8.0, 15.0) : nemesis_.uniform(0.3, 5.0));
      }
    } else if (u < 0.60) {  // the network splits in two for a while
      Partition part;
      for (const auto& p : procs_)
        if (nemesis_.uniform01() < 0.5) part.side.insert(p.name);
      part.until = now_ + nemesis_.uniform(0.3, 8.0);
      part.one_way = nemesis_.uniform01() < 0.3;
      partitions_.push_back(std::move(part));
      ++result_.partitions;
    } else if (u < 0.72) {  // a burst of loss
      ++result_.loss_bursts;
      loss_rate_ = 0.3;
      at(now_ + 2.0, [this] {
        if (!healed_) loss_rate_ = kBaseLoss;
      });
    } else {  // a result from an instance that never held the run under that order
      forge();
    }
  }
  void damage_tail(const std::string& path) {
    const auto size = fs::file_size(path);
    const double u = nemesis_.uniform01();
    if (size <= header_bytes_ + 8) return;
    if (u < 0.5) {  // torn: the last bytes never reached the disk
      const auto cut = 1 + nemesis_.below(std::min<std::uint64_t>(40, size - header_bytes_));
      fs::resize_file(path, size - cut);
      ++result_.torn_logs;
    } else if (u < 0.75) {  // corrupt: a byte of the last record flipped
      const auto at_byte = size - 1 - nemesis_.below(std::min<std::uint64_t>(24, size - header_bytes_));
      std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
      f.seekg(static_cast<std::streamoff>(at_byte));
      char c = 0;
      f.get(c);
      f.seekp(static_cast<std::streamoff>(at_byte));
      f.put(static_cast<char>(c ^ 0x5a));
      ++result_.torn_logs;
    }
  }
  void forge() {
    if (!loop_ || last_heard_.empty()) return;
    std::vector<Instance> workers;
    for (const auto& [instance, heard] : last_heard_)
      if (process_of(instance).rfind("worker", 0) == 0) workers.push_back(instance);
    workers.push_back("intruder#1");  // and one the farm never heard of
    const Instance from = workers[nemesis_.below(workers.size())];
    const RunKey key{nemesis_.below(o_.alphas), static_cast<std::uint32_t>(nemesis_.below(o_.runs_per_alpha))};
    const std::uint64_t order = 1 + nemesis_.below(400);
    if (assigned_.count({from, order, index(key)})) return;  // that one it did hold
    Message m;
    m.kind = Message::Kind::kResults;
    m.to = "farm";
    m.farm = farm_instance_;
    m.order.id = order;
    m.from_worker = from;
    m.results.push_back({key, std::vector<double>(o_.grid_points, 42.0)});
    m.forged = true;
    ++result_.forged;
    send("intruder", m);
  }
  void heal() {
    healed_ = true;
    partitions_.clear();
    loss_rate_ = duplicate_rate_ = spike_rate_ = 0.0;
    for (auto& p : procs_)
      if (p.up && p.paused) resume(p.name, p.incarnation);
  }

  void final_checks() {
    std::vector<int> in_log(total_runs_, 0);
    experiment::RunLog reread(
        o_.dir, shape_,
        [&](std::size_t alpha, std::uint32_t run, std::vector<double> outputs) {
          const RunKey k{alpha, run};
          if (outputs != persisted_[index(k)]) fail("the finished log holds other bytes than were persisted");
          ++in_log[index(k)];
        },
        experiment::RunLogOptions{false});
    for (std::size_t i = 0; i < total_runs_; ++i)
      if (in_log[i] != 1) {
        fail(fmt::format("the finished log holds run {} {} times", i, in_log[i]));
        break;
      }
  }

  static constexpr double kBaseLoss = 0.02;
  SimOptions o_;
  Rng nemesis_, network_;
  Supervisor supervisor_;
  SimResult result_;
  std::priority_queue<Event, std::vector<Event>, Later> queue_;
  std::uint64_t seq_ = 0;
  double now_ = 0.0;
  bool finished_ = false, healed_ = false;
  int exit_code_ = -1;
  std::vector<Process> procs_;
  std::vector<Partition> partitions_;
  double loss_rate_ = kBaseLoss, duplicate_rate_ = 0.02, spike_rate_ = 0.03;
  std::map<Instance, double> died_at_, paused_at_;
  // The farm: its coordination state and log, and what the simulator keeps beside them
  // to check them.
  std::unique_ptr<farm::FarmLoop> loop_;
  std::unique_ptr<experiment::RunLog> log_;
  Instance farm_instance_;
  experiment::RunLogShape shape_;
  std::size_t total_runs_ = 0;
  std::uintmax_t header_bytes_ = 0;
  std::uint64_t cut_logs_ = 0;
  std::map<Instance, double> last_heard_, lost_at_;
  std::set<std::tuple<Instance, std::uint64_t, std::size_t>> assigned_;
  std::map<Instance, std::size_t> assigned_to_;
  std::vector<int> logged_, counted_;  ///< per run: times logged, times counted (this farm's life)
  std::vector<std::vector<double>> held_;  ///< per run: the bytes this farm counted it with
  std::set<std::size_t> refused_now_;      ///< runs refused in the results being handled
  std::set<std::size_t> raised_now_;       ///< runs it raised an integrity error on
  std::map<std::size_t, std::vector<double>> carried_now_;  ///< what the results being handled carry
  std::vector<std::vector<double>> persisted_;  ///< per run: the bytes last given to the log (every farm life)
  std::vector<int> aggregated_;         ///< per alpha: times handed out as finished
};

}  // namespace

SimResult simulate(const SimOptions& options) {
  if (options.dir.empty()) throw std::invalid_argument("simulate: options.dir is empty");
  Simulation s(options);
  auto r = s.run();
  std::error_code ec;
  fs::remove_all(options.dir, ec);
  return r;
}

}  // namespace updraft::sim
