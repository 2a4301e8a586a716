#pragma once
/// What a detector sees of one aircraft at one instant: where it is and what it measures.
/// The same for simulated flights, live flight states and real flight logs (IGC); a field
/// that was not measured is NaN (an IGC log has no angle of attack).

#include <cmath>
#include <limits>

#include "physics/sensors.h"

namespace updraft::detection {

inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

struct Observation {
  double t_s = 0.0;
  double x_m = 0.0;  ///< east of a local origin
  double y_m = 0.0;  ///< north
  double z_m = 0.0;  ///< altitude
  /// Airspeed, vertical speed and the rest as measured on board (NaN = not measured).
  physics::FlightMeasurement m;
  /// The vertical speed is already total-energy compensated (a TE variometer); otherwise
  /// the climb from airspeed changes (V dV/dt / g) is removed from it here.
  bool te_compensated = false;
  /// Track over ground, clockwise from north, when the recorder gives it; NaN = derive it
  /// from successive positions.
  double track_rad = kNotMeasured;
  /// The wind where it is known (a simulation, or an autopilot's estimate); thermals drift
  /// with it, and the EKF and the locator move their centres along. NaN = unknown: no drift.
  double wind_east_m_s = kNotMeasured;
  double wind_north_m_s = kNotMeasured;
};

inline bool measured(double v) { return std::isfinite(v); }

}  // namespace updraft::detection
