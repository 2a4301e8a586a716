// updraft-worker: trains and evaluates the runs that reach it (a dds::Stage). The glider
// pushes each order's flight states (with the teacher values) into this instance's
// partition; a farm::WorkerBook holds the orders until their control sets are in; results go
// to the farm of each order's route. The worker asks for nothing and joins nothing.
#include <spdlog/spdlog.h>

#include <map>


#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/stage.h"
#include "dds/wire.h"
#include "farm/worker_book.h"

namespace {

namespace dds = updraft::dds;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;

struct WorkerOptions {
  unsigned lanes = experiment::kDefaultLanes;
};

using WorkerSpec = dds::StageSpec<sweep::FlightStateBatch, sweep::RunResults, farm::WorkerBook>;

/// Trains and evaluates each order lane group by lane group; the raw inputs of each alpha's
/// control set are built once, from what the book holds.
class Training {
 public:
  Training(const experiment::SweepPlan& plan, const std::string& instance, unsigned lanes)
      : plan_(plan), instance_(instance), lanes_(std::max(1u, lanes)) {}

  /// False when a stop was requested between lane groups.
  bool compute(const farm::OrderData& o, sweep::RunResults& out, const farm::WorkerBook& book, dds::StageSteps& steps) {
    // An order is of one variant (checked at the wire); its runs train as that variant's
    // experiment under their own keys, so the bits are those of the variant swept alone.
    const auto& spec = plan_.variant(plan_.variant_of(o.runs.front().alpha_index));
    out.route().farm(o.farm);
    out.route().atmosphere(o.atmosphere);
    out.route().glider(o.glider);
    out.route().worker(instance_);
    out.order_id(o.order_id);
    out.runs(dds::refs_of(o.runs));
    out.grid_points(static_cast<std::uint32_t>(experiment::outputs_per_run(spec)));
    out.outputs().clear();
    for (std::size_t from = 0; from < o.runs.size(); from += lanes_) {
      if (steps.stop_requested()) return false;
      steps.alive();
      std::vector<experiment::RunData> group;
      for (std::size_t i = from; i < std::min(o.runs.size(), from + lanes_); ++i) {
        group.push_back({plan_.local(o.runs[i]), o.teacher_m_s[i], o.training_samples, o.flown[i],
                         &control_inputs(spec, book, o.runs[i].alpha_index)});
      }
      // A group can train for longer than the presence lease (a learned detector's runs take
      // seconds each, ten times that under a sanitizer or on a loaded host).
      std::vector<std::vector<double>> outputs;
      steps.busy([&] { outputs = experiment::train_and_evaluate(spec, group, {lanes_, std::nullopt}); });
      for (auto& y : outputs) out.outputs().insert(out.outputs().end(), y.begin(), y.end());
    }
    return true;
  }

  WorkerSpec spec() {
    WorkerSpec s;
    s.role = farm::Role::kWorker;
    s.input_what = "a flight-state batch";
    s.next_role = "farm";
    s.self = [](const sweep::OrderRoute& r) -> const std::string& { return r.worker(); };
    s.next = [](const farm::OrderData& o) -> const std::string& { return o.farm; };
    // Its arrays are taken over, not unpacked: training reads them in place.
    s.intake = [](sweep::FlightStateBatch&& b) { return dds::order_data_of(std::move(b)); };
    s.compute = [this](const farm::OrderData& o, sweep::RunResults& out, const farm::WorkerBook& book,
                       dds::StageSteps& steps) { return compute(o, out, book, steps); };
    s.lanes = lanes_;
    // Other workers' presence is none of a worker's business (and each matched secure pair
    // costs: dds/presence.h).
    s.watched = {farm::Role::kFarm, farm::Role::kAtmosphere, farm::Role::kGlider};
    return s;
  }

 private:
  const Eigen::MatrixXd& control_inputs(const experiment::ExperimentSpec& spec, const farm::WorkerBook& book,
                                        std::size_t alpha_index) {
    auto it = control_inputs_.find(alpha_index);
    if (it == control_inputs_.end()) {
      it = control_inputs_
               .emplace(alpha_index, experiment::input_matrix(spec.features, book.control(alpha_index)->view(),
                                                              experiment::air_samples(spec, experiment::DataSet::kControl)))
               .first;
    }
    return it->second;
  }

  const experiment::SweepPlan& plan_;
  const std::string instance_;
  const unsigned lanes_;
  std::map<std::size_t, Eigen::MatrixXd> control_inputs_;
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
                                   [&](updraft::dds::ServiceContext& ctx) {
                                     Training training(ctx.plan, ctx.instance, worker.lanes);
                                     return updraft::dds::Stage(ctx, training.spec()).run();
                                   }));
}
