#pragma once
/// Unit conversions for the edges (config, plots, log files); SI and radians inside.

#include <cmath>

namespace updraft {

constexpr double kGravity_m_s2 = 9.80665;

constexpr double deg_to_rad(double deg) { return deg * M_PI / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / M_PI; }
constexpr double kmh_to_m_s(double kmh) { return kmh / 3.6; }
constexpr double m_s_to_kmh(double m_s) { return m_s * 3.6; }

}  // namespace updraft
