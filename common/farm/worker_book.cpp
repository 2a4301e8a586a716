#include "farm/worker_book.h"

#include <algorithm>

namespace updraft::farm {

WorkerBook::Intake WorkerBook::accept(OrderData order) {
  if (!seen_.insert({order.farm, order.order_id}).second) return Intake::kDuplicate;
  for (const auto& [alpha, measured] : order.control) {
    if (control_.count(alpha) == 0) control_.emplace(alpha, experiment::FlightTable::copy_of(measured));
  }
  order.control.clear();
  queue_.push_back(std::move(order));
  return Intake::kQueued;
}

bool WorkerBook::ready(const OrderData& o) const {
  return std::all_of(o.runs.begin(), o.runs.end(), [&](const experiment::RunKey& k) { return control_.count(k.alpha_index) > 0; });
}

std::optional<OrderData> WorkerBook::next() {
  for (auto it = queue_.begin(); it != queue_.end(); ++it) {
    if (ready(*it)) {
      OrderData o = std::move(*it);
      queue_.erase(it);
      return o;
    }
  }
  return std::nullopt;
}

const experiment::FlightTable* WorkerBook::control(std::size_t alpha_index) const {
  auto it = control_.find(alpha_index);
  return it == control_.end() ? nullptr : &it->second;
}

std::size_t WorkerBook::waiting() const {
  return static_cast<std::size_t>(std::count_if(queue_.begin(), queue_.end(), [&](const OrderData& o) { return !ready(o); }));
}

std::size_t WorkerBook::forget_farm(const Instance& farm) {
  const auto before = queue_.size();
  queue_.erase(std::remove_if(queue_.begin(), queue_.end(), [&](const OrderData& o) { return o.farm == farm; }), queue_.end());
  for (auto it = seen_.begin(); it != seen_.end();) it = it->first == farm ? seen_.erase(it) : std::next(it);
  return before - queue_.size();
}

}  // namespace updraft::farm
