#include "pipeline/stages.h"

#include <algorithm>

#include "pipeline/wire.h"
#include "experiment/run.h"

namespace updraft::pipeline {

StageSpec<sweep::WorkOrder, sweep::AirBatch> atmosphere_stage(const experiment::SweepPlan& plan) {
  StageSpec<sweep::WorkOrder, sweep::AirBatch> s;
  s.role = farm::Role::kAtmosphere;
  s.input_what = "a work order";
  s.next_role = "glider";
  s.self = [](const sweep::OrderRoute& r) -> const std::string& { return r.atmosphere(); };
  s.next = [](const sweep::WorkOrder& o) -> const std::string& { return o.route().glider(); };
  s.compute = [&plan](const sweep::WorkOrder& order, sweep::AirBatch& out, const auto&, StageSteps&) {
    copy_order_head(order, out);
    fill_air(out, plan);
    return true;
  };
  return s;
}

StageSpec<sweep::AirBatch, sweep::FlightStateBatch> glider_stage(const experiment::SweepPlan& plan) {
  StageSpec<sweep::AirBatch, sweep::FlightStateBatch> s;
  s.role = farm::Role::kGlider;
  s.input_what = "an air batch";
  s.next_role = "worker";
  s.self = [](const sweep::OrderRoute& r) -> const std::string& { return r.glider(); };
  s.next = [](const sweep::AirBatch& a) -> const std::string& { return a.route().worker(); };
  s.compute = [&plan](const sweep::AirBatch& air, sweep::FlightStateBatch& out, const auto&, StageSteps&) {
    copy_order_head(air, out);
    fill_flight(out, air, plan);
    return true;
  };
  return s;
}

WorkerTraining::WorkerTraining(const experiment::SweepPlan& plan, std::string instance, unsigned lanes)
    : plan_(plan), instance_(std::move(instance)), lanes_(std::max(1u, lanes)) {}

WorkerStageSpec WorkerTraining::spec() {
  WorkerStageSpec s;
  s.role = farm::Role::kWorker;
  s.input_what = "a flight-state batch";
  s.next_role = "farm";
  s.self = [](const sweep::OrderRoute& r) -> const std::string& { return r.worker(); };
  s.next = [](const farm::OrderData& o) -> const std::string& { return o.farm; };
  // Its arrays are taken over, not unpacked: training reads them in place.
  s.intake = [](sweep::FlightStateBatch&& b) { return order_data_of(std::move(b)); };
  s.compute = [this](const farm::OrderData& o, sweep::RunResults& out, const farm::WorkerBook& book,
                     StageSteps& steps) { return compute(o, out, book, steps); };
  s.lanes = lanes_;
  // Other workers' presence is none of a worker's business (and each matched secure pair
  // costs: dds/presence.h).
  s.watched = {farm::Role::kFarm, farm::Role::kAtmosphere, farm::Role::kGlider};
  return s;
}

bool WorkerTraining::compute(const farm::OrderData& o, sweep::RunResults& out, const farm::WorkerBook& book,
                             StageSteps& steps) {
  // An order is of one variant (checked at the wire); its runs train as that variant's
  // experiment under their own keys, so the bits are those of the variant swept alone.
  const auto& spec = plan_.variant(plan_.variant_of(o.runs.front().alpha_index));
  out.route().farm(o.farm);
  out.route().atmosphere(o.atmosphere);
  out.route().glider(o.glider);
  out.route().worker(instance_);
  out.order_id(o.order_id);
  out.runs(refs_of(o.runs));
  out.grid_points(static_cast<std::uint32_t>(experiment::outputs_per_run(spec)));
  out.outputs().clear();
  std::vector<experiment::RunData> runs;
  runs.reserve(o.runs.size());
  for (std::size_t i = 0; i < o.runs.size(); ++i) {
    runs.push_back({plan_.local(o.runs[i]), o.teacher_m_s[i], o.training_samples, o.flown[i],
                    &control_inputs(spec, book, o.runs[i].alpha_index)});
  }
  // The order trains in one call, which groups its runs into lanes (the only place that
  // does), and asks between groups whether to stop. A group can train for longer than the
  // presence lease (a learned detector's runs take seconds each, ten times that under a
  // sanitizer or on a loaded host): liveliness is kept meanwhile.
  std::vector<std::vector<double>> outputs;
  bool stopped = false;
  experiment::LaneOptions options{lanes_, std::nullopt, [&] { return !(stopped = steps.stop_requested()); }};
  steps.busy([&] { outputs = experiment::train_and_evaluate(spec, runs, options); });
  if (stopped) return false;  // midway: nothing is written
  for (auto& y : outputs) out.outputs().insert(out.outputs().end(), y.begin(), y.end());
  return true;
}

const Eigen::MatrixXd& WorkerTraining::control_inputs(const experiment::ExperimentSpec& spec,
                                                      const farm::WorkerBook& book, std::size_t alpha_index) {
  auto it = control_inputs_.find(alpha_index);
  if (it == control_inputs_.end()) {
    it = control_inputs_
             .emplace(alpha_index, experiment::input_matrix(spec.features, book.control(alpha_index)->view(),
                                                            experiment::air_samples(spec, experiment::DataSet::kControl)))
             .first;
  }
  return it->second;
}

}  // namespace updraft::pipeline
