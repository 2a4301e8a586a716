#pragma once
/// A process supervisor's restart policy, as systemd (Restart=on-failure, StartLimitBurst)
/// and Kubernetes (restartPolicy with back-off) have it: a child that exits is started again
/// after a back-off that doubles with each recent restart, up to a bound on restarts per
/// minute; past it, or when the child says its input is bad (exit 2), the supervisor gives
/// up loudly. Pure: the caller passes the time.

#include <chrono>
#include <deque>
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

}  // namespace updraft
