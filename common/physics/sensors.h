#pragma once
/// What the aircraft measures: airspeed (pitot), ground speed (GNSS), vertical speed
/// (variometer) and angle of attack (vane), each with seeded Gaussian noise; the rest is
/// derived on board from those and the aircraft's own polar. Never the air's truth.

#include "physics/glide.h"
#include "util/rng.h"

namespace updraft::physics {

/// Standard deviation of each sensor's noise; all zero = ideal sensors (paper preset).
struct SensorNoise {
  double airspeed_m_s = 0.0;
  double ground_speed_m_s = 0.0;
  double vertical_speed_m_s = 0.0;
  double alpha_rad = 0.0;
};

/// One sample of the flight state as measured on board.
struct FlightMeasurement {
  double airspeed_m_s = 0.0;
  double horizontal_airspeed_m_s = 0.0;
  double ground_speed_m_s = 0.0;
  double vertical_speed_m_s = 0.0;
  double alpha_rad = 0.0;
  double lift_to_drag = 0.0;
  double glide_angle_rad = 0.0;
  double flight_path_angle_rad = 0.0;
};

class SensorModel {
 public:
  SensorModel(const Aircraft& aircraft, SensorNoise noise) : aircraft_(aircraft), noise_(noise) {}

  /// Measures `truth`; draws one normal from `rng` per sensor whose noise is not zero (in
  /// the order airspeed, ground speed, vertical speed, alpha). With a noiseless vane the
  /// derived quantities are the truth's, without another polar look-up.
  FlightMeasurement measure(const GlideState& truth, Rng& rng) const;

 private:
  const Aircraft& aircraft_;
  SensorNoise noise_;
};

}  // namespace updraft::physics
