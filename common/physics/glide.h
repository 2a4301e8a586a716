#pragma once
/// Steady glide at a given angle of attack in moving air (DESIGN §2, eqs 1-3): no
/// transitional dynamics, lift balances weight * cos(theta).

#include <string>

#include "physics/polar.h"

namespace updraft::physics {

/// The aircraft: its mass and geometry and the polar of the whole aircraft.
struct Aircraft {
  std::string name;
  double mass_kg = 0.0;
  double wing_area_m2 = 0.0;
  double chord_m = 0.0;
  double span_m = 0.0;
  /// Wing angle of attack = aircraft angle of attack + incidence.
  double wing_incidence_rad = 0.0;
  Polar polar;

  double aspect_ratio() const { return span_m * span_m / wing_area_m2; }
  /// Polar lookups at the aircraft's angle of attack.
  double lift_coefficient(double alpha_rad) const { return polar.lift_coefficient(alpha_rad + wing_incidence_rad); }
  double drag_coefficient(double alpha_rad) const { return polar.drag_coefficient(alpha_rad + wing_incidence_rad); }
  bool covers(double alpha_rad) const { return polar.covers(alpha_rad + wing_incidence_rad); }
  double min_alpha_rad() const { return polar.min_alpha_rad() - wing_incidence_rad; }
  double max_alpha_rad() const { return polar.max_alpha_rad() - wing_incidence_rad; }
};

/// Air at the aircraft: the truth, never seen by the detector.
struct AirMotion {
  double vertical_m_s = 0.0;          ///< w, positive up
  double wind_along_track_m_s = 0.0;  ///< horizontal, positive = tail wind
};

/// Everything the steady-glide model yields at one angle of attack.
struct GlideState {
  double alpha_rad = 0.0;
  double lift_coefficient = 0.0;
  double drag_coefficient = 0.0;
  double lift_to_drag = 0.0;              ///< K = CL / CD
  double glide_angle_rad = 0.0;           ///< theta = atan(CD / CL)
  double airspeed_m_s = 0.0;              ///< V
  double horizontal_airspeed_m_s = 0.0;   ///< V_H = V cos theta
  double sink_rate_m_s = 0.0;             ///< V_s = V sin theta (still air, positive down)
  double vertical_speed_m_s = 0.0;        ///< V_Y = w - V_s (over ground, positive up)
  double ground_speed_m_s = 0.0;          ///< V_G = V_H + wind along track
  double flight_path_angle_rad = 0.0;     ///< gamma = atan2(V_Y, V_G)
  double reynolds_number = 0.0;
};

/// Steady glide of `aircraft` at `alpha_rad` and `altitude_m` in air moving by `air`.
/// Throws std::domain_error where the polar has no positive lift (no steady glide).
GlideState steady_glide(const Aircraft& aircraft, double alpha_rad, const AirMotion& air, double altitude_m);

/// The same glide in air that moves by `air`: vertical speed, ground speed and flight-path
/// angle follow the air, the rest is the aircraft's (exactly what steady_glide gives).
GlideState in_air(GlideState still, const AirMotion& air);

/// Steady circling at bank angle `bank_rad` (|bank| < 80 deg). With load factor
/// n = 1/cos(bank): lift L = n W cos(theta), drag D = W sin(theta), so tan(theta) = n / K,
/// V = sqrt(2 n W cos(theta) / (rho S CL)); the sink rate V sin(theta) grows about as
/// n^1.5. `ground_speed_m_s` here is the horizontal airspeed plus `air.wind_along_track_m_s`.
GlideState steady_turn(const Aircraft& aircraft, double alpha_rad, double bank_rad, const AirMotion& air,
                       double altitude_m);

}  // namespace updraft::physics
