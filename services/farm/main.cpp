// updraft-farm: the sweep coordinator. Addresses work orders (shards of the alpha x R runs)
// to the workers that are alive, collects run results, persists each as it arrives,
// aggregates with the same code as the in-process sweep and writes the output folder.
// Worker death is DDS liveliness; a result counts once, keyed by (sweep, alpha, run).
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <deque>
#include <map>
#include <set>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/output.h"
#include "experiment/run_log.h"
#include "experiment/sweep.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using experiment::RunKey;

struct FarmOptions {
  std::string out_dir;
  unsigned chunk = 8;
  unsigned orders_per_worker = 2;
  bool plots = true;
};

struct WorkerState {
  bool alive = true;
  std::map<std::uint64_t, std::vector<RunKey>> outstanding;  // order id -> runs not yet in
};

class Farm {
 public:
  Farm(dds::ServiceContext& ctx, const FarmOptions& options)
      : ctx_(ctx),
        options_(options),
        out_dir_(options.out_dir.empty() ? "out/" + ctx.spec.name() : options.out_dir),
        farm_id_(dds::default_process_id() + fmt::format("-{:x}", Clock::now().time_since_epoch().count())),
        outputs_(ctx.spec.alpha_deg.size(), std::vector<std::vector<double>>(ctx.spec.runs())),
        done_(ctx.spec.alpha_deg.size(), std::vector<bool>(ctx.spec.runs(), false)),
        log_(out_dir_ + ".state", ctx.spec, ctx.sweep_id,
             [this](std::size_t a, std::uint32_t r, std::vector<double> y) { record_locked(a, r, std::move(y)); }),
        orders_(ctx.participant),
        progress_(ctx.participant),
        workers_(ctx.participant, [this](const msg::WorkerStatus& s, const auto& info) { on_worker(s, info); }, {},
                 [this](const auto& status) { on_liveliness(status); }),
        results_(ctx.participant, [this](const msg::RunResult& r, const auto& info) { on_result(r, info); }) {
    const std::size_t resumed = done_count_;
    for (std::size_t a = 0; a < done_.size(); ++a) {
      for (std::uint32_t r = 0; r < ctx.spec.runs(); ++r) {
        if (!done_[a][r]) pending_.push_back({a, r});
      }
    }
    if (resumed > 0) spdlog::info("resuming from {}: {} of {} runs persisted", log_.dir(), resumed, total());
    spdlog::info("farm {}: {} runs to do, output {}", farm_id_, pending_.size(), out_dir_);
  }

  int run() {
    started_ = Clock::now();
    started_done_ = done_count_;
    while (!ctx_.stop.stop_requested()) {
      {
        std::lock_guard lock(mutex_);
        if (done_count_ == total()) break;
        assign_locked();
      }
      publish_progress(false);
      ctx_.stop.wait_for(100ms);
    }
    if (ctx_.stop.stop_requested()) {
      spdlog::info("stopped with {} of {} runs done; they are kept in {}", done_count_, total(), log_.dir());
      return 130;
    }
    spdlog::info("all {} runs in; {} duplicate or late results ignored, {} samples dropped", total(), ignored_,
                 drops_.total());
    auto outcome = experiment::finish_sweep(ctx_.spec, outputs_);
    experiment::OutputOptions out;
    out.plots = options_.plots;
    out.how_computed = fmt::format("over DDS by {} worker process(es)", contributors_.size());
    experiment::write_output_folder(ctx_.spec, outcome, out_dir_, out);
    log_.remove();
    publish_progress(true);
    spdlog::info("sweep {} complete; results in {}", ctx_.spec.name(), out_dir_);
    // Let late readers (updraft run) get the final progress sample.
    progress_.wait_for_readers(1, 0ms);
    return 0;
  }

 private:
  std::size_t total() const { return ctx_.spec.total_runs(); }

  /// Gives each live worker up to `orders_per_worker` orders of `chunk` runs.
  void assign_locked() {
    for (auto& [id, w] : worker_state_) {
      while (w.alive && w.outstanding.size() < options_.orders_per_worker && !pending_.empty()) {
        msg::WorkOrder order;
        order.sweep_id(ctx_.sweep_id);
        order.farm_id(farm_id_);
        order.worker_id(id);
        order.order_id(next_order_id_++);
        std::vector<RunKey> runs;
        while (runs.size() < options_.chunk && !pending_.empty()) {
          const RunKey k = pending_.front();
          pending_.pop_front();
          if (done_[k.alpha_index][k.run_index]) continue;
          runs.push_back(k);
          msg::RunRef ref;
          ref.alpha_index(static_cast<std::uint32_t>(k.alpha_index));
          ref.run_index(k.run_index);
          order.runs().push_back(ref);
        }
        if (runs.empty()) break;
        if (!orders_.write(order)) {
          for (const auto& k : runs) pending_.push_front(k);
          spdlog::warn("work order for {} not written; will retry", id);
          return;
        }
        w.outstanding[order.order_id()] = std::move(runs);
      }
    }
  }

  void record_locked(std::size_t a, std::uint32_t r, std::vector<double> y) {
    if (done_[a][r]) return;
    outputs_[a][r] = std::move(y);
    done_[a][r] = true;
    ++done_count_;
  }

  void on_result(const msg::RunResult& res, const eprosima::fastdds::dds::SampleInfo& info) {
    if (auto why = dds::check(res, ctx_.spec, ctx_.sweep_id)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped a run result from writer {}: {}", dds::writer_id(info), *why);
      return;
    }
    std::lock_guard lock(mutex_);
    const std::size_t a = res.alpha_index();
    const std::uint32_t r = res.run_index();
    if (done_[a][r]) {
      ++ignored_;
      return;
    }
    log_.append(a, r, res.outputs());
    record_locked(a, r, res.outputs());
    contributors_.insert(res.worker_id());
    // Strike the run off whichever order holds it.
    for (auto& [id, w] : worker_state_) {
      for (auto it = w.outstanding.begin(); it != w.outstanding.end();) {
        auto& runs = it->second;
        runs.erase(std::remove_if(runs.begin(), runs.end(),
                                  [&](const RunKey& k) { return k.alpha_index == a && k.run_index == r; }),
                   runs.end());
        it = runs.empty() ? w.outstanding.erase(it) : std::next(it);
      }
    }
    ctx_.stop.notify();
  }

  void on_worker(const msg::WorkerStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
    if (auto why = dds::check(s)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped a worker status from writer {}: {}", dds::writer_id(info), *why);
      return;
    }
    if (s.sweep_id() != ctx_.sweep_id) {
      if (drops_.drop(dds::writer_id(info))) {
        spdlog::warn("worker {} runs another sweep ({}); not using it", s.worker_id(), s.sweep_id());
      }
      return;
    }
    std::lock_guard lock(mutex_);
    writer_to_worker_[dds::handle_id(info.publication_handle)] = s.worker_id();
    auto& w = worker_state_[s.worker_id()];
    if (seen_workers_.insert(s.worker_id()).second) spdlog::info("worker {} joined (pid {} on {})", s.worker_id(), s.pid(), s.host());
    w.alive = true;
    ctx_.stop.notify();
  }

  void on_liveliness(const eprosima::fastdds::dds::LivelinessChangedStatus& status) {
    const bool lost = status.not_alive_count_change > 0 || status.alive_count_change < 0;
    const bool back = status.alive_count_change > 0 && status.not_alive_count_change < 0;
    if (!lost && !back) return;
    std::lock_guard lock(mutex_);
    auto it = writer_to_worker_.find(dds::handle_id(status.last_publication_handle));
    if (it == writer_to_worker_.end()) return;
    auto& w = worker_state_[it->second];
    if (back) {
      spdlog::info("worker {} alive again", it->second);
      w.alive = true;
      return;
    }
    if (!w.alive) return;
    w.alive = false;
    std::size_t requeued = 0;
    for (auto& [order, runs] : w.outstanding) {
      for (const auto& k : runs) {
        if (!done_[k.alpha_index][k.run_index]) {
          pending_.push_front(k);
          ++requeued;
        }
      }
    }
    w.outstanding.clear();
    spdlog::warn("worker {} lost (liveliness); re-issuing its {} unfinished runs", it->second, requeued);
    ctx_.stop.notify();
  }

  void publish_progress(bool complete) {
    const auto now = Clock::now();
    if (!complete && now - last_progress_ < 250ms) return;
    last_progress_ = now;
    msg::SweepProgress p;
    {
      std::lock_guard lock(mutex_);
      p.runs_done(static_cast<std::uint32_t>(done_count_));
      std::uint32_t alive = 0;
      for (const auto& [id, w] : worker_state_) alive += w.alive ? 1 : 0;
      p.workers_alive(alive);
      const double elapsed_s = std::chrono::duration<double>(now - started_).count();
      p.runs_per_s(elapsed_s > 0 ? static_cast<double>(done_count_ - started_done_) / elapsed_s : 0.0);
    }
    p.sweep_id(ctx_.sweep_id);
    p.farm_id(farm_id_);
    p.runs_total(static_cast<std::uint32_t>(total()));
    p.complete(complete);
    p.output_dir(out_dir_);
    progress_.write(p);
    const int decile = static_cast<int>(10 * p.runs_done() / std::max<std::uint32_t>(1, p.runs_total()));
    if (decile != last_decile_) {
      last_decile_ = decile;
      spdlog::info("progress: {}/{} runs, {:.1f} runs/s, {} workers alive", p.runs_done(), p.runs_total(), p.runs_per_s(),
                   p.workers_alive());
    }
  }

  dds::ServiceContext& ctx_;
  const FarmOptions options_;
  const std::string out_dir_;
  const std::string farm_id_;
  std::mutex mutex_;
  experiment::SweepOutputs outputs_;
  std::vector<std::vector<bool>> done_;
  std::size_t done_count_ = 0;
  std::size_t started_done_ = 0;
  std::size_t ignored_ = 0;
  std::deque<RunKey> pending_;
  std::map<std::string, WorkerState> worker_state_;
  std::map<std::string, std::string> writer_to_worker_;
  std::set<std::string> seen_workers_;
  std::set<std::string> contributors_;  ///< workers whose results were counted (this farm's life)
  std::uint64_t next_order_id_ = 1;
  Clock::time_point started_;
  Clock::time_point last_progress_{};
  int last_decile_ = -1;
  dds::DropLog drops_{"farm input"};
  experiment::RunLog log_;
  dds::Writer<msg::WorkOrder> orders_;
  dds::Writer<msg::SweepProgress> progress_;
  // Readers last: destroyed first.
  dds::Reader<msg::WorkerStatus> workers_;
  dds::Reader<msg::RunResult> results_;
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  FarmOptions farm;
  bool no_plots = false;
  CLI::App app{"updraft-farm: coordinates a sweep over the workers on the DDS domain"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--out", farm.out_dir, "output folder (default out/<experiment name>); its state lives in <out>.state");
  app.add_option("--chunk", farm.chunk, "runs per work order")->capture_default_str()->check(CLI::Range(1u, 10000u));
  app.add_flag("--no-plots", no_plots, "skip the PNG plots");
  CLI11_PARSE(app, argc, argv);
  farm.plots = !no_plots;
  return updraft::dds::run_service("updraft-farm", options,
                                   [&](updraft::dds::ServiceContext& ctx) { return Farm(ctx, farm).run(); });
}
