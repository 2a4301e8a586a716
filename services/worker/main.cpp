// updraft-worker: trains and evaluates the runs that reach it. The glider pushes each order's
// flight states (with the teacher values) into this instance's partition; farm::WorkerBook
// keeps the orders and control sets; results go to the farm of each order's route. The
// worker asks for nothing and joins nothing.
#include <spdlog/spdlog.h>

#include <variant>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "farm/worker_book.h"

namespace {

namespace dds = updraft::dds;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct WorkerOptions {
  unsigned lanes = experiment::kDefaultLanes;
};

class Worker {
 public:
  Worker(dds::ServiceContext& ctx, const WorkerOptions& options)
      : ctx_(ctx),
        lanes_(std::max(1u, options.lanes)),
        presence_(ctx.participant, farm::Role::kWorker, ctx.name, ctx.sweep_id, lanes_),
        results_(ctx.participant, "farm"),
        // Other workers' presence is none of a worker's business (and each matched secure
        // pair costs: dds/presence.h).
        watch_(
            ctx.participant, ctx.sweep_id, drops_, [this](const dds::PresenceEvent& e) { inbox_.push(e); },
            {farm::Role::kFarm, farm::Role::kAtmosphere, farm::Role::kGlider}),
        flights_(
            ctx.participant,
            [this](sweep::FlightStateBatch& b, const auto& info) {
              // Checked here; its arrays are taken over, not unpacked: training reads them in place.
              if (drops_.admit(dds::check(b, ctx_.plan, ctx_.sweep_id, dds::sender_instance(info)), info,
                               "a flight-state batch") &&
                  drops_.admit(destination(b.route()), info, "a flight-state batch")) {
                inbox_.push(dds::order_data_of(std::move(b)));
              }
            },
            {dds::partition_of("worker", ctx.instance)}) {
    spdlog::info("worker {} ready ({} lane(s))", ctx.name, lanes_);
  }

  int run() {
    idle_since_ = Clock::now();
    while (!ctx_.stop.stop_requested()) {
      assert_alive();
      for (auto& item : inbox_.take()) std::visit([this](auto& x) { handle(x); }, item);
      bool worked = false;
      while (auto order = book_.next()) {
        if (!compute(*order)) break;
        worked = true;
      }
      results_.release_unmatched();
      if (worked) idle_since_ = Clock::now();
      log_absence();
      ctx_.stop.wait_for(200ms);
    }
    spdlog::info("worker {}: {} runs done; dropped {} samples", ctx_.name, runs_done_, drops_.total());
    return 0;
  }

 private:
  using Item = std::variant<dds::PresenceEvent, farm::OrderData>;

  void assert_alive() { presence_.assert_alive(); }

  dds::Refusal destination(const sweep::OrderRoute& route) const {
    if (route.worker() != ctx_.instance) return fmt::format("addressed to worker {}, this is {}", route.worker(), ctx_.instance);
    return std::nullopt;
  }

  void handle(const dds::PresenceEvent& e) {
    const auto now = Clock::now();
    switch (e.kind) {
      case dds::PresenceEvent::Kind::kSeen: presence_book_.seen(e.member, now); break;
      case dds::PresenceEvent::Kind::kAlive: presence_book_.alive(e.member.instance, now); break;
      case dds::PresenceEvent::Kind::kLost: {
        const farm::Member* m = presence_book_.find(e.member.instance);
        if (presence_book_.lost(e.member.instance, now) == farm::PresenceBook::Change::kLost && m &&
            m->role == farm::Role::kFarm) {
          const std::size_t dropped = book_.forget_farm(m->instance);
          spdlog::warn("farm {} lost; {} of its orders dropped", farm::describe(*m), dropped);
        }
        break;
      }
    }
  }

  void handle(farm::OrderData& o) {
    if (book_.accept(std::move(o)) == farm::WorkerBook::Intake::kDuplicate) ++duplicates_;
  }

  /// Trains and evaluates an order lane group by lane group, asserting liveliness between
  /// groups; false when a stop was requested.
  bool compute(const farm::OrderData& o) {
    // An order is of one variant (checked at the wire); its runs train as that variant's
    // experiment under their own keys, so the bits are those of the variant swept alone.
    const std::size_t v = ctx_.plan.variant_of(o.runs.front().alpha_index);
    const auto& spec = ctx_.plan.variant(v);
    sweep::RunResults out;
    out.sweep_id(ctx_.sweep_id);
    out.route().farm(o.farm);
    out.route().atmosphere(o.atmosphere);
    out.route().glider(o.glider);
    out.route().worker(ctx_.instance);
    out.order_id(o.order_id);
    out.runs(dds::refs_of(o.runs));
    out.grid_points(static_cast<std::uint32_t>(experiment::outputs_per_run(spec)));
    for (std::size_t from = 0; from < o.runs.size(); from += lanes_) {
      if (ctx_.stop.stop_requested()) return false;
      assert_alive();
      std::vector<experiment::RunData> group;
      for (std::size_t i = from; i < std::min(o.runs.size(), from + lanes_); ++i) {
        group.push_back({ctx_.plan.local(o.runs[i]), o.teacher_m_s[i], o.training_samples, o.flown[i],
                         &control_inputs(spec, o.runs[i].alpha_index)});
      }
      // A group can train for longer than the presence lease (a learned detector's runs take
      // seconds each, ten times that under a sanitizer or on a loaded host).
      auto outputs = presence_.busy([&] { return experiment::train_and_evaluate(spec, group, {lanes_, std::nullopt}); });
      for (auto& y : outputs) out.outputs().insert(out.outputs().end(), y.begin(), y.end());
    }
    if (!results_.write(o.farm, out)) spdlog::warn("results of order {} not written; the farm re-issues it when overdue", o.order_id);
    runs_done_ += o.runs.size();
    return true;
  }

  /// The raw inputs of an alpha's control set (plan-wide alpha index, of `spec`'s variant),
  /// built once from what the book holds.
  const Eigen::MatrixXd& control_inputs(const experiment::ExperimentSpec& spec, std::size_t alpha_index) {
    auto it = control_inputs_.find(alpha_index);
    if (it == control_inputs_.end()) {
      it = control_inputs_.emplace(alpha_index, experiment::input_matrix(spec.features, book_.control(alpha_index)->view(), experiment::air_samples(spec, experiment::DataSet::kControl))).first;
    }
    return it->second;
  }

  /// Idle for a while: say what the sweep is missing, and since when.
  void log_absence() {
    const auto now = Clock::now();
    if (now - idle_since_ < 5s || now - absence_logged_ < 10s) return;
    absence_logged_ = now;
    std::string missing;
    for (farm::Role r : {farm::Role::kFarm, farm::Role::kAtmosphere, farm::Role::kGlider}) {
      if (presence_book_.alive_count(r) > 0) continue;
      const auto since = presence_book_.absent_since(r);
      missing += fmt::format("{}{} (none alive{})", missing.empty() ? "" : ", ", farm::role_name(r),
                             since ? fmt::format(" for {:.0f} s", std::chrono::duration<double>(now - *since).count()) : " yet");
    }
    const double idle_s = std::chrono::duration<double>(now - idle_since_).count();
    if (!missing.empty()) {
      spdlog::warn("worker {}: no work for {:.0f} s; waiting for {}", ctx_.name, idle_s, missing);
    } else if (book_.waiting() > 0) {
      spdlog::warn("worker {}: {} order(s) wait for their control set", ctx_.name, book_.waiting());
    } else {
      spdlog::info("worker {}: no work for {:.0f} s", ctx_.name, idle_s);
    }
  }

  dds::ServiceContext& ctx_;
  const unsigned lanes_;
  farm::WorkerBook book_;
  std::map<std::size_t, Eigen::MatrixXd> control_inputs_;
  farm::PresenceBook presence_book_;
  std::uint64_t runs_done_ = 0;
  std::uint64_t duplicates_ = 0;
  Clock::time_point idle_since_;
  Clock::time_point absence_logged_{};
  dds::DropLog drops_;
  dds::Inbox<Item> inbox_{ctx_.stop};
  dds::KeptAlive presence_;
  dds::RoutedWriter<sweep::RunResults> results_;
  // Readers last: destroyed first, before the state their callbacks touch.
  dds::PresenceWatch watch_;
  dds::Reader<sweep::FlightStateBatch> flights_;
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  WorkerOptions worker;
  CLI::App app{"updraft-worker: trains and evaluates the runs routed to it"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--lanes", worker.lanes, "runs trained together (orders come in multiples of it)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 4096u));
  CLI11_PARSE(app, argc, argv);
  updraft::dds::exit_fast(updraft::dds::run_service("updraft-worker", options,
                                   [&](updraft::dds::ServiceContext& ctx) { return Worker(ctx, worker).run(); }));
}
