#pragma once
/// A process supervisor's restart policy, as systemd (Restart=on-failure, StartLimitBurst)
/// and Kubernetes (restartPolicy with back-off) have it: a child that exits is started again
/// after a back-off that doubles with each recent restart, up to a bound on restarts per
/// minute; past it, or when the child says its input is bad (exit 2), the supervisor gives
/// up loudly. Pure: the caller passes the time.

#include <chrono>
#include <deque>
#include <optional>
#include <string>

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

  /// The child exited with `exit_code` at `now`.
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
