#include "util/supervisor.h"

#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <stdexcept>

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

namespace updraft {

std::string describe_exit(int code) {
  return code > 128 ? fmt::format("signal {} ({})", code - 128, strsignal(code - 128)) : fmt::format("code {}", code);
}

Supervisor::Supervisor(std::vector<SupervisedChild> children, SupervisorOptions options)
    : options_(options), unseen_(options.unseen_grace) {
  for (auto& c : children) children_.push_back(State{std::move(c), false, {}, RestartBudget(options.restarts), {}, {}, false, false, 0});
}

Supervisor::State& Supervisor::find(const std::string& child) {
  for (auto& s : children_)
    if (s.spec.name == child) return s;
  throw std::invalid_argument("Supervisor: no child " + child);
}

bool Supervisor::running(const std::string& child) const {
  for (const auto& s : children_)
    if (s.spec.name == child) return s.running;
  return false;
}

unsigned Supervisor::restarts() const {
  unsigned n = 0;
  for (const auto& s : children_) n += s.restarts;
  return n;
}

Supervisor::Action Supervisor::start_child(State& s, Clock::time_point now, const std::string& why) {
  s.running = true;
  s.started = now;
  s.restart_at.reset();
  s.term_sent.reset();
  s.restart_on_exit = false;
  s.killed = false;
  Action a{Action::Kind::kStart, s.spec.name, 0, 0, s.restarts, why};
  return a;
}

std::vector<Supervisor::Action> Supervisor::start(Clock::time_point now) {
  std::vector<Action> out;
  for (auto& s : children_) out.push_back(start_child(s, now, "start"));
  return out;
}

void Supervisor::begin_stop(int exit_code, std::string why, Clock::time_point now, std::vector<Action>& out,
                            std::string cause) {
  if (stopping_) return;
  stopping_ = true;
  cause_ = std::move(cause);
  exit_code_ = exit_code;
  why_ = std::move(why);
  stop_at_ = now + options_.stop_grace;
  for (auto& s : children_) {
    s.restart_at.reset();
    s.restart_on_exit = false;
    if (s.running) {
      s.term_sent = now;
      out.push_back({Action::Kind::kSignal, s.spec.name, SIGTERM, 0, 0, "stopping"});
    }
  }
  maybe_finish(out);
}

void Supervisor::maybe_finish(std::vector<Action>& out) {
  if (!stopping_ || finished_) return;
  for (const auto& s : children_)
    if (s.running) return;
  finished_ = true;
  out.push_back({Action::Kind::kFinish, {}, 0, exit_code_, 0, why_});
}

std::vector<Supervisor::Action> Supervisor::exited(const std::string& child, int exit_code, Clock::time_point now) {
  std::vector<Action> out;
  State& s = find(child);
  if (!s.running) return out;
  s.running = false;
  const bool asked = s.restart_on_exit;
  s.term_sent.reset();
  s.restart_on_exit = false;
  if (stopping_) {
    maybe_finish(out);
    return out;
  }
  if (s.spec.ends_the_run && (exit_code == 0 || exit_code == 3)) {
    begin_stop(exit_code, exit_code == 0 ? "done" : "done, with integrity errors", now, out);
    return out;
  }
  const std::string exit = fmt::format("{} exited with {}", child, describe_exit(exit_code));
  if (exit_code == 2) {
    begin_stop(2, fmt::format("{} and is not restarted: exit code 2 means bad input: a restart cannot help", exit), now, out, child);
    return out;
  }
  if (exit_code == 0 && !asked) {  // stopped by someone: not restarted unless needed
    out.push_back(log(fmt::format("{}; not restarted until the farm needs a {}", exit, s.spec.role)));
    return out;
  }
  const auto d = s.budget.on_exit(exit_code, now);
  if (!d.restart) {
    begin_stop(exit_code == 0 ? 1 : exit_code, fmt::format("{} and is not restarted: {}", exit, d.why), now, out, child);
    return out;
  }
  out.push_back(log(fmt::format("{}; {}", exit, d.why)));
  ++s.restarts;
  s.restart_at = d.at;
  return out;
}

std::vector<Supervisor::Action> Supervisor::need(const std::string& role, Clock::time_point now) {
  std::vector<Action> out;
  need_ = role;
  if (stopping_ || role.empty()) {
    unseen_.restart_now(role, std::nullopt, now);
    return out;
  }
  std::optional<Clock::time_point> running_since;
  bool any_coming = false;
  for (const auto& s : children_) {
    if (s.spec.role != role) continue;
    if (s.running && !s.term_sent) running_since = running_since ? std::min(*running_since, s.started) : s.started;
    any_coming = any_coming || s.running || s.restart_at;
  }
  if (!any_coming) {  // every child of the role exited cleanly: the farm needs one
    for (auto& s : children_) {
      if (s.spec.role != role) continue;
      ++s.restarts;
      out.push_back(start_child(s, now, fmt::format("the farm needs a {} and none runs", role)));
      break;
    }
    return out;
  }
  if (unseen_.restart_now(role, running_since, now)) {
    for (auto& s : children_) {
      if (s.spec.role != role || !s.running || s.term_sent) continue;
      s.term_sent = now;
      s.restart_on_exit = true;
      out.push_back({Action::Kind::kSignal, s.spec.name, SIGTERM, 0, 0,
                     fmt::format("the farm has not seen the {} for {:.0f} s, though {} runs: restarting it (a DDS match "
                                 "that never completed)",
                                 role, std::chrono::duration<double>(options_.unseen_grace).count(), s.spec.name)});
    }
  }
  return out;
}

std::vector<Supervisor::Action> Supervisor::tick(Clock::time_point now) {
  std::vector<Action> out;
  for (auto& s : children_) {
    if (!stopping_ && s.restart_at && now >= *s.restart_at) {
      out.push_back(start_child(s, now, fmt::format("restart {} of {}", s.restarts, s.spec.name)));
      continue;
    }
    if (!s.running || !s.term_sent || s.killed) continue;
    const bool overdue = stopping_ ? now >= stop_at_ : now - *s.term_sent >= options_.kill_grace;
    if (overdue) {
      out.push_back({Action::Kind::kSignal, s.spec.name, SIGKILL, 0, 0,
                     fmt::format("{} did not stop after SIGTERM; killing it", s.spec.name)});
      s.killed = true;
    }
  }
  return out;
}

std::vector<Supervisor::Action> Supervisor::stop(int exit_code, const std::string& why, Clock::time_point now) {
  std::vector<Action> out;
  begin_stop(exit_code, why, now, out);
  return out;
}

}  // namespace updraft
