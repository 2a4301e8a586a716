#pragma once
/// A process supervisor's restart policy, as systemd (Restart=on-failure, StartLimitBurst)
/// and Kubernetes (restartPolicy with back-off) have it: a child that fails is started again
/// after a back-off that doubles with each recent restart, up to a bound on restarts per
/// minute; past it, or when the child says its input is bad (exit 2), the supervisor gives
/// up loudly. Pure: the caller passes the time.

#include <chrono>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace updraft {

struct RestartPolicy {
  std::chrono::milliseconds initial_backoff{500};
  std::chrono::milliseconds max_backoff{8000};
  unsigned max_restarts_per_minute = 5;
};

class RestartBudget {
 public:
  using Clock = std::chrono::steady_clock;
  struct Decision {
    bool restart = false;
    Clock::time_point at;  ///< when to start it again
    std::string why;       ///< for the log: the back-off, or why not
  };

  explicit RestartBudget(RestartPolicy policy = {}) : policy_(policy) {}

  /// The child failed with `exit_code` at `now` (or, with 0, was stopped to be restarted):
  /// restart it, and when.
  Decision on_exit(int exit_code, Clock::time_point now);
  /// Restarts granted so far.
  unsigned restarts() const { return total_; }

 private:
  RestartPolicy policy_;
  std::deque<Clock::time_point> recent_;  ///< restarts granted in the last minute
  unsigned total_ = 0;
};

/// A child that runs but that the coordinator does not see: under DDS-Security in Fast DDS
/// 2.9.1 a pair of participants now and then never completes its authentication handshake
/// (seen here about once in ten secure starts; no retry follows), and the sweep waits for a
/// process that is up. Feed it what the sweep waits for ("" for nothing) at each progress
/// sample; it says, once per episode, when that wait has outlasted `grace` while a child
/// of that role has been running all along, so that the child is restarted (a new
/// participant, new handshakes).
class UnseenChildWatch {
 public:
  using Clock = std::chrono::steady_clock;
  explicit UnseenChildWatch(std::chrono::milliseconds grace = std::chrono::seconds(20)) : grace_(grace) {}

  /// True when the children of role `waiting_for` that started before the wait began
  /// should be restarted now; `running_since` is the earliest start of a running child of
  /// that role (nullopt: none runs, nothing to restart).
  bool restart_now(const std::string& waiting_for, std::optional<Clock::time_point> running_since, Clock::time_point now);

 private:
  std::chrono::milliseconds grace_;
  std::string role_;
  Clock::time_point since_{};
  bool fired_ = false;
};

}  // namespace updraft

namespace updraft {

/// The whole of `updraft run`'s supervision as a state machine: events in (a child exited,
/// what the farm says it needs, time passing, Ctrl-C), actions out (start a child, signal
/// one, finish with an exit code). The shell only spawns, signals and reads progress.
///
/// Policy (systemd's Restart=on-failure with StartLimitBurst, and a liveness probe):
/// - the child that ends the run (the farm) exiting 0 or 3 finishes it with that code (3:
///   done, with integrity errors); every other child is then stopped;
/// - a child exiting with 2 (bad input) finishes the run with 2: a restart cannot help;
/// - a child that fails (any other non-zero code, or a signal) is restarted under its name
///   after the budget's back-off; when the budget is spent, the run finishes with its code;
/// - a child that exits 0 without being asked is not restarted (someone stopped it), until
///   the farm says it needs that role and none of it runs: then one is started;
/// - the farm needing a role for longer than `unseen_grace` while a child of that role has
///   run all along (a DDS match that never completed) gets that child a SIGTERM, then a
///   SIGKILL if it still runs after `kill_grace`, and a restart when it has exited;
/// - a stop (Ctrl-C, or the end of the run) sends SIGTERM to every running child, SIGKILL
///   to those still running after `stop_grace`, and finishes once all have exited.
/// "code 1", or "signal 9 (Killed)" for an exit code above 128.
std::string describe_exit(int exit_code);

struct SupervisedChild {
  std::string name;
  std::string role;           ///< as the farm names what it needs: "farm", "worker", ...
  bool ends_the_run = false;  ///< the farm
};

struct SupervisorOptions {
  RestartPolicy restarts;
  std::chrono::milliseconds unseen_grace{20'000};
  std::chrono::milliseconds kill_grace{5'000};
  std::chrono::milliseconds stop_grace{10'000};
};

class Supervisor {
 public:
  using Clock = std::chrono::steady_clock;
  struct Action {
    enum class Kind { kStart, kSignal, kFinish, kLog };  ///< kLog: a line for the operator (`why`)
    Kind kind = Kind::kStart;
    std::string child;   ///< kStart, kSignal
    int signal = 0;      ///< kSignal
    int exit_code = 0;   ///< kFinish
    unsigned restart = 0;///< kStart: 0 for the first start, else which restart
    std::string why;     ///< for the log
  };

  Supervisor(std::vector<SupervisedChild> children, SupervisorOptions options = {});

  /// Starts every child.
  std::vector<Action> start(Clock::time_point now);
  /// A child ended with `exit_code` (its status, or 128 + signal; 127: could not start).
  std::vector<Action> exited(const std::string& child, int exit_code, Clock::time_point now);
  /// What the farm waits for now ("" = nothing), from its progress samples.
  std::vector<Action> need(const std::string& role, Clock::time_point now);
  /// Restarts and SIGKILLs that are due.
  std::vector<Action> tick(Clock::time_point now);
  /// Ctrl-C: stop everything and finish with `exit_code` once all have exited.
  std::vector<Action> stop(int exit_code, const std::string& why, Clock::time_point now);

  bool running(const std::string& child) const;
  unsigned restarts() const;
  bool finished() const { return finished_; }
  /// Stopping everything (the run is over, or was interrupted).
  bool stopping() const { return stopping_; }
  /// The child whose exit ended the run (bad input, restarts spent); "" otherwise.
  const std::string& cause() const { return cause_; }

 private:
  struct State {
    SupervisedChild spec;
    bool running = false;
    Clock::time_point started{};
    RestartBudget budget;
    std::optional<Clock::time_point> restart_at;
    std::optional<Clock::time_point> term_sent;  ///< we asked it to stop (restart or end)
    bool restart_on_exit = false;                ///< it was stopped to be restarted
    bool killed = false;                         ///< SIGKILL sent
    unsigned restarts = 0;
  };
  State& find(const std::string& child);
  static Action log(std::string line) { return {Action::Kind::kLog, {}, 0, 0, 0, std::move(line)}; }
  Action start_child(State& s, Clock::time_point now, const std::string& why);
  void begin_stop(int exit_code, std::string why, Clock::time_point now, std::vector<Action>& out,
                  std::string cause = {});
  void maybe_finish(std::vector<Action>& out);

  std::vector<State> children_;
  SupervisorOptions options_;
  UnseenChildWatch unseen_;
  std::string need_;
  bool stopping_ = false;
  bool finished_ = false;
  Clock::time_point stop_at_{};
  int exit_code_ = 0;
  std::string why_;
  std::string cause_;
};

}  // namespace updraft
