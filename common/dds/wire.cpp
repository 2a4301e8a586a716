#include "dds/wire.h"

#include <fmt/format.h>

#include <cmath>

namespace updraft::dds {

Refusal check_sender(const std::string& named, const char* field, const std::string& sender) {
  if (named != sender) return fmt::format("{} is {}, but the sample came from instance {}", field, named, sender);
  return std::nullopt;
}

Refusal check_values(const std::vector<double>& v, double limit, const char* field) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return fmt::format("{}[{}] is not finite", field, i);
    if (std::abs(v[i]) > limit) return fmt::format("{}[{}] = {} is outside +-{}", field, i, v[i], limit);
  }
  return std::nullopt;
}

Refusal check(const sweep::ServiceStatus& s, const std::string& sender) {
  if (!farm::role_of(s.role())) return fmt::format("role {} is none of 0 ... {}", s.role(), farm::kRoleCount - 1);
  if (s.name().empty() || s.name().size() > 128) return std::string("name must have 1 ... 128 characters");
  if (auto r = check_sender(s.instance(), "instance", sender)) return r;
  if (s.lanes() < 1 || s.lanes() > 4096) return fmt::format("lanes {} out of range (1 ... 4096)", s.lanes());
  return std::nullopt;
}

Refusal check(const msg::LiveFlightState& s) {
  if (s.aircraft_id().empty() || s.aircraft_id().size() > 128) return std::string("aircraft_id must have 1 ... 128 characters");
  // What every detector needs must be measured; the rest may be NaN, "not measured" (a
  // flight log has no angle of attack), but never infinite or out of range.
  const std::pair<double, const char*> required[] = {
      {s.airspeed_m_s(), "airspeed_m_s"}, {s.ground_speed_m_s(), "ground_speed_m_s"},
      {s.vertical_speed_m_s(), "vertical_speed_m_s"}};
  const std::pair<double, const char*> optional[] = {
      {s.horizontal_airspeed_m_s(), "horizontal_airspeed_m_s"}, {s.alpha_rad(), "alpha_rad"},
      {s.lift_to_drag(), "lift_to_drag"}, {s.glide_angle_rad(), "glide_angle_rad"},
      {s.flight_path_angle_rad(), "flight_path_angle_rad"}};
  for (const auto& [v, name] : required) {
    if (!std::isfinite(v)) return fmt::format("{} is not finite", name);
    if (std::abs(v) > kMaxSpeed_m_s) return fmt::format("{} = {} is outside +-{}", name, v, kMaxSpeed_m_s);
  }
  for (const auto& [v, name] : optional) {
    if (std::isnan(v)) continue;
    if (!std::isfinite(v)) return fmt::format("{} is infinite (NaN means not measured)", name);
    if (std::abs(v) > kMaxSpeed_m_s) return fmt::format("{} = {} is outside +-{}", name, v, kMaxSpeed_m_s);
  }
  for (double v : {s.x_m(), s.y_m(), s.z_m()}) {
    if (!std::isfinite(v)) return std::string("position is not finite");
  }
  return std::nullopt;
}

Refusal check(const msg::ThermalDetection& d) {
  if (d.aircraft_id().empty() || d.aircraft_id().size() > 128) return std::string("aircraft_id must have 1 ... 128 characters");
  if (d.verdict() > msg::VERDICT_RISING) return fmt::format("verdict = {} is none of 0, 1, 2", d.verdict());
  if (!std::isfinite(d.output()) || std::abs(d.output()) > 1.0) return fmt::format("output = {} is outside [-1, 1]", d.output());
  if (!std::isfinite(d.confidence()) || d.confidence() < 0.0 || d.confidence() > 1.0) {
    return fmt::format("confidence = {} is outside [0, 1]", d.confidence());
  }
  return std::nullopt;
}

Refusal check(const msg::ThermalEstimate& e) {
  if (e.aircraft_id().empty() || e.aircraft_id().size() > 128) return std::string("aircraft_id must have 1 ... 128 characters");
  if (e.method().empty() || e.method().size() > 64) return std::string("method must have 1 ... 64 characters");
  for (const auto& [v, name] : {std::pair{e.x_m(), "x_m"}, std::pair{e.y_m(), "y_m"}})
    if (!std::isfinite(v)) return fmt::format("{} is not finite", name);
  if (!std::isfinite(e.strength_m_s()) || std::abs(e.strength_m_s()) > kMaxSpeed_m_s)
    return fmt::format("strength_m_s = {} is outside +-{}", e.strength_m_s(), kMaxSpeed_m_s);
  if (!std::isfinite(e.radius_m()) || e.radius_m() < 0.0) return fmt::format("radius_m = {} is not a finite radius >= 0", e.radius_m());
  for (std::size_t i = 0; i < e.covariance().size(); ++i)
    if (std::isinf(e.covariance()[i])) return fmt::format("covariance[{}] is infinite", i);
  return std::nullopt;
}

namespace {

/// Most aircraft one live sample may carry.
constexpr std::size_t kMaxFleet = 100000;

Refusal check_ids(const std::vector<std::string>& ids, const char* field) {
  if (ids.size() > kMaxFleet) return fmt::format("{} aircraft, more than the {} a sample may carry", ids.size(), kMaxFleet);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i].empty() || ids[i].size() > 128) return fmt::format("{}[{}] must have 1 ... 128 characters", field, i);
  }
  return std::nullopt;
}

Refusal check_lengths(std::size_t n, std::initializer_list<std::pair<std::size_t, const char*>> arrays) {
  for (const auto& [size, name] : arrays) {
    if (size != n) return fmt::format("{} has {} values for {} aircraft", name, size, n);
  }
  return std::nullopt;
}

Refusal check_range(const std::vector<double>& v, double lo, double hi, const char* field) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi) return fmt::format("{}[{}] = {} is outside {} ... {}", field, i, v[i], lo, hi);
  }
  return std::nullopt;
}

}  // namespace

Refusal check(const msg::GliderPositionBatch& s) {
  if (s.fleet().empty()) return std::string("empty fleet");
  if (auto r = check_ids(s.aircraft_id(), "aircraft_id")) return r;
  const std::size_t n = s.aircraft_id().size();
  if (auto r = check_lengths(n, {{s.x_m().size(), "x_m"}, {s.y_m().size(), "y_m"}, {s.z_m().size(), "z_m"}})) return r;
  if (auto r = check_range(s.x_m(), -1e6, 1e6, "x_m")) return r;
  if (auto r = check_range(s.y_m(), -1e6, 1e6, "y_m")) return r;
  return check_range(s.z_m(), -1000, 20000, "z_m");
}

Refusal check(const msg::LiveAirBatch& s) {
  if (s.fleet().empty()) return std::string("empty fleet");
  if (auto r = check_ids(s.aircraft_id(), "aircraft_id")) return r;
  if (auto r = check_lengths(s.aircraft_id().size(), {{s.vertical_m_s().size(), "vertical_m_s"}})) return r;
  if (auto r = check_range(s.vertical_m_s(), -kMaxAir_m_s, kMaxAir_m_s, "vertical_m_s")) return r;
  for (auto [v, name] : {std::pair{s.wind_east_m_s(), "wind_east_m_s"}, std::pair{s.wind_north_m_s(), "wind_north_m_s"}}) {
    if (!std::isfinite(v) || std::abs(v) > kMaxAir_m_s) return fmt::format("{} = {} is outside +-{}", name, v, kMaxAir_m_s);
  }
  return std::nullopt;
}

Refusal check(const msg::LiveThermalField& s) {
  const std::size_t n = s.x_m().size();
  if (n > kMaxFleet) return fmt::format("{} thermals, more than {}", n, kMaxFleet);
  if (auto r = check_lengths(n, {{s.y_m().size(), "y_m"}, {s.radius_m().size(), "radius_m"}, {s.peak_m_s().size(), "peak_m_s"}})) {
    return r;
  }
  if (auto r = check_range(s.x_m(), -1e7, 1e7, "x_m")) return r;
  if (auto r = check_range(s.y_m(), -1e7, 1e7, "y_m")) return r;
  if (auto r = check_range(s.radius_m(), 0, 1e5, "radius_m")) return r;
  return check_range(s.peak_m_s(), -kMaxAir_m_s, kMaxAir_m_s, "peak_m_s");
}

farm::Member member_of(const sweep::ServiceStatus& s) {
  return {*farm::role_of(s.role()), s.name(), s.instance(), s.host(), s.pid(), s.lanes()};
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

}  // namespace updraft::dds
