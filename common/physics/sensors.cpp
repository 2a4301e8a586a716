#include "physics/sensors.h"

#include <algorithm>
#include <cmath>

namespace updraft::physics {

FlightMeasurement SensorModel::measure(const GlideState& truth, Rng& rng) const {
  auto noisy = [&rng](double value, double sigma) { return sigma > 0.0 ? value + sigma * rng.normal() : value; };
  FlightMeasurement m;
  m.airspeed_m_s = noisy(truth.airspeed_m_s, noise_.airspeed_m_s);
  m.ground_speed_m_s = noisy(truth.ground_speed_m_s, noise_.ground_speed_m_s);
  m.vertical_speed_m_s = noisy(truth.vertical_speed_m_s, noise_.vertical_speed_m_s);
  m.alpha_rad = noisy(truth.alpha_rad, noise_.alpha_rad);
  if (noise_.alpha_rad > 0.0) {
    // Derived on board from the measured alpha through the aircraft's own polar; a noisy
    // vane may read outside the polar, where the nearest tabulated angle is used.
    const double alpha_in_polar = std::clamp(m.alpha_rad, aircraft_.min_alpha_rad(), aircraft_.max_alpha_rad());
    const double cl = aircraft_.lift_coefficient(alpha_in_polar);
    const double cd = aircraft_.drag_coefficient(alpha_in_polar);
    m.lift_to_drag = cl / cd;
    m.glide_angle_rad = std::atan2(cd, cl);
  } else {
    m.lift_to_drag = truth.lift_to_drag;
    m.glide_angle_rad = truth.glide_angle_rad;
  }
  m.horizontal_airspeed_m_s = m.airspeed_m_s * std::cos(m.glide_angle_rad);
  m.flight_path_angle_rad = std::atan2(m.vertical_speed_m_s, m.ground_speed_m_s);
  return m;
}

}  // namespace updraft::physics
