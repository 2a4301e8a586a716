#include "dds/wire.h"

#include <fmt/format.h>

#include <cmath>

namespace updraft::dds {
namespace {

/// Largest speed (m/s) any field may carry; beyond it a sample is nonsense for a glider.
constexpr double kMaxSpeed_m_s = 200.0;
constexpr double kMaxAir_m_s = 50.0;

Refusal check_run(const std::string& sweep, const std::string& sweep_id, std::uint32_t alpha_index,
                  std::uint32_t run_index, const experiment::ExperimentSpec& spec) {
  if (sweep != sweep_id) return fmt::format("unknown sweep id '{}' (this sweep is {})", sweep, sweep_id);
  if (alpha_index >= spec.alpha_deg.size()) {
    return fmt::format("alpha_index {} out of range (0 ... {})", alpha_index, spec.alpha_deg.size() - 1);
  }
  if (run_index >= spec.runs()) return fmt::format("run_index {} out of range (0 ... {})", run_index, spec.runs() - 1);
  return std::nullopt;
}

Refusal check_dataset(std::uint8_t dataset) {
  if (dataset != msg::DATASET_TRAINING && dataset != msg::DATASET_CONTROL) {
    return fmt::format("dataset {} is neither training (0) nor control (1)", dataset);
  }
  return std::nullopt;
}

Refusal check_values(const std::vector<double>& v, double limit, const char* field) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return fmt::format("{}[{}] is not finite", field, i);
    if (std::abs(v[i]) > limit) return fmt::format("{}[{}] = {} is outside +-{}", field, i, v[i], limit);
  }
  return std::nullopt;
}

}  // namespace

Refusal check(const msg::DatasetRequest& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id) {
  if (auto r = check_run(s.sweep_id(), sweep_id, s.alpha_index(), s.run_index(), spec)) return r;
  if (auto r = check_dataset(s.dataset())) return r;
  if (s.requester().empty()) return std::string("empty requester");
  return std::nullopt;
}

Refusal check(const msg::AirBatch& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id) {
  if (auto r = check_run(s.sweep_id(), sweep_id, s.alpha_index(), s.run_index(), spec)) return r;
  if (auto r = check_dataset(s.dataset())) return r;
  const std::size_t n = experiment::air_samples(spec, dataset_of(s.dataset()));
  if (s.vertical_air_m_s().size() != n || s.horizontal_air_m_s().size() != n) {
    return fmt::format("{} vertical and {} horizontal air samples, the data set has {}", s.vertical_air_m_s().size(),
                       s.horizontal_air_m_s().size(), n);
  }
  if (auto r = check_values(s.vertical_air_m_s(), kMaxAir_m_s, "vertical_air_m_s")) return r;
  return check_values(s.horizontal_air_m_s(), kMaxAir_m_s, "horizontal_air_m_s");
}

Refusal check(const msg::FlightStateBatch& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id) {
  if (auto r = check_run(s.sweep_id(), sweep_id, s.alpha_index(), s.run_index(), spec)) return r;
  if (auto r = check_dataset(s.dataset())) return r;
  if (s.window() != spec.features.window) return fmt::format("window {} (the experiment's is {})", s.window(), spec.features.window);
  const std::size_t n = experiment::air_samples(spec, dataset_of(s.dataset())) * spec.features.window;
  if (s.states().size() != n) return fmt::format("{} flight states, the data set needs {}", s.states().size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& f = s.states()[i];
    for (double v : {f.airspeed_m_s(), f.horizontal_airspeed_m_s(), f.ground_speed_m_s(), f.vertical_speed_m_s(),
                     f.alpha_rad(), f.lift_to_drag(), f.glide_angle_rad(), f.flight_path_angle_rad()}) {
      if (!std::isfinite(v)) return fmt::format("states[{}] has a non-finite value", i);
      if (std::abs(v) > kMaxSpeed_m_s) return fmt::format("states[{}] has {} outside +-{}", i, v, kMaxSpeed_m_s);
    }
  }
  return std::nullopt;
}

Refusal check(const msg::WorkOrder& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id) {
  if (s.sweep_id() != sweep_id) return fmt::format("unknown sweep id '{}' (this sweep is {})", s.sweep_id(), sweep_id);
  for (const auto& r : s.runs()) {
    if (auto why = check_run(s.sweep_id(), sweep_id, r.alpha_index(), r.run_index(), spec)) return why;
  }
  return std::nullopt;
}

Refusal check(const msg::RunResult& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id) {
  if (auto r = check_run(s.sweep_id(), sweep_id, s.alpha_index(), s.run_index(), spec)) return r;
  if (s.outputs().size() != spec.w_eval_m_s.size()) {
    return fmt::format("{} outputs, the control grid has {}", s.outputs().size(), spec.w_eval_m_s.size());
  }
  // tanh outputs lie in [-1, 1].
  return check_values(s.outputs(), 1.0, "outputs");
}

Refusal check(const msg::WorkerStatus& s) {
  if (s.worker_id().empty()) return std::string("empty worker_id");
  return std::nullopt;
}

msg::FlightState to_msg(const physics::FlightMeasurement& m) {
  msg::FlightState s;
  s.airspeed_m_s(m.airspeed_m_s);
  s.horizontal_airspeed_m_s(m.horizontal_airspeed_m_s);
  s.ground_speed_m_s(m.ground_speed_m_s);
  s.vertical_speed_m_s(m.vertical_speed_m_s);
  s.alpha_rad(m.alpha_rad);
  s.lift_to_drag(m.lift_to_drag);
  s.glide_angle_rad(m.glide_angle_rad);
  s.flight_path_angle_rad(m.flight_path_angle_rad);
  return s;
}

physics::FlightMeasurement from_msg(const msg::FlightState& s) {
  return {s.airspeed_m_s(), s.horizontal_airspeed_m_s(), s.ground_speed_m_s(), s.vertical_speed_m_s(),
          s.alpha_rad(),    s.lift_to_drag(),            s.glide_angle_rad(),  s.flight_path_angle_rad()};
}

}  // namespace updraft::dds
