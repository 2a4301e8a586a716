#include "experiment/order.h"

#include <stdexcept>

namespace updraft::experiment {

namespace {

const ExperimentSpec& spec_of(const SweepPlan& plan, const std::vector<RunKey>& runs,
                              const std::vector<std::uint32_t>& control_alphas) {
  if (runs.empty()) throw std::invalid_argument("an order without runs");
  const std::size_t v = plan.variant_of(runs.front().alpha_index);
  for (const auto& k : runs)
    if (plan.variant_of(k.alpha_index) != v) throw std::invalid_argument("an order's runs are of several experiments");
  for (std::uint32_t a : control_alphas)
    if (plan.variant_of(a) != v) throw std::invalid_argument("an order's control sets are of another experiment");
  return plan.variant(v);
}

}  // namespace

OrderLayout order_layout(const SweepPlan& plan, const std::vector<RunKey>& runs,
                         const std::vector<std::uint32_t>& control_alphas) {
  const ExperimentSpec& spec = spec_of(plan, runs, control_alphas);
  OrderLayout l;
  l.runs = runs.size();
  l.controls = control_alphas.size();
  l.training_samples = air_samples(spec, DataSet::kTraining);
  l.control_samples = air_samples(spec, DataSet::kControl);
  l.per_sample = states_per_sample(spec);
  return l;
}

void order_air(const SweepPlan& plan, const std::vector<RunKey>& runs, const std::vector<std::uint32_t>& control_alphas,
               double* w_m_s, double* h_m_s) {
  const ExperimentSpec& spec = spec_of(plan, runs, control_alphas);
  const OrderLayout l = order_layout(plan, runs, control_alphas);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    generate_air_into(spec, plan.local(runs[i]), DataSet::kTraining, w_m_s + l.run_from(i), h_m_s + l.run_from(i));
  }
  for (std::size_t j = 0; j < control_alphas.size(); ++j) {
    generate_air_into(spec, plan.local({control_alphas[j], 0}), DataSet::kControl, w_m_s + l.control_from(j),
                      h_m_s + l.control_from(j));
  }
}

void order_flight(const SweepPlan& plan, const std::vector<RunKey>& runs, const std::vector<std::uint32_t>& control_alphas,
                  const double* w_m_s, const double* h_m_s, const FlightColumnsOut& out) {
  const ExperimentSpec& spec = spec_of(plan, runs, control_alphas);
  const OrderLayout l = order_layout(plan, runs, control_alphas);
  if (out.states != l.states()) throw std::invalid_argument("order_flight: the columns do not fit the order");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::size_t from = l.run_from(i);
    fly_into(spec, plan.local(runs[i]), DataSet::kTraining, w_m_s + from, h_m_s + from, l.training_samples,
             out.rows(from * l.per_sample, l.training_samples * l.per_sample));
  }
  for (std::size_t j = 0; j < control_alphas.size(); ++j) {
    const std::size_t from = l.control_from(j);
    fly_into(spec, plan.local({control_alphas[j], 0}), DataSet::kControl, w_m_s + from, h_m_s + from, l.control_samples,
             out.rows(from * l.per_sample, l.control_samples * l.per_sample));
  }
}

}  // namespace updraft::experiment
