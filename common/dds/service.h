#pragma once
/// The one process skeleton of every updraft service: command line -> what it serves (the
/// pipeline's plan: pipeline/service.h) and DDS participant -> application object (its constructor throws on failure) -> run until
/// SIGINT/SIGTERM or done -> orderly stop.

#include <CLI/CLI.hpp>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds/participant.h"
#include "dds/renewal_watch.h"

namespace updraft::dds {

/// Options every service takes.
struct ServiceOptions {
  /// One experiment, or several swept together as one plan (experiment/plan.h); live
  /// modes take one.
  std::vector<std::string> experiments{"deploy/experiments/paper.textproto"};
  std::string name;  ///< operator-given name; default <host>-<pid>
  std::optional<int> domain;
  std::string qos;
  std::string log_level = "info";
  /// A PKI folder (`updraft pki init`): this process then runs under DDS-Security with the
  /// identity and permissions of its role on `security_host` (default: this machine).
  std::string security;
  std::string security_host;
  /// Descriptors above 2 that this program is given open and names on its command line
  /// (the farm's --progress-fd): a restart of the program (util::restart_self) keeps them.
  std::vector<int> kept_descriptors;
  /// >0: air and flight-state batches of orders of up to this many runs go by Fast DDS
  /// data-sharing (shared memory) to readers on this host that share too; other hosts, and
  /// DDS-Security, keep UDP. 0: UDP only.
  unsigned data_sharing_runs = 0;
};

void add_service_options(CLI::App& app, ServiceOptions& options);

/// Live modes fly one experiment: false (and a line on stderr naming `mode`) when given several.
bool one_experiment(const ServiceOptions& options, const std::string& mode);

/// SIGINT/SIGTERM turned into a stop request that threads can wait on. Construct it before
/// any other thread starts: it blocks those signals so that only its own thread takes them.
/// Destroyed, it gives the constructing thread its signal mask back (a Ctrl-C after a farm
/// sweep inside `updraft study` stops the study again).
class StopSignal {
 public:
  StopSignal();
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  bool stop_requested() const { return stop_.load(); }
  void request_stop();
  /// True once SIGINT or SIGTERM arrived (a stop the process was asked for, not one it made).
  bool signalled() const { return signalled_.load(); }
  /// Clears a stop the process made itself (to start its work again); a signal stays.
  void reset();
  /// The work is done, what follows only hands it over (writing results, a last sample):
  /// no new participant is made for it any more (with_participant_renewal), whatever
  /// comes up meanwhile. Stays set through reset().
  void finish_work() { work_finished_.store(true); }
  bool work_finished() const { return work_finished_.load(); }
  /// Waits up to `timeout`; true when stop was requested.
  bool wait_for(std::chrono::milliseconds timeout);
  /// Wakes waiters without stopping (new work arrived).
  void notify();

 private:
  std::atomic<bool> stop_{false};
  std::atomic<bool> signalled_{false};
  std::atomic<bool> work_finished_{false};
  std::atomic<bool> quit_thread_{false};
  sigset_t previous_mask_;  ///< the constructing thread's mask, restored on destruction
  std::mutex mutex_;
  std::condition_variable cv_;
  bool notified_ = false;
  std::thread thread_;
};

/// Samples handed from DDS listener threads to the service's own thread: the work happens
/// there, not in the callback (making a writer inside a Fast DDS listener deadlocks, and a
/// slow callback holds up the reader).
template <class T>
class Inbox {
 public:
  explicit Inbox(StopSignal& stop) : stop_(stop) {}

  void push(T item) {
    {
      std::lock_guard lock(mutex_);
      items_.push_back(std::move(item));
    }
    stop_.notify();
  }

  /// Calls `handle(item)` for everything pushed, in order, until stop is requested, and
  /// `tick()` between items and at least every `tick_period` (liveliness, housekeeping).
  template <class Handle, class Tick>
  void serve(Handle&& handle, Tick&& tick, std::chrono::milliseconds tick_period = std::chrono::milliseconds(200)) {
    while (!stop_.stop_requested()) {
      tick();
      std::deque<T> batch;
      {
        std::lock_guard lock(mutex_);
        batch.swap(items_);
      }
      if (batch.empty()) {
        stop_.wait_for(tick_period);
        continue;
      }
      for (auto& item : batch) {
        handle(item);
        tick();
        if (stop_.stop_requested()) return;
      }
    }
  }
  template <class Handle>
  void serve(Handle&& handle) {
    serve(std::forward<Handle>(handle), [] {});
  }

  /// Everything pushed so far, oldest first (for loops that do more than serve).
  std::deque<T> take() {
    std::deque<T> out;
    std::lock_guard lock(mutex_);
    out.swap(items_);
    return out;
  }

 private:
  StopSignal& stop_;
  std::mutex mutex_;
  std::deque<T> items_;
};

/// Runs `body(participant)` with a participant made by `make`, and, when a secure peer's
/// handshake stalls past the bound, stops the body (`stop` is requested), throws the
/// participant away and runs the body again with a new one, within the policy's budget.
/// Returns the body's last exit code.
/// Ends the process at once with `code`, once run_service has returned (every entity and
/// participant deleted, every file closed): logs and stdio are flushed, and the static
/// teardown (Fast DDS's factory and log threads, about 170 ms measured here, on the critical
/// path of every sweep's end) is skipped. Under AddressSanitizer it exits normally, so the
/// leak check still runs.
[[noreturn]] void exit_fast(int code);

/// Where a service's life goes, in seconds: what run_service logs at exit (the fixed cost
/// of a process, phase by phase; sums over participant renewals).
struct ServicePhases {
  double exec_to_main_s = 0;    ///< from exec to run_service: loading, linking, static init
  double plan_s = 0;            ///< reading the experiment files
  double participant_s = 0;     ///< creating the participant (and its transports)
  double body_s = 0;            ///< the service itself, from its first entity to its return
  double delete_s = 0;          ///< deleting the participant and everything in it
};

/// Seconds since this process was exec'd (its start time in /proc, to 1/CLK_TCK: 10 ms).
double seconds_since_exec();

int with_participant_renewal(StopSignal& stop, const std::function<std::unique_ptr<Participant>()>& make,
                             const std::function<int(Participant&)>& body, const RenewalPolicy& policy, ServicePhases* phases = nullptr);

/// What a service reads before its first participant: the sweep id its presence and samples
/// carry, and the most bytes of each topic type it sends by data-sharing (none: UDP only).
struct ServiceLoad {
  std::string sweep_id;
  std::string what;  ///< for the start's log line: "experiment paper (sweep s-...)"
  std::vector<std::pair<std::string, std::uint32_t>> shared_types;  ///< topic type name, bound in bytes
};

/// What a service body gets: its sweep id and the participant.
struct ServiceContext {
  std::string sweep_id;
  Participant& participant;
  StopSignal& stop;
  std::string name;      ///< --name, or <host>-<pid>
  std::string instance;  ///< this incarnation (participant GUID prefix)
};

/// Runs `body` inside the skeleton; returns the process exit code (0 done, 2 bad input,
/// 1 other failure). Logs through one spdlog logger named `name`. `load(shared_runs)` reads
/// what the service serves (the "plan" phase of ServicePhases); `shared_runs` is
/// --data-sharing-runs, or 0 under DDS-Security, which shares no memory.
int run_service(const std::string& name, const ServiceOptions& options,
                const std::function<ServiceLoad(unsigned shared_runs)>& load,
                const std::function<int(ServiceContext&)>& body);

/// "<host>-<pid>", the default id of a process.
std::string default_process_id();

}  // namespace updraft::dds
