// updraft-worker: takes the work orders addressed to it, requests each run's data through
// the atmosphere and the glider, trains and evaluates the network, publishes run results.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <deque>
#include <map>
#include <optional>
#include <set>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using experiment::DataSet;
using experiment::RunKey;

struct WorkerOptions {
  std::string name;
  unsigned prefetch = 4;
};

/// Data asked for and not yet complete.
struct Pending {
  RunKey key;
  DataSet set = DataSet::kTraining;
  Clock::time_point sent;
  std::optional<std::vector<double>> vertical_m_s;  // the truth, teacher of the training set
  std::optional<std::vector<physics::FlightMeasurement>> measured;
  bool complete() const { return vertical_m_s && measured; }
};

class Worker {
 public:
  Worker(dds::ServiceContext& ctx, const WorkerOptions& options)
      : ctx_(ctx),
        id_(options.name.empty() ? dds::default_process_id() : options.name),
        prefetch_(std::max(1u, options.prefetch)),
        presence_(ctx.participant),
        requests_(ctx.participant),
        results_(ctx.participant),
        flights_(ctx.participant, [this](const msg::FlightStateBatch& b, const auto& info) { on_flight(b, info); },
                 {dds::worker_partition(id_)}),
        air_(ctx.participant, [this](const msg::AirBatch& b, const auto& info) { on_air(b, info); }),
        orders_(ctx.participant, [this](const msg::WorkOrder& o, const auto& info) { on_order(o, info); }) {
    msg::WorkerStatus status;
    status.worker_id(id_);
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    status.host(host);
    status.pid(static_cast<std::uint32_t>(getpid()));
    status.sweep_id(ctx.sweep_id);
    if (!presence_.write(status)) throw std::runtime_error("cannot announce the worker");
    spdlog::info("worker {} ready", id_);
  }

  int run() {
    while (!ctx_.stop.stop_requested()) {
      // Liveliness is asserted by the loop that does the work: a hung worker is a dead one.
      presence_.assert_liveliness();
      if (!step()) ctx_.stop.wait_for(200ms);
    }
    spdlog::info("worker {}: {} runs done; dropped {} samples", id_, runs_done_, drops_.total());
    return 0;
  }

 private:
  /// One unit of progress; false when there was nothing to do but wait.
  bool step() {
    std::optional<RunKey> ready;
    std::vector<std::pair<std::uint64_t, Pending>> to_send;
    std::vector<physics::FlightMeasurement> measured;
    std::vector<double> truth;
    std::vector<physics::FlightMeasurement> control;
    {
      std::lock_guard lock(mutex_);
      // Keep `prefetch_` runs' data on the way, so training never waits on the network.
      while (active_.size() < prefetch_ && !queue_.empty()) {
        const RunKey key = queue_.front();
        queue_.pop_front();
        active_.push_back(key);
        to_send.push_back(new_request(key, DataSet::kTraining));
        if (!control_.count(key.alpha_index) && !control_requested_.count(key.alpha_index)) {
          control_requested_.insert(key.alpha_index);
          to_send.push_back(new_request({key.alpha_index, 0}, DataSet::kControl));
        }
      }
      // Ask again for what has not come back (a request written before the atmosphere
      // matched is lost; answers are idempotent).
      const auto now = Clock::now();
      for (auto& [id, p] : pending_) {
        if (now - p.sent > 3s) {
          p.sent = now;
          to_send.emplace_back(id, p);
        }
      }
      if (!active_.empty()) {
        const RunKey head = active_.front();
        auto it = training_ready_.find(key_of(head));
        auto ct = control_.find(head.alpha_index);
        if (it != training_ready_.end() && ct != control_.end()) {
          ready = head;
          active_.pop_front();
          truth = std::move(it->second.first);
          measured = std::move(it->second.second);
          training_ready_.erase(it);
          control = ct->second;
        }
      }
    }
    for (auto& [id, p] : to_send) send_request(id, p);
    if (!ready) return !to_send.empty();

    const auto classifier = experiment::train_run(ctx_.spec, *ready, truth, measured);
    msg::RunResult result;
    result.sweep_id(ctx_.sweep_id);
    result.worker_id(id_);
    result.alpha_index(static_cast<std::uint32_t>(ready->alpha_index));
    result.run_index(ready->run_index);
    result.outputs(experiment::evaluate_run(classifier, control));
    while (!results_.write(result)) {
      if (ctx_.stop.stop_requested()) return true;
      spdlog::warn("run result ({}, {}) not written yet (coordinator lagging); retrying", ready->alpha_index, ready->run_index);
    }
    ++runs_done_;
    return true;
  }

  static std::uint64_t key_of(const RunKey& k) { return (static_cast<std::uint64_t>(k.alpha_index) << 32U) | k.run_index; }

  std::pair<std::uint64_t, Pending> new_request(const RunKey& key, DataSet set) {
    const std::uint64_t id = next_request_id_++;
    Pending p{key, set, Clock::now(), std::nullopt, std::nullopt};
    pending_[id] = p;
    return {id, p};
  }

  void send_request(std::uint64_t id, const Pending& p) {
    msg::DatasetRequest r;
    r.sweep_id(ctx_.sweep_id);
    r.requester(id_);
    r.request_id(id);
    r.alpha_index(static_cast<std::uint32_t>(p.key.alpha_index));
    r.run_index(p.key.run_index);
    r.dataset(p.set == DataSet::kControl ? msg::DATASET_CONTROL : msg::DATASET_TRAINING);
    if (!requests_.write(r)) spdlog::warn("dataset request {} not written; will retry", id);
  }

  /// Moves a request whose truth and measurements are both in to its destination.
  void complete_locked(std::uint64_t id) {
    auto it = pending_.find(id);
    if (it == pending_.end() || !it->second.complete()) return;
    Pending& p = it->second;
    if (p.set == DataSet::kControl) {
      control_[p.key.alpha_index] = std::move(*p.measured);
      control_requested_.erase(p.key.alpha_index);
    } else {
      training_ready_[key_of(p.key)] = {std::move(*p.vertical_m_s), std::move(*p.measured)};
    }
    pending_.erase(it);
    ctx_.stop.notify();
  }

  template <class Sample>
  bool refused(const Sample& s, const eprosima::fastdds::dds::SampleInfo& info, const char* what) {
    if (auto why = dds::check(s, ctx_.spec, ctx_.sweep_id)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped {} from writer {}: {}", what, dds::writer_id(info), *why);
      return true;
    }
    return false;
  }

  void on_air(const msg::AirBatch& b, const eprosima::fastdds::dds::SampleInfo& info) {
    if (b.requester() != id_) return;  // another worker's
    if (refused(b, info, "an air batch")) return;
    std::lock_guard lock(mutex_);
    auto it = pending_.find(b.request_id());
    if (it == pending_.end() || it->second.vertical_m_s) return;  // late duplicate
    it->second.vertical_m_s = b.vertical_air_m_s();
    complete_locked(b.request_id());
  }

  void on_flight(const msg::FlightStateBatch& b, const eprosima::fastdds::dds::SampleInfo& info) {
    if (b.requester() != id_) return;
    if (refused(b, info, "a flight-state batch")) return;
    auto measured = dds::states_of(b);
    std::lock_guard lock(mutex_);
    auto it = pending_.find(b.request_id());
    if (it == pending_.end() || it->second.measured) return;
    it->second.measured = std::move(measured);
    complete_locked(b.request_id());
  }

  void on_order(const msg::WorkOrder& o, const eprosima::fastdds::dds::SampleInfo& info) {
    if (o.worker_id() != id_) return;
    if (refused(o, info, "a work order")) return;
    std::lock_guard lock(mutex_);
    if (!seen_orders_.insert({o.farm_id(), o.order_id()}).second) return;
    for (const auto& r : o.runs()) queue_.push_back({r.alpha_index(), r.run_index()});
    spdlog::debug("order {} of {}: {} runs", o.order_id(), o.farm_id(), o.runs().size());
    ctx_.stop.notify();
  }

  dds::ServiceContext& ctx_;
  const std::string id_;
  const unsigned prefetch_;
  dds::DropLog drops_{"worker input"};
  std::mutex mutex_;
  std::deque<RunKey> queue_;
  std::deque<RunKey> active_;
  std::set<std::pair<std::string, std::uint64_t>> seen_orders_;
  std::map<std::uint64_t, Pending> pending_;
  std::map<std::uint64_t, std::pair<std::vector<double>, std::vector<physics::FlightMeasurement>>> training_ready_;
  std::map<std::size_t, std::vector<physics::FlightMeasurement>> control_;
  std::set<std::size_t> control_requested_;
  std::uint64_t next_request_id_ = 1;
  std::uint64_t runs_done_ = 0;
  dds::Writer<msg::WorkerStatus> presence_;
  dds::Writer<msg::DatasetRequest> requests_;
  dds::Writer<msg::RunResult> results_;
  // Readers last: destroyed first, before the state their callbacks touch.
  dds::Reader<msg::FlightStateBatch> flights_;
  dds::Reader<msg::AirBatch> air_;
  dds::Reader<msg::WorkOrder> orders_;
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  WorkerOptions worker;
  CLI::App app{"updraft-worker: trains and evaluates the runs addressed to it"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--name", worker.name, "worker id, unique among the workers (default <host>-<pid>)");
  app.add_option("--prefetch", worker.prefetch, "runs whose data is requested ahead")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-worker", options,
                                   [&](updraft::dds::ServiceContext& ctx) { return Worker(ctx, worker).run(); });
}
