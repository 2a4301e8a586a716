#include "physics/glide.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "physics/atmosphere.h"
#include "util/units.h"

namespace updraft::physics {

GlideState steady_glide(const Aircraft& aircraft, double alpha_rad, const AirMotion& air, double altitude_m) {
  return steady_turn(aircraft, alpha_rad, 0.0, air, altitude_m);
}

GlideState steady_turn(const Aircraft& aircraft, double alpha_rad, double bank_rad, const AirMotion& air,
                       double altitude_m) {
  if (!(std::abs(bank_rad) < deg_to_rad(80.0))) {
    throw std::domain_error(fmt::format("bank angle {:.1f} deg is not below 80 deg", rad_to_deg(bank_rad)));
  }
  const double load_factor = 1.0 / std::cos(bank_rad);
  GlideState s;
  s.alpha_rad = alpha_rad;
  s.lift_coefficient = aircraft.lift_coefficient(alpha_rad);
  s.drag_coefficient = aircraft.drag_coefficient(alpha_rad);
  if (!(s.lift_coefficient > 0.0)) {
    throw std::domain_error(fmt::format("no steady glide at alpha {:.2f} deg: CL = {:.4f} is not positive",
                                        rad_to_deg(alpha_rad), s.lift_coefficient));
  }
  s.lift_to_drag = s.lift_coefficient / s.drag_coefficient;
  s.glide_angle_rad = std::atan(load_factor / s.lift_to_drag);
  const double rho_kg_m3 = IsaAtmosphere::density_kg_m3(altitude_m);
  const double weight_N = aircraft.mass_kg * kGravity_m_s2;
  s.airspeed_m_s = std::sqrt(2.0 * load_factor * weight_N * std::cos(s.glide_angle_rad) /
                             (rho_kg_m3 * aircraft.wing_area_m2 * s.lift_coefficient));
  s.horizontal_airspeed_m_s = s.airspeed_m_s * std::cos(s.glide_angle_rad);
  s.sink_rate_m_s = s.airspeed_m_s * std::sin(s.glide_angle_rad);
  s.reynolds_number = IsaAtmosphere::reynolds_number(s.airspeed_m_s, aircraft.chord_m, altitude_m);
  return in_air(s, air);
}

GlideState in_air(GlideState s, const AirMotion& air) {
  s.vertical_speed_m_s = air.vertical_m_s - s.sink_rate_m_s;
  s.ground_speed_m_s = s.horizontal_airspeed_m_s + air.wind_along_track_m_s;
  s.flight_path_angle_rad = std::atan2(s.vertical_speed_m_s, s.ground_speed_m_s);
  return s;
}

}  // namespace updraft::physics
