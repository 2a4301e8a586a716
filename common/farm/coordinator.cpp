#include "farm/coordinator.h"

#include <algorithm>
#include <iterator>
#include <cstring>
#include <stdexcept>
#include <tuple>

namespace updraft::farm {

using experiment::RunKey;

namespace {
std::vector<std::size_t> first_runs(const std::vector<std::uint32_t>& runs_per_alpha) {
  std::vector<std::size_t> out;
  std::size_t n = 0;
  for (std::uint32_t r : runs_per_alpha) {
    out.push_back(n);
    n += r;
  }
  out.push_back(n);
  return out;
}
}  // namespace

Coordinator::Coordinator(std::size_t alphas, std::uint32_t runs_per_alpha, CoordinatorOptions options)
    : Coordinator(std::vector<std::uint32_t>(alphas, runs_per_alpha), std::vector<std::size_t>(alphas, 0), options) {}

Coordinator::Coordinator(std::vector<std::uint32_t> runs_per_alpha, std::vector<std::size_t> group_of_alpha,
                         CoordinatorOptions options)
    : runs_per_alpha_(std::move(runs_per_alpha)),
      group_of_alpha_(std::move(group_of_alpha)),
      first_run_(first_runs(runs_per_alpha_)),
      options_(options),
      done_(first_run_.back(), false),
      counted_by_(first_run_.back()),
      holders_(first_run_.back()) {
  if (options_.chunk < 1 || options_.orders_per_worker < 1) throw std::invalid_argument("Coordinator: chunk and depth >= 1");
  if (group_of_alpha_.size() != runs_per_alpha_.size() || !std::is_sorted(group_of_alpha_.begin(), group_of_alpha_.end())) {
    throw std::invalid_argument("Coordinator: one non-decreasing group per alpha");
  }
  outputs_.reserve(runs_per_alpha_.size());
  for (std::uint32_t r : runs_per_alpha_) outputs_.emplace_back(r);
  // The queue is a vector whose back is its front: runs go out alpha-major, in order.
  pending_.reserve(done_.size());
  for (std::size_t a = runs_per_alpha_.size(); a-- > 0;) {
    for (std::uint32_t r = runs_per_alpha_[a]; r-- > 0;) pending_.push_back({a, r});
  }
}

bool Coordinator::restore(const RunKey& key, std::vector<double> outputs) {
  if (key.alpha_index >= runs_per_alpha_.size() || key.run_index >= runs_per_alpha_[key.alpha_index]) {
    throw std::out_of_range("Coordinator::restore: no such run");
  }
  const std::size_t i = index(key);
  if (done_.at(i)) return false;
  done_[i] = true;
  ++done_count_;
  outputs_[key.alpha_index][key.run_index] = std::move(outputs);
  pending_dirty_ = true;  // its queue entry goes at the next assign, with all the others: O(1) here
  return true;
}

void Coordinator::purge_pending() {
  if (!pending_dirty_) return;
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(), [&](const RunKey& k) { return done_[index(k)]; }),
                 pending_.end());
  pending_dirty_ = false;
}

std::size_t Coordinator::draining() const {
  return static_cast<std::size_t>(
      std::count_if(outstanding_.begin(), outstanding_.end(), [](const auto& kv) { return kv.second.remaining == 0; }));
}

std::size_t Coordinator::orders_through(const Instance& instance) const {
  return static_cast<std::size_t>(std::count_if(outstanding_.begin(), outstanding_.end(),
                                                [&](const auto& kv) { return kv.second.order.route.involves(instance); }));
}

std::size_t Coordinator::instances_kept() const {
  std::set<Instance> kept;
  for (const auto& [i, n] : load_) kept.insert(i);
  for (const auto& [i, c] : has_control_) kept.insert(i);
  for (const auto& [link, n] : link_failures_) {
    kept.insert(link.first);
    kept.insert(link.second);
  }
  return std::max(kept.size(), presence_.size());
}

void Coordinator::forget(const std::vector<Instance>& instances) {
  if (instances.empty()) return;
  const std::set<Instance> gone(instances.begin(), instances.end());
  for (const Instance& i : gone) {
    load_.erase(i);
    has_control_.erase(i);
  }
  for (auto it = link_failures_.begin(); it != link_failures_.end();) {
    it = gone.count(it->first.first) || gone.count(it->first.second) ? link_failures_.erase(it) : std::next(it);
  }
  for (auto& h : holders_) {
    const auto before = h.size();
    h.erase(std::remove_if(h.begin(), h.end(), [&](const Holding& x) { return gone.count(x.worker) > 0; }), h.end());
    holdings_ -= before - h.size();
  }
}

PresenceBook::Change Coordinator::member_seen(const Member& m, Time now) { return presence_.seen(m, now); }

PresenceBook::Change Coordinator::member_alive(const Instance& instance, Time now) { return presence_.alive(instance, now); }

Reissue Coordinator::member_lost(const Instance& instance, Time now) {
  Reissue out;
  if (presence_.lost(instance, now) != PresenceBook::Change::kLost) return out;
  std::vector<std::uint64_t> affected;
  for (const auto& [id, o] : outstanding_) {
    if (o.order.route.involves(instance)) affected.push_back(id);
  }
  // Newest first, so that the oldest order's runs end up at the very front of the queue.
  for (auto it = affected.rbegin(); it != affected.rend(); ++it) take_back(*it, out);
  std::reverse(out.orders.begin(), out.orders.end());
  return out;
}

void Coordinator::take_back(std::uint64_t order_id, Reissue& into) {
  auto it = outstanding_.find(order_id);
  if (it == outstanding_.end()) return;
  const Order& o = it->second.order;
  for (const Instance* m : {&o.route.atmosphere, &o.route.glider, &o.route.worker}) {
    auto l = load_.find(*m);
    if (l != load_.end() && l->second > 0) --l->second;
  }
  for (auto r = o.runs.rbegin(); r != o.runs.rend(); ++r) {
    if (!done_[index(*r)]) {
      pending_.push_back(*r);
      ++into.runs;
    }
  }
  in_orders_ -= it->second.remaining;
  into.orders.push_back(order_id);
  outstanding_.erase(it);
}

ResultOutcome Coordinator::result(const Instance& worker, std::uint64_t order_id, const RunKey& key,
                                  std::vector<double> outputs, Time now) {
  if (key.alpha_index >= runs_per_alpha_.size() || key.run_index >= runs_per_alpha_[key.alpha_index]) {
    return {Verdict::kNotHolder, {}};
  }
  const std::size_t i = index(key);
  const auto& holdings = holders_[i];
  const bool holds = std::any_of(holdings.begin(), holdings.end(),
                                 [&](const Holding& h) { return h.worker == worker && h.order_id == order_id; });
  if (!holds) return {Verdict::kNotHolder, {}};
  // Its own worker answered the order: whatever was left of it is done (a draining order
  // frees its route now).
  auto finish_if_answered = [&] {
    auto it = outstanding_.find(order_id);
    if (it == outstanding_.end() || it->second.remaining != 0 || it->second.order.route.worker != worker) return;
    const Route& r = it->second.order.route;
    link_failures_.erase({r.atmosphere, r.glider});
    link_failures_.erase({r.glider, r.worker});
    const double took_s = std::chrono::duration<double>(now - it->second.issued).count();
    ++turnarounds_;
    mean_turnaround_s_ += (took_s - mean_turnaround_s_) / static_cast<double>(std::min<std::size_t>(turnarounds_, 50));
    Reissue none;
    take_back(order_id, none);  // nothing is left to re-queue: it only frees the route
  };
  if (done_[i]) {
    const auto& counted = outputs_[key.alpha_index][key.run_index];
    const bool same = counted.size() == outputs.size() &&
                      std::memcmp(counted.data(), outputs.data(), outputs.size() * sizeof(double)) == 0;
    if (!same) ++integrity_errors_;
    finish_if_answered();
    return {same ? Verdict::kSame : Verdict::kIntegrityError, counted_by_[i]};
  }
  done_[i] = true;
  ++done_count_;
  outputs_[key.alpha_index][key.run_index] = std::move(outputs);
  counted_by_[i] = worker;
  // has_control_ holds each instance from its first counted result until it is forgotten
  // (and a forgotten instance's results are refused): a new entry is a new contributor.
  const auto [control_at, first] = has_control_.try_emplace(worker);
  if (first) ++contributors_;
  auto& control = control_at->second;
  control.resize(runs_per_alpha_.size(), false);
  control[key.alpha_index] = true;
  // Strike the run off the outstanding order that holds it (at most one: an order taken
  // back leaves outstanding_). The order is complete when its own worker has answered for
  // all of it; if the runs were counted from a late earlier holder instead, it drains: its
  // worker is still computing it, so its route stays loaded until it answers (or is lost,
  // or the order is overdue).
  for (const Holding& h : holdings) {
    auto it = outstanding_.find(h.order_id);
    if (it == outstanding_.end() || it->second.remaining == 0) continue;
    --it->second.remaining;
    --in_orders_;
  }
  finish_if_answered();
  return {Verdict::kCounted, {}};
}

std::chrono::milliseconds Coordinator::order_timeout() const {
  const auto adaptive = std::chrono::milliseconds(static_cast<long long>(1000.0 * options_.timeout_turnarounds * mean_turnaround_s_));
  return std::max(options_.min_order_timeout, adaptive);
}

Reissue Coordinator::expire(Time now) {
  forget(presence_.forget_lost(now, options_.forget_lost_after));
  Reissue out;
  const auto timeout = order_timeout();
  std::vector<std::uint64_t> overdue;
  for (const auto& [id, o] : outstanding_) {
    if (now - o.issued > timeout) overdue.push_back(id);
  }
  for (auto it = overdue.rbegin(); it != overdue.rend(); ++it) {
    const Route& r = outstanding_.at(*it).order.route;
    ++link_failures_[{r.atmosphere, r.glider}];
    ++link_failures_[{r.glider, r.worker}];
    take_back(*it, out);
  }
  std::reverse(out.orders.begin(), out.orders.end());
  return out;
}

unsigned Coordinator::load(const Instance& i) const {
  auto it = load_.find(i);
  return it == load_.end() ? 0 : it->second;
}

unsigned Coordinator::failures(const Instance& a, const Instance& b) const {
  const auto it = link_failures_.find({a, b});
  return it == link_failures_.end() ? 0 : it->second;
}

const Member* Coordinator::pick(Role role, const std::string& prefer_host, const Instance& peer) const {
  const Member* best = nullptr;
  auto key = [&](const Member* m) {
    // The glider is upstream of the worker; the atmosphere upstream of the glider.
    const unsigned f = failures(m->instance, peer);
    return std::tuple{f, m->host == prefer_host ? 0 : 1, load(m->instance)};
  };
  for (const Member* m : presence_.alive_of(role)) {
    if (!best || key(m) < key(best)) best = m;
  }
  return best;
}

std::vector<Order> Coordinator::assign(Time now) {
  purge_pending();
  std::vector<Order> out;
  const auto workers = presence_.alive_of(Role::kWorker);
  if (workers.empty() || presence_.alive_count(Role::kGlider) == 0 || presence_.alive_count(Role::kAtmosphere) == 0) {
    return out;
  }
  // A worker some live glider reaches (no overdue order through that link).
  auto reachable = [&](const Member& w) {
    const auto gliders = presence_.alive_of(Role::kGlider);
    return std::any_of(gliders.begin(), gliders.end(), [&](const Member* g) { return failures(g->instance, w.instance) == 0; });
  };
  // One order per worker per round, so that a shared queue is shared fairly.
  for (bool progress = true; progress && !pending_.empty();) {
    progress = false;
    for (const Member* w : workers) {
      if (pending_.empty()) break;
      if (load(w->instance) >= options_.orders_per_worker) continue;
      if (!reachable(*w) && std::any_of(workers.begin(), workers.end(), [&](const Member* o) { return reachable(*o); })) {
        continue;  // no glider reaches it, while some worker is reached: let that one work
      }
      const unsigned lanes = std::max(1u, w->lanes);
      const std::size_t size = std::max<std::size_t>(lanes, options_.chunk / lanes * lanes);
      Order order;
      while (order.runs.size() < size && !pending_.empty()) {
        const RunKey k = pending_.back();
        if (!order.runs.empty() && group_of_alpha_[k.alpha_index] != group_of_alpha_[order.runs.front().alpha_index]) break;
        pending_.pop_back();
        if (!done_[index(k)]) order.runs.push_back(k);
      }
      if (order.runs.empty()) break;
      // The glider on the worker's host if there is one, then the atmosphere on the
      // glider's; least loaded among equals; links that failed last.
      const Member* glider = pick(Role::kGlider, w->host, w->instance);
      const Member* atmosphere = pick(Role::kAtmosphere, glider->host, glider->instance);
      order.id = next_order_id_++;
      order.route = {atmosphere->instance, glider->instance, w->instance};
      const auto control = has_control_.find(w->instance);
      for (const RunKey& k : order.runs) {
        const auto a = static_cast<std::uint32_t>(k.alpha_index);
        const bool has = control != has_control_.end() && control->second.size() > a && control->second[a];
        if (!has && std::find(order.control_alphas.begin(), order.control_alphas.end(), a) == order.control_alphas.end()) {
          order.control_alphas.push_back(a);
        }
        holders_[index(k)].push_back({w->instance, order.id});
        ++holdings_;
      }
      in_orders_ += order.runs.size();
      for (const Instance* m : {&order.route.atmosphere, &order.route.glider, &order.route.worker}) ++load_[*m];
      outstanding_.emplace(order.id, Outstanding{order, now, order.runs.size()});
      out.push_back(std::move(order));
      progress = true;
    }
  }
  return out;
}

std::optional<Role> Coordinator::waiting_for() const {
  if (complete()) return std::nullopt;
  for (Role r : {Role::kWorker, Role::kGlider, Role::kAtmosphere}) {
    if (presence_.alive_count(r) == 0) return r;
  }
  return std::nullopt;
}

}  // namespace updraft::farm
