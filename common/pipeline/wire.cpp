#include "pipeline/wire.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <memory>
#include <stdexcept>

#include "util/error.h"

namespace updraft::pipeline {

using dds::check_sender;
using dds::check_values;
using dds::kMaxAir_m_s;
using dds::kMaxSpeed_m_s;
using dds::serialized_bytes;

namespace {

/// Most runs one order may carry (a whole paper sweep is 6500).
constexpr std::size_t kMaxRunsPerOrder = 65536;

Refusal check_sweep(const std::string& sweep, const std::string& sweep_id) {
  if (sweep != sweep_id) return fmt::format("unknown sweep id '{}' (this sweep is {})", sweep, sweep_id);
  return std::nullopt;
}

/// All runs in range and of one variant, whose index goes to `variant`.
Refusal check_runs(const std::vector<sweep::RunRef>& runs, const experiment::SweepPlan& plan, std::size_t& variant) {
  if (runs.empty()) return std::string("no runs");
  if (runs.size() > kMaxRunsPerOrder) return fmt::format("{} runs, more than the {} an order may carry", runs.size(), kMaxRunsPerOrder);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].alpha_index() >= plan.alphas()) {
      return fmt::format("runs[{}].alpha_index {} out of range (0 ... {})", i, runs[i].alpha_index(), plan.alphas() - 1);
    }
    const std::size_t v = plan.variant_of(runs[i].alpha_index());
    if (i == 0) variant = v;
    if (v != variant) {
      return fmt::format("runs[{}] is of variant {} ({}), runs[0] of {} ({}): an order is of one variant", i, v,
                         plan.name(v), variant, plan.name(variant));
    }
    const auto runs_of_variant = plan.variant(v).runs();
    if (runs[i].run_index() >= runs_of_variant) {
      return fmt::format("runs[{}].run_index {} out of range (0 ... {})", i, runs[i].run_index(), runs_of_variant - 1);
    }
  }
  return std::nullopt;
}

/// Control alphas of the runs' variant, each at most once.
Refusal check_alphas(const std::vector<std::uint32_t>& alphas, const experiment::SweepPlan& plan, std::size_t variant) {
  const std::size_t first = plan.first_alpha(variant);
  const std::size_t n = plan.variant(variant).alpha_deg.size();
  if (alphas.size() > n) return fmt::format("{} control alphas, the variant has {}", alphas.size(), n);
  for (std::size_t i = 0; i < alphas.size(); ++i) {
    if (alphas[i] < first || alphas[i] >= first + n) {
      return fmt::format("control_alphas[{}] = {} out of range ({} ... {}, the runs' variant {})", i, alphas[i], first,
                         first + n - 1, plan.name(variant));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (alphas[j] == alphas[i]) return fmt::format("control_alphas[{}] = {} repeats control_alphas[{}]", i, alphas[i], j);
    }
  }
  return std::nullopt;
}

Refusal check_route(const sweep::OrderRoute& r) {
  for (const auto* id : {&r.farm(), &r.atmosphere(), &r.glider(), &r.worker()}) {
    if (id->size() != 24 || id->find_first_not_of("0123456789abcdef") != std::string::npos) {
      return fmt::format("route names '{}', not an instance (24 hex digits)", *id);
    }
  }
  return std::nullopt;
}

/// The training and control sizes an order's air or flight states must have.
Refusal check_shape(std::uint32_t training_samples, std::uint32_t control_samples, const experiment::ExperimentSpec& spec) {
  const std::size_t ts = experiment::air_samples(spec, experiment::DataSet::kTraining);
  const std::size_t cs = experiment::air_samples(spec, experiment::DataSet::kControl);
  if (training_samples != ts) return fmt::format("training_samples {} (the experiment's is {})", training_samples, ts);
  if (control_samples != cs) return fmt::format("control_samples {} (the control grid has {})", control_samples, cs);
  return std::nullopt;
}

}  // namespace

Refusal check(const sweep::WorkOrder& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender) {
  if (auto r = check_sweep(s.sweep_id(), sweep_id)) return r;
  if (auto r = check_route(s.route())) return r;
  if (auto r = check_sender(s.route().farm(), "route.farm", sender)) return r;
  std::size_t v = 0;
  if (auto r = check_runs(s.runs(), plan, v)) return r;
  return check_alphas(s.control_alphas(), plan, v);
}

Refusal check(const sweep::AirBatch& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender) {
  if (auto r = check_sweep(s.sweep_id(), sweep_id)) return r;
  if (auto r = check_route(s.route())) return r;
  if (auto r = check_sender(s.route().atmosphere(), "route.atmosphere", sender)) return r;
  std::size_t v = 0;
  if (auto r = check_runs(s.runs(), plan, v)) return r;
  if (auto r = check_alphas(s.control_alphas(), plan, v)) return r;
  if (auto r = check_shape(s.training_samples(), s.control_samples(), plan.variant(v))) return r;
  const std::size_t n = s.runs().size() * s.training_samples() + s.control_alphas().size() * s.control_samples();
  if (s.vertical_air_m_s().size() != n || s.horizontal_air_m_s().size() != n) {
    return fmt::format("{} vertical and {} horizontal air samples, the order needs {}", s.vertical_air_m_s().size(),
                       s.horizontal_air_m_s().size(), n);
  }
  if (auto r = check_values(s.vertical_air_m_s(), kMaxAir_m_s, "vertical_air_m_s")) return r;
  return check_values(s.horizontal_air_m_s(), kMaxAir_m_s, "horizontal_air_m_s");
}

Refusal check(const sweep::FlightStateBatch& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender) {
  if (auto r = check_sweep(s.sweep_id(), sweep_id)) return r;
  if (auto r = check_route(s.route())) return r;
  if (auto r = check_sender(s.route().glider(), "route.glider", sender)) return r;
  std::size_t v = 0;
  if (auto r = check_runs(s.runs(), plan, v)) return r;
  if (auto r = check_alphas(s.control_alphas(), plan, v)) return r;
  const auto& spec = plan.variant(v);
  if (auto r = check_shape(s.training_samples(), s.control_samples(), spec)) return r;
  if (s.window() != spec.features.window) return fmt::format("window {} (the experiment's is {})", s.window(), spec.features.window);
  if (s.states_per_sample() != s.window() && s.states_per_sample() != 1) {
    return fmt::format("states_per_sample {} is neither 1 nor the window {}", s.states_per_sample(), s.window());
  }
  const std::size_t teacher = s.runs().size() * s.training_samples();
  if (s.teacher_vertical_air_m_s().size() != teacher) {
    return fmt::format("teacher_vertical_air_m_s has {} values, the order needs {}", s.teacher_vertical_air_m_s().size(), teacher);
  }
  if (auto r = check_values(s.teacher_vertical_air_m_s(), kMaxAir_m_s, "teacher_vertical_air_m_s")) return r;
  const std::size_t n = (teacher + s.control_alphas().size() * s.control_samples()) * s.states_per_sample();
  const std::pair<const std::vector<double>*, const char*> fields[] = {
      {&s.airspeed_m_s(), "airspeed_m_s"},
      {&s.horizontal_airspeed_m_s(), "horizontal_airspeed_m_s"},
      {&s.ground_speed_m_s(), "ground_speed_m_s"},
      {&s.vertical_speed_m_s(), "vertical_speed_m_s"},
      {&s.alpha_rad(), "alpha_rad"},
      {&s.lift_to_drag(), "lift_to_drag"},
      {&s.glide_angle_rad(), "glide_angle_rad"},
      {&s.flight_path_angle_rad(), "flight_path_angle_rad"},
  };
  for (const auto& [values, name] : fields) {
    if (values->size() != n) return fmt::format("{} has {} values, the order needs {}", name, values->size(), n);
    if (auto r = check_values(*values, kMaxSpeed_m_s, name)) return r;
  }
  return std::nullopt;
}

Refusal check(const sweep::RunResults& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender) {
  if (auto r = check_sweep(s.sweep_id(), sweep_id)) return r;
  if (auto r = check_route(s.route())) return r;
  if (auto r = check_sender(s.route().worker(), "route.worker", sender)) return r;
  std::size_t v = 0;
  if (auto r = check_runs(s.runs(), plan, v)) return r;
  const auto& spec = plan.variant(v);
  if (s.grid_points() != experiment::outputs_per_run(spec)) {
    return fmt::format("grid_points {}, the experiment's runs give {}", s.grid_points(), experiment::outputs_per_run(spec));
  }
  if (s.outputs().size() != s.runs().size() * s.grid_points()) {
    return fmt::format("{} outputs, {} runs x {} grid points need {}", s.outputs().size(), s.runs().size(),
                       s.grid_points(), s.runs().size() * s.grid_points());
  }
  // tanh outputs lie in [-1, 1]; a detector-training run's figures are finite.
  return check_values(s.outputs(), experiment::output_bound(spec), "outputs");
}

std::vector<experiment::RunKey> runs_of(const std::vector<sweep::RunRef>& refs) {
  std::vector<experiment::RunKey> out;
  out.reserve(refs.size());
  for (const auto& r : refs) out.push_back({r.alpha_index(), r.run_index()});
  return out;
}

std::vector<sweep::RunRef> refs_of(const std::vector<experiment::RunKey>& runs) {
  std::vector<sweep::RunRef> out(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    out[i].alpha_index(static_cast<std::uint32_t>(runs[i].alpha_index));
    out[i].run_index(runs[i].run_index);
  }
  return out;
}

std::size_t variant_of(const std::vector<sweep::RunRef>& runs, const experiment::SweepPlan& plan) {
  return plan.variant_of(runs.at(0).alpha_index());
}

void fill_air(sweep::AirBatch& b, const experiment::SweepPlan& plan) {
  const auto runs = runs_of(b.runs());
  const auto layout = experiment::order_layout(plan, runs, b.control_alphas());
  b.training_samples(static_cast<std::uint32_t>(layout.training_samples));
  b.control_samples(static_cast<std::uint32_t>(layout.control_samples));
  b.vertical_air_m_s().resize(layout.air_samples());
  b.horizontal_air_m_s().resize(layout.air_samples());
  experiment::order_air(plan, runs, b.control_alphas(), b.vertical_air_m_s().data(), b.horizontal_air_m_s().data());
}

namespace {

/// A flight-state batch's eight arrays, in experiment::FlightView's column order.
template <class Batch>
auto state_arrays(Batch& b) {
  return std::array{&b.airspeed_m_s(),       &b.horizontal_airspeed_m_s(), &b.ground_speed_m_s(),
                    &b.vertical_speed_m_s(), &b.alpha_rad(),               &b.lift_to_drag(),
                    &b.glide_angle_rad(),    &b.flight_path_angle_rad()};
}

}  // namespace

void fill_flight(sweep::FlightStateBatch& out, const sweep::AirBatch& air, const experiment::SweepPlan& plan) {
  const auto runs = runs_of(air.runs());
  const auto layout = experiment::order_layout(plan, runs, air.control_alphas());
  const auto& w = air.vertical_air_m_s();
  const auto& h = air.horizontal_air_m_s();
  if (w.size() != layout.air_samples() || h.size() != layout.air_samples())
    throw std::invalid_argument("fill_flight: the air does not fit its order (check() it first)");
  out.training_samples(air.training_samples());
  out.control_samples(air.control_samples());
  out.window(plan.variant(variant_of(air.runs(), plan)).features.window);
  out.states_per_sample(static_cast<std::uint32_t>(layout.per_sample));
  // The glider's model writes straight into the batch's arrays; resize() keeps the capacity
  // of a batch that is reused (no fresh pages per order).
  experiment::FlightColumnsOut columns;
  columns.states = layout.states();
  const auto arrays = state_arrays(out);
  for (std::size_t q = 0; q < arrays.size(); ++q) {
    arrays[q]->resize(layout.states());
    columns.column[q] = arrays[q]->data();
  }
  out.teacher_vertical_air_m_s().assign(w.begin(), w.begin() + static_cast<long>(layout.runs * layout.training_samples));
  experiment::order_flight(plan, runs, air.control_alphas(), w.data(), h.data(), columns);
}

BulkBounds bulk_bounds(const experiment::SweepPlan& plan, std::size_t max_runs, const std::string& sweep_id) {
  if (max_runs == 0) throw std::invalid_argument("bulk_bounds: an order has at least one run");
  sweep::OrderRoute route;
  const std::string instance(64, 'f');  // an instance is 24 hex digits: room to spare
  route.farm(instance);
  route.atmosphere(instance);
  route.glider(instance);
  route.worker(instance);
  std::size_t air_bytes = 0;
  std::size_t flight_bytes = 0;
  for (std::size_t v = 0; v < plan.size(); ++v) {
    std::vector<std::uint32_t> controls;
    for (std::size_t a = 0; a < plan.alphas(); ++a) {
      if (plan.variant_of(a) == v) controls.push_back(static_cast<std::uint32_t>(a));
    }
    const std::vector<experiment::RunKey> runs(max_runs, experiment::RunKey{plan.first_alpha(v), 0});
    const auto layout = experiment::order_layout(plan, runs, controls);
    // Only the arrays' lengths count: they are sized, never filled.
    sweep::AirBatch air;
    air.sweep_id(sweep_id);
    air.route(route);
    air.runs(refs_of(runs));
    air.control_alphas(controls);
    air.vertical_air_m_s().resize(layout.air_samples());
    air.horizontal_air_m_s().resize(layout.air_samples());
    air_bytes = std::max(air_bytes, serialized_bytes(air));
    sweep::FlightStateBatch flight;
    flight.sweep_id(sweep_id);
    flight.route(route);
    flight.runs(air.runs());
    flight.control_alphas(controls);
    flight.teacher_vertical_air_m_s().resize(layout.runs * layout.training_samples);
    for (auto* column : state_arrays(flight)) column->resize(layout.states());
    flight_bytes = std::max(flight_bytes, serialized_bytes(flight));
  }
  constexpr std::size_t kSlack = 64;  // the submessage's alignment, and a margin
  constexpr std::size_t kLimit = std::size_t{1} << 31;
  if (flight_bytes + kSlack > kLimit || air_bytes + kSlack > kLimit) {
    throw InputError(fmt::format("an order of {} runs would carry {} bytes of flight states, more than the 2 GiB a "
                                 "shared sample may take: share smaller orders",
                                 max_runs, flight_bytes));
  }
  return {static_cast<std::uint32_t>(air_bytes + kSlack), static_cast<std::uint32_t>(flight_bytes + kSlack)};
}

farm::OrderData order_data_of(sweep::FlightStateBatch&& b) {
  farm::OrderData o;
  o.farm = b.route().farm();
  o.atmosphere = b.route().atmosphere();
  o.glider = b.route().glider();
  o.order_id = b.order_id();
  o.runs = runs_of(b.runs());
  // The sample's arrays become the order's buffers: moved, not copied, and not unpacked.
  auto buffers = std::make_shared<farm::OrderBuffers>();
  const auto arrays = state_arrays(b);
  for (std::size_t q = 0; q < arrays.size(); ++q) buffers->states.column[q] = std::move(*arrays[q]);
  buffers->teacher_m_s = std::move(b.teacher_vertical_air_m_s());
  const std::size_t ts = b.training_samples();
  const std::size_t cs = b.control_samples();
  const std::size_t per_sample = b.states_per_sample();
  const experiment::FlightView all = buffers->states.view();
  o.training_samples = ts;
  for (std::size_t i = 0; i < o.runs.size(); ++i) {
    o.teacher_m_s.push_back(buffers->teacher_m_s.data() + i * ts);
    o.flown.push_back(all.rows(i * ts * per_sample, ts * per_sample));
  }
  const std::size_t control_from = o.runs.size() * ts * per_sample;
  for (std::size_t j = 0; j < b.control_alphas().size(); ++j) {
    o.control.emplace_back(b.control_alphas()[j], all.rows(control_from + j * cs * per_sample, cs * per_sample));
  }
  o.buffers = std::move(buffers);
  return o;
}

}  // namespace updraft::pipeline
