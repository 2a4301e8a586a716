// updraft-farm: the sweep coordinator's shell. Wires farm::FarmLoop (the farm's decisions
// over its Coordinator: assignment, liveliness loss, re-issue, ownership of results,
// duplicates, finished alphas) to DDS and disk: presence in, orders out to the atmosphere of
// each route, results in from the workers, every counted result appended to its variant's
// run log; each alpha aggregated as soon as its runs are in, and each variant's output
// folder written at the end (a plan of one experiment: one folder, <out> itself).
#include <sys/stat.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <optional>
#include <variant>

#include "dds/presence.h"
#include "dds/progress_pipe.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"
#include "experiment/output.h"
#include "experiment/run_log.h"
#include "experiment/sweep.h"
#include "farm/farm_loop.h"
#include "util/subprocess.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct FarmOptions {
  std::string out_dir;
  farm::CoordinatorOptions coordinator;
  bool plots = true;
  /// Each experiment into <out>/<file stem>/ (always so for several).
  bool folder_per_experiment = false;
  /// Hand out no work until this many workers are alive, or `await_for` has passed (a
  /// launcher that starts N workers wants all N to share the sweep from the start).
  unsigned await_workers = 0;
  std::chrono::seconds await_for{10};
  /// Progress also to the process that started this one, through this pipe (`updraft run`).
  dds::ProgressPipeWriter* progress_pipe = nullptr;
};

/// A results sample as it came in, with the id of the writer that sent it.
struct Incoming {
  sweep::RunResults results;
  std::string writer;
};

class Farm : farm::FarmEffects {
 public:
  Farm(pipeline::ServiceContext& ctx, const FarmOptions& options)
      : ctx_(ctx),
        options_(options),
        out_dir_(options.out_dir.empty() ? "out/" + ctx.spec.name() : options.out_dir),
        loop_(ctx.plan.runs_per_alpha(), ctx.plan.variant_of_alpha(), options.coordinator, *this),
        presence_(ctx.participant, farm::Role::kFarm, ctx.name, ctx.sweep_id),
        orders_(ctx.participant, "atmosphere"),
        progress_(ctx.participant),
        watch_(ctx.participant, ctx.sweep_id, drops_, [this](const dds::PresenceEvent& e) { inbox_.push(e); }),
        results_(
            ctx.participant,
            [this](sweep::RunResults& r, const auto& info) {
              if (drops_.admit(pipeline::check(r, ctx_.plan, ctx_.sweep_id, dds::sender_instance(info)), info, "run results") &&
                  drops_.admit(destination(r.route()), info, "run results")) {
                inbox_.push(Incoming{std::move(r), dds::writer_id(info)});
              }
            },
            {dds::partition_of("farm", ctx.instance)}) {
    // Each variant resumes from its own run log, keyed by its own experiment, so a plan
    // that differs from the last one (a study with some variants done) still resumes.
    const auto& plan = ctx.plan;
    variants_.reserve(plan.size());
    for (std::size_t v = 0; v < plan.size(); ++v) {
      Variant& var = variants_.emplace_back();
      var.ahead = std::make_unique<experiment::AheadAggregation>(plan.variant(v));
      var.out_dir = experiment::variant_out_dir(plan, v, out_dir_, options.folder_per_experiment);
      var.log = std::make_unique<experiment::RunLog>(
          var.out_dir + ".state", plan.variant(v), pipeline::sweep_id_of(plan.variant(v)),
          [this, v](std::size_t a, std::uint32_t r, std::vector<double> y) {
            (void)loop_.restore(ctx_.plan.global(v, {a, r}), std::move(y));
          });
      var.restored = var.done;
      if (var.log->cut_bytes() > 0) {
        spdlog::warn("{}: a torn or corrupt tail of {} bytes was cut off; the runs in it are computed again",
                     var.log->path(), var.log->cut_bytes());
      }
      if (var.done > 0) {
        spdlog::info("resuming from {}: {} of {} runs persisted", var.log->dir(), var.done, plan.variant(v).total_runs());
      }
    }
    spdlog::info("farm {}: {} runs to do{}, output {}", ctx.name, coordinator().total() - coordinator().done(),
                 plan.size() > 1 ? fmt::format(" over {} experiments swept together", plan.size()) : "", out_dir_);
  }

  int run() {
    started_ = Clock::now();
    loop_.await_workers(options_.await_workers, started_ + options_.await_for);
    started_done_ = coordinator().done();
    while (!ctx_.stop.stop_requested() && !loop_.complete()) {
      presence_.assert_alive();
      for (auto& item : inbox_.take()) std::visit([this](auto& x) { handle(x); }, item);
      const auto now = Clock::now();
      if (const auto t = loop_.tick(now); !t.overdue.orders.empty()) {
        spdlog::warn("{} order(s) overdue (no results within {} ms); re-issuing {} runs", t.overdue.orders.size(),
                     coordinator().order_timeout().count(), t.overdue.runs);
      }
      report(now, false);
      aggregate_finished_alphas();  // after the orders went out: the workers compute meanwhile
      orders_.release_unmatched();
      ctx_.stop.wait_for(100ms);
    }
    if (!loop_.complete()) {
      spdlog::info("stopped with {} of {} runs done; they are kept in {}", coordinator().done(), coordinator().total(),
                   ctx_.plan.size() == 1 ? variants_.front().log->dir() : out_dir_ + "/*.state");
      return 130;
    }
    ctx_.stop.finish_work();  // a renewal asked for from here on would start the sweep again
    const double collected_s = std::chrono::duration<double>(Clock::now() - first_order_).count();
    spdlog::info("all {} runs in; {} duplicate results matched byte for byte, {} integrity errors, {} samples dropped",
                 coordinator().total(), loop_.same(), coordinator().integrity_errors(), drops_.total());
    spdlog::info("collected {} results in {:.2f} s from the first order ({:.0f} results/s); farm CPU so far {:.2f} s",
                 coordinator().total() - started_done_, collected_s,
                 collected_s > 0 ? static_cast<double>(coordinator().total() - started_done_) / collected_s : 0.0,
                 updraft::process_cpu_s());
    write_finished_variants();
    report(Clock::now(), true);
    spdlog::info("sweep {} complete; results in {}", ctx_.spec.name(), out_dir_);
    // The final progress sample must reach its readers (updraft run, a web view) before this
    // process and its writer go: a reliable writer deleted with unacknowledged samples drops them.
    if (!progress_.wait_for_acknowledgments(2000ms)) spdlog::warn("the final progress sample was not acknowledged in 2 s");
    return coordinator().integrity_errors() == 0 ? 0 : 3;
  }

 private:
  using Item = std::variant<dds::PresenceEvent, Incoming>;

  /// One experiment of the plan: its output folder, run log and runs in.
  struct Variant {
    std::string out_dir;
    std::unique_ptr<experiment::RunLog> log;
    std::size_t done = 0;
    std::size_t restored = 0;  ///< of `done`, read back from the run log at start
    bool written = false;
    bool unflushed = false;  ///< runs appended to its log since the last flush
    std::unique_ptr<experiment::AheadAggregation> ahead;  ///< its alphas, as their runs come in
  };

  const farm::Coordinator& coordinator() const { return loop_.coordinator(); }

  /// Aggregates each alpha whose runs are all in, as soon as they are: the work in process
  /// does after the sweep, done here while the workers compute the other alphas (with
  /// liveliness asserted meanwhile: an alpha of many runs takes seconds).
  void aggregate_finished_alphas() {
    if (loop_.complete()) return;  // the end's work now: write_finished_variants
    const auto& plan = ctx_.plan;
    while (const auto a = loop_.take_finished_alpha()) {
      const std::size_t v = plan.variant_of(*a);
      Variant& var = variants_[v];
      if (var.written || !var.ahead->per_alpha()) continue;
      presence_.busy([&] { var.ahead->aggregate(*a - plan.first_alpha(v), coordinator().outputs()[*a]); });
    }
  }

  // The loop's effects (farm::FarmEffects).
  void send(const farm::Order& o) override;
  void persist(const experiment::RunKey& k, const std::vector<double>& outputs) override {
    const std::size_t v = ctx_.plan.variant_of(k.alpha_index);
    const auto local = ctx_.plan.local(k);
    variants_[v].log->append(local.alpha_index, local.run_index, outputs);
    variants_[v].unflushed = true;
  }
  void flush() override {
    for (auto& var : variants_) {
      if (!var.unflushed) continue;
      var.log->flush();
      var.unflushed = false;
    }
  }
  void counted(const experiment::RunKey& k) override {
    Variant& var = variants_[ctx_.plan.variant_of(k.alpha_index)];
    ++var.done;
    var.ahead->counted(ctx_.plan.local(k).alpha_index);
  }
  void refused(const farm::Instance& worker, std::uint64_t order_id, const experiment::RunKey& k) override {
    drops_.admit(fmt::format("run {} is not held by {} under order {}", describe_run(k), who(worker), order_id),
                 writer_, "a run result");
  }
  void integrity_error(const experiment::RunKey& k, const farm::Instance& worker,
                       const farm::Instance& counted_from) override {
    spdlog::error("integrity error: run {} from {} differs from the result counted from {}", describe_run(k), who(worker),
                  counted_from.empty() ? "the run log" : who(counted_from));
  }

  /// Aggregates what is left and writes every variant (all its runs are in), and removes
  /// its log. At the end only: a folder with plots takes seconds, and a farm that stops
  /// asserting its liveliness mid-sweep would be taken for lost.
  void write_finished_variants() {
    const auto& plan = ctx_.plan;
    for (std::size_t v = 0; v < plan.size(); ++v) {
      Variant& var = variants_[v];
      const auto& spec = plan.variant(v);
      if (var.written || var.done < spec.total_runs()) continue;
      // A plan of one experiment is aggregated where the coordinator holds it; a variant of
      // several gets its own alphas' copy.
      const auto& all = coordinator().outputs();
      std::optional<experiment::SweepOutputs> slice;
      if (plan.size() > 1) {
        const auto first = all.begin() + static_cast<long>(plan.first_alpha(v));
        slice.emplace(first, first + static_cast<long>(spec.alpha_deg.size()));
      }
      const auto aggregating = Clock::now();
      const std::size_t ahead = var.ahead->aggregated();
      auto outcome = var.ahead->finish(slice ? *slice : all);
      const auto writing = Clock::now();
      experiment::OutputOptions out;
      out.plots = options_.plots;
      out.how_computed = plan.size() == 1
                             ? fmt::format("over DDS by {} worker process(es)", coordinator().contributors())
                             : fmt::format("over DDS by {} worker process(es), one of {} experiments swept together",
                                           coordinator().contributors(), plan.size());
      if (var.restored > 0) {
        out.how_computed += fmt::format(" ({} of the {} runs resumed from the run log of an earlier farm)", var.restored,
                                        spec.total_runs());
      }
      experiment::write_output_folder(spec, outcome, var.out_dir, out);
      var.log->remove();
      var.written = true;
      spdlog::info("{}: {} of {} alphas aggregated while the sweep ran; the rest and the outcome in {:.0f} ms, "
                   "written in {:.0f} ms",
                   plan.name(v), ahead, spec.alpha_deg.size(),
                   1e3 * std::chrono::duration<double>(writing - aggregating).count(),
                   1e3 * std::chrono::duration<double>(Clock::now() - writing).count());
      if (plan.size() > 1) spdlog::info("{}: all {} runs in; results in {}", plan.name(v), spec.total_runs(), var.out_dir);
    }
  }

  /// Results must name this farm as theirs.
  dds::Refusal destination(const sweep::OrderRoute& route) const {
    if (route.farm() != ctx_.instance) return fmt::format("addressed to farm {}, this is {}", route.farm(), ctx_.instance);
    return std::nullopt;
  }

  /// "(alpha 2, run 3)", and the experiment's name when the plan has several.
  std::string describe_run(const experiment::RunKey& k) const {
    const auto local = ctx_.plan.local(k);
    const std::string of = ctx_.plan.size() > 1 ? " of " + ctx_.plan.name(ctx_.plan.variant_of(k.alpha_index)) : "";
    return fmt::format("(alpha {}, run {}{})", local.alpha_index, local.run_index, of);
  }

  std::string who(const farm::Instance& i) const {
    const farm::Member* m = coordinator().presence().find(i);
    return m ? farm::describe(*m) : "instance " + i;
  }

  void handle(const dds::PresenceEvent& e) {
    const auto now = Clock::now();
    switch (e.kind) {
      case dds::PresenceEvent::Kind::kSeen: {
        const auto change = loop_.seen(e.member, now);
        if (change == farm::PresenceBook::Change::kJoined) {
          spdlog::info("{} joined (pid {} on {}, {} lane(s)), {:.0f} ms after this farm's exec", farm::describe(e.member),
                       e.member.pid, e.member.host, e.member.lanes, 1e3 * dds::seconds_since_exec());
        } else if (change == farm::PresenceBook::Change::kBack) {
          spdlog::info("{} alive again", farm::describe(e.member));
        }
        break;
      }
      case dds::PresenceEvent::Kind::kAlive:
        if (loop_.alive(e.member.instance, now) == farm::PresenceBook::Change::kBack) {
          spdlog::info("{} alive again", who(e.member.instance));
        }
        break;
      case dds::PresenceEvent::Kind::kLost: {
        const std::string lost = who(e.member.instance);
        if (const auto r = loop_.lost(e.member.instance, now)) {
          spdlog::warn("{} lost (liveliness); re-issuing its {} order(s), {} unfinished runs", lost, r->orders.size(),
                       r->runs);
        }
        break;
      }
    }
  }

  void handle(const Incoming& in) {
    const auto& r = in.results;
    const auto keys = pipeline::runs_of(r.runs());
    const std::size_t n = r.grid_points();
    std::vector<farm::RunOutputs> runs(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      runs[i].key = keys[i];
      runs[i].outputs.assign(r.outputs().begin() + static_cast<long>(i * n), r.outputs().begin() + static_cast<long>((i + 1) * n));
    }
    writer_ = in.writer;
    (void)loop_.results(r.route().worker(), r.order_id(), std::move(runs), Clock::now());
  }

  void report(Clock::time_point now, bool complete) {
    // Absence is worth a line once the services had time to join (2 s), then every 10 s.
    const auto waiting = now - started_ > 2s ? coordinator().waiting_for() : std::nullopt;
    if (waiting != waiting_for_ || (waiting && now - waiting_logged_ > 10s)) {
      if (waiting) {
        const auto since = coordinator().presence().absent_since(*waiting);
        spdlog::warn("waiting for the {}: none alive{}", farm::role_name(*waiting),
                     since ? fmt::format(" for {:.1f} s", std::chrono::duration<double>(now - *since).count())
                           : " yet");
        waiting_logged_ = now;
      } else if (waiting_for_) {
        spdlog::info("the {} is back; going on", farm::role_name(*waiting_for_));
      }
      waiting_for_ = waiting;
    }
    if (!complete && now - last_progress_ < 250ms) return;
    last_progress_ = now;
    const auto& presence = coordinator().presence();
    sweep::SweepProgress p;
    p.sweep_id(ctx_.sweep_id);
    p.farm(ctx_.instance);
    p.runs_done(static_cast<std::uint32_t>(coordinator().done()));
    p.runs_total(static_cast<std::uint32_t>(coordinator().total()));
    p.workers_alive(static_cast<std::uint32_t>(presence.alive_count(farm::Role::kWorker)));
    p.atmospheres_alive(static_cast<std::uint32_t>(presence.alive_count(farm::Role::kAtmosphere)));
    p.gliders_alive(static_cast<std::uint32_t>(presence.alive_count(farm::Role::kGlider)));
    const double elapsed_s = std::chrono::duration<double>(now - started_).count();
    p.runs_per_s(elapsed_s > 0 ? static_cast<double>(coordinator().done() - started_done_) / elapsed_s : 0.0);
    p.complete(complete);
    p.output_dir(out_dir_);
    // (like the log line, only once the services had time to join)
    p.waiting_for(waiting ? farm::role_name(*waiting) : "");
    p.integrity_errors(static_cast<std::uint32_t>(coordinator().integrity_errors()));
    p.dropped(drops_.total());
    if (!progress_.write(p)) spdlog::warn("a progress sample was not written (its readers lag)");
    if (options_.progress_pipe) options_.progress_pipe->write(p);  // dropped when full: the next one supersedes it
    const int decile = static_cast<int>(10 * p.runs_done() / std::max<std::uint32_t>(1, p.runs_total()));
    if (decile != last_decile_) {
      last_decile_ = decile;
      spdlog::info("progress: {}/{} runs, {:.1f} runs/s, {} workers, {} gliders, {} atmospheres alive", p.runs_done(),
                   p.runs_total(), p.runs_per_s(), p.workers_alive(), p.gliders_alive(), p.atmospheres_alive());
    }
  }

  pipeline::ServiceContext& ctx_;
  const FarmOptions options_;
  const std::string out_dir_;
  farm::FarmLoop loop_;
  std::string writer_;  ///< the writer of the results sample being handled, for the drop log
  Clock::time_point started_;
  Clock::time_point first_order_{};
  std::size_t started_done_ = 0;
  Clock::time_point last_progress_{};
  Clock::time_point waiting_logged_{};
  std::optional<farm::Role> waiting_for_;
  int last_decile_ = -1;
  dds::DropLog drops_;
  dds::Inbox<Item> inbox_{ctx_.stop};
  std::vector<Variant> variants_;
  dds::KeptAlive presence_;
  dds::RoutedWriter<sweep::WorkOrder> orders_;
  dds::Writer<sweep::SweepProgress> progress_;
  // Readers last: destroyed first, before the state their callbacks touch.
  dds::PresenceWatch watch_;
  dds::Reader<sweep::RunResults> results_;
};

void Farm::send(const farm::Order& o) {
  if (first_order_ == Clock::time_point{}) {
    first_order_ = Clock::now();
    // The fixed cost of a start, as this farm sees it: exec, participant, discovery and
    // presence of everyone, the wait for the workers.
    spdlog::info("first order {:.0f} ms after exec: {} worker(s), {} glider(s), {} atmosphere(s) alive",
                 1e3 * dds::seconds_since_exec(), coordinator().presence().alive_count(farm::Role::kWorker),
                 coordinator().presence().alive_count(farm::Role::kGlider),
                 coordinator().presence().alive_count(farm::Role::kAtmosphere));
  }
  sweep::WorkOrder w;
  w.sweep_id(ctx_.sweep_id);
  w.route().farm(ctx_.instance);
  w.route().atmosphere(o.route.atmosphere);
  w.route().glider(o.route.glider);
  w.route().worker(o.route.worker);
  w.order_id(o.id);
  w.runs(pipeline::refs_of(o.runs));
  w.control_alphas(o.control_alphas);
  // KEEP_LAST routed writers do not block; a lost order is re-issued when overdue.
  if (!orders_.write(o.route.atmosphere, w)) spdlog::warn("order {} not written; it will be re-issued when overdue", o.id);
}

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  FarmOptions farm;
  bool no_plots = false;
  unsigned timeout_s = 30;
  CLI::App app{"updraft-farm: coordinates a sweep over the workers on the DDS domain"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--out", farm.out_dir, "output folder (default out/<experiment name>); its state lives in <out>.state");
  app.add_option("--chunk", farm.coordinator.chunk, "runs per work order (rounded down to a multiple of the worker's lanes)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 65536u));
  app.add_option("--depth", farm.coordinator.orders_per_worker, "orders outstanding per worker")
      ->capture_default_str()
      ->check(CLI::Range(1u, 4u));
  app.add_option("--order-timeout-s", timeout_s, "least time before an order without results is re-issued")
      ->capture_default_str()
      ->check(CLI::Range(1u, 86400u));
  unsigned await_s = 10;
  app.add_option("--await-workers", farm.await_workers, "hand out no work before this many workers are alive ...")
      ->capture_default_str();
  app.add_option("--await-s", await_s, "... or this many seconds have passed")->capture_default_str()->check(CLI::Range(0u, 3600u));
  app.add_flag("--no-plots", no_plots, "skip the PNG plots");
  app.add_flag("--folder-per-experiment", farm.folder_per_experiment,
               "each experiment into <out>/<file stem>/ (always so with several)");
  int progress_fd = -1;
  app.add_option("--progress-fd", progress_fd,
                 "also write each progress sample to this open descriptor, a pipe from the process that started "
                 "the farm (length-prefixed CDR frames)")
      ->check([](const std::string& s) {
        const int fd = std::atoi(s.c_str());
        struct stat st {};
        if (fd <= 2 || ::fstat(fd, &st) != 0) return "descriptor " + s + " is not an open descriptor above 2";
        return S_ISFIFO(st.st_mode) ? std::string() : "descriptor " + s + " is not a pipe";
      });
  CLI11_PARSE(app, argc, argv);
  updraft::dds::ProgressPipeWriter progress_pipe(progress_fd);
  if (progress_fd >= 0) {
    farm.progress_pipe = &progress_pipe;
    options.kept_descriptors.push_back(progress_fd);
  }
  farm.await_for = std::chrono::seconds(await_s);
  farm.plots = !no_plots;
  if (options.experiments.size() > 1) farm.folder_per_experiment = true;
  farm.coordinator.min_order_timeout = std::chrono::seconds(timeout_s);
  updraft::dds::exit_fast(updraft::pipeline::run_service("updraft-farm", options,
                                   [&](updraft::pipeline::ServiceContext& ctx) { return Farm(ctx, farm).run(); }));
}
