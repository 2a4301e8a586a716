#include "util/supervisor.h"

#include <fmt/format.h>

#include <algorithm>

namespace updraft {

RestartBudget::Decision RestartBudget::on_exit(int exit_code, Clock::time_point now) {
  Decision d;
  if (exit_code == 2) {
    d.why = "exit code 2 means bad input: a restart cannot help";
    return d;
  }
  while (!recent_.empty() && now - recent_.front() >= std::chrono::minutes(1)) recent_.pop_front();
  if (recent_.size() >= policy_.max_restarts_per_minute) {
    d.why = fmt::format("{} restarts in the last minute, the most allowed", recent_.size());
    return d;
  }
  auto backoff = policy_.initial_backoff;
  for (std::size_t i = 0; i < recent_.size() && backoff < policy_.max_backoff; ++i) backoff *= 2;
  backoff = std::min(backoff, policy_.max_backoff);
  recent_.push_back(now);
  ++total_;
  d.restart = true;
  d.at = now + backoff;
  d.why = fmt::format("restarting in {:.1f} s (restart {} in the last minute, at most {})",
                      std::chrono::duration<double>(backoff).count(), recent_.size(), policy_.max_restarts_per_minute);
  return d;
}

bool UnseenChildWatch::restart_now(const std::string& waiting_for, std::optional<Clock::time_point> running_since,
                                   Clock::time_point now) {
  if (waiting_for != role_) {
    role_ = waiting_for;
    since_ = now;
    fired_ = false;
  }
  if (role_.empty() || fired_ || !running_since || *running_since > since_) return false;
  if (now - since_ < grace_) return false;
  fired_ = true;
  return true;
}

}  // namespace updraft
