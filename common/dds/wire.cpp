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
    if (values->size() != n) return fmt::format("{} has {} values, the data set needs {}", name, values->size(), n);
    if (auto r = check_values(*values, kMaxSpeed_m_s, name)) return r;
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

Refusal check(const msg::LiveFlightState& s) {
  if (s.aircraft_id().empty() || s.aircraft_id().size() > 128) return std::string("aircraft_id must have 1 ... 128 characters");
  const std::pair<double, const char*> fields[] = {
      {s.airspeed_m_s(), "airspeed_m_s"},         {s.horizontal_airspeed_m_s(), "horizontal_airspeed_m_s"},
      {s.ground_speed_m_s(), "ground_speed_m_s"}, {s.vertical_speed_m_s(), "vertical_speed_m_s"},
      {s.alpha_rad(), "alpha_rad"},               {s.lift_to_drag(), "lift_to_drag"},
      {s.glide_angle_rad(), "glide_angle_rad"},   {s.flight_path_angle_rad(), "flight_path_angle_rad"},
  };
  for (const auto& [v, name] : fields) {
    if (!std::isfinite(v)) return fmt::format("{} is not finite", name);
    if (std::abs(v) > kMaxSpeed_m_s) return fmt::format("{} = {} is outside +-{}", name, v, kMaxSpeed_m_s);
  }
  for (double v : {s.x_m(), s.y_m(), s.z_m()}) {
    if (!std::isfinite(v)) return std::string("position is not finite");
  }
  return std::nullopt;
}

msg::LiveFlightState live_state(const std::string& aircraft_id, std::uint64_t time_us, double x_m, double y_m,
                                double z_m, const physics::FlightMeasurement& m) {
  msg::LiveFlightState s;
  s.aircraft_id(aircraft_id);
  s.time_us(time_us);
  s.x_m(x_m);
  s.y_m(y_m);
  s.z_m(z_m);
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

physics::FlightMeasurement measurement_of(const msg::LiveFlightState& s) {
  return {s.airspeed_m_s(), s.horizontal_airspeed_m_s(), s.ground_speed_m_s(), s.vertical_speed_m_s(),
          s.alpha_rad(),    s.lift_to_drag(),            s.glide_angle_rad(),  s.flight_path_angle_rad()};
}

void fill_states(msg::FlightStateBatch& b, const std::vector<physics::FlightMeasurement>& measured) {
  const std::size_t n = measured.size();
  for (auto* v : {&b.airspeed_m_s(), &b.horizontal_airspeed_m_s(), &b.ground_speed_m_s(), &b.vertical_speed_m_s(),
                  &b.alpha_rad(), &b.lift_to_drag(), &b.glide_angle_rad(), &b.flight_path_angle_rad()}) {
    v->resize(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = measured[i];
    b.airspeed_m_s()[i] = m.airspeed_m_s;
    b.horizontal_airspeed_m_s()[i] = m.horizontal_airspeed_m_s;
    b.ground_speed_m_s()[i] = m.ground_speed_m_s;
    b.vertical_speed_m_s()[i] = m.vertical_speed_m_s;
    b.alpha_rad()[i] = m.alpha_rad;
    b.lift_to_drag()[i] = m.lift_to_drag;
    b.glide_angle_rad()[i] = m.glide_angle_rad;
    b.flight_path_angle_rad()[i] = m.flight_path_angle_rad;
  }
}

std::vector<physics::FlightMeasurement> states_of(const msg::FlightStateBatch& b) {
  std::vector<physics::FlightMeasurement> out(b.airspeed_m_s().size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = {b.airspeed_m_s()[i],       b.horizontal_airspeed_m_s()[i], b.ground_speed_m_s()[i],
              b.vertical_speed_m_s()[i], b.alpha_rad()[i],               b.lift_to_drag()[i],
              b.glide_angle_rad()[i],    b.flight_path_angle_rad()[i]};
  }
  return out;
}

}  // namespace updraft::dds
