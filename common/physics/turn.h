#pragma once
/// The coordinated level turn, in one place: at airspeed V and bank phi, lift balances weight
/// and the centripetal force, so the radius is V^2 / (g tan phi) and the rate of turn
/// g tan phi / V. (The simulator's circles, the closed loop's, the EKF's expected climb on
/// its circle and the bank read off a track all use these.)

#include <cmath>

#include "util/units.h"

namespace updraft::physics {

inline double turn_radius_m(double airspeed_m_s, double bank_rad) {
  return airspeed_m_s * airspeed_m_s / (kGravity_m_s2 * std::tan(bank_rad));
}

inline double turn_rate_rad_s(double airspeed_m_s, double bank_rad) {
  return kGravity_m_s2 * std::tan(bank_rad) / airspeed_m_s;
}

/// The bank that turns at `turn_rate_rad_s` at this airspeed.
inline double bank_for_turn_rate_rad(double airspeed_m_s, double turn_rate_rad_s) {
  return std::atan(airspeed_m_s * turn_rate_rad_s / kGravity_m_s2);
}

}  // namespace updraft::physics
