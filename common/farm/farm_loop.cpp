#include "farm/farm_loop.h"

namespace updraft::farm {

FarmLoop::FarmLoop(std::vector<std::uint32_t> runs_per_alpha, std::vector<std::size_t> group_of_alpha,
                   CoordinatorOptions options, FarmEffects& effects)
    : coordinator_(runs_per_alpha, std::move(group_of_alpha), options),
      effects_(effects),
      runs_per_alpha_(std::move(runs_per_alpha)),
      counted_per_alpha_(runs_per_alpha_.size(), 0) {}

void FarmLoop::count(const experiment::RunKey& key) {
  effects_.counted(key);
  const std::uint32_t done = ++counted_per_alpha_[key.alpha_index];
  const std::uint32_t all = runs_per_alpha_[key.alpha_index];
  if (done == (sabotage_ == Sabotage::kAggregateEarly && all > 1 ? all - 1 : all)) finished_.push_back(key.alpha_index);
}

bool FarmLoop::restore(const experiment::RunKey& key, std::vector<double> outputs) {
  if (!coordinator_.restore(key, std::move(outputs))) return false;
  count(key);
  return true;
}

PresenceBook::Change FarmLoop::seen(const Member& m, Time now) { return coordinator_.member_seen(m, now); }

PresenceBook::Change FarmLoop::alive(const Instance& instance, Time now) {
  return coordinator_.member_alive(instance, now);
}

std::optional<Reissue> FarmLoop::lost(const Instance& instance, Time now) {
  if (!coordinator_.presence().is_alive(instance) || sabotage_ == Sabotage::kIgnoreLoss) return std::nullopt;
  return coordinator_.member_lost(instance, now);
}

ResultsTally FarmLoop::results(const Instance& worker, std::uint64_t order_id, std::vector<RunOutputs> runs, Time now) {
  ResultsTally tally;
  for (auto& r : runs) {
    const auto outcome = coordinator_.result(worker, order_id, r.key, std::move(r.outputs), now);
    switch (outcome.verdict) {
      case Verdict::kCounted:
        ++tally.counted;
        effects_.persist(r.key, coordinator_.outputs()[r.key.alpha_index][r.key.run_index]);
        count(r.key);
        break;
      case Verdict::kSame:
        ++tally.same;
        ++same_;
        if (sabotage_ == Sabotage::kLogDuplicates)
          effects_.persist(r.key, coordinator_.outputs()[r.key.alpha_index][r.key.run_index]);
        if (sabotage_ == Sabotage::kCountDuplicates) count(r.key);
        break;
      case Verdict::kIntegrityError:
        if (sabotage_ == Sabotage::kPassMismatches) {
          ++tally.same;
          break;
        }
        ++tally.integrity_errors;
        effects_.integrity_error(r.key, worker, outcome.counted_from);
        break;
      case Verdict::kNotHolder:
        ++tally.refused;
        effects_.refused(worker, order_id, r.key);
        break;
    }
  }
  effects_.flush();
  return tally;
}

void FarmLoop::await_workers(unsigned workers, Time until) {
  await_workers_ = workers;
  await_until_ = until;
  awaiting_ = workers > 0;
}

TickOutcome FarmLoop::tick(Time now) {
  TickOutcome out;
  out.overdue = coordinator_.expire(now);
  if (awaiting_ && (coordinator_.presence().alive_count(Role::kWorker) >= await_workers_ || now >= await_until_))
    awaiting_ = false;
  if (awaiting_) return out;
  for (const auto& order : coordinator_.assign(now)) {
    effects_.send(order);
    ++out.sent;
  }
  return out;
}

std::optional<std::size_t> FarmLoop::take_finished_alpha() {
  if (finished_.empty()) return std::nullopt;
  const std::size_t a = finished_.front();
  finished_.pop_front();
  return a;
}

}  // namespace updraft::farm
