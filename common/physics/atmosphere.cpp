#include "physics/atmosphere.h"

#include <cmath>

namespace updraft::physics {

double IsaAtmosphere::density_kg_m3(double altitude_m) {
  return kSeaLevelDensity_kg_m3 * std::pow(1.0 - 2.25577e-5 * altitude_m, 4.2559);
}

double IsaAtmosphere::temperature_K(double altitude_m) {
  return kSeaLevelTemperature_K - kLapseRate_K_m * altitude_m;
}

double IsaAtmosphere::dynamic_viscosity_Pa_s(double altitude_m) {
  // Sutherland: mu = mu_ref (T/T_ref)^1.5 (T_ref + S)/(T + S), reference 273.15 K.
  constexpr double kMuRef_Pa_s = 1.716e-5;
  constexpr double kTRef_K = 273.15;
  constexpr double kSutherland_K = 110.4;
  const double t_K = temperature_K(altitude_m);
  return kMuRef_Pa_s * std::pow(t_K / kTRef_K, 1.5) * (kTRef_K + kSutherland_K) / (t_K + kSutherland_K);
}

double IsaAtmosphere::reynolds_number(double airspeed_m_s, double chord_m, double altitude_m) {
  return density_kg_m3(altitude_m) * airspeed_m_s * chord_m / dynamic_viscosity_Pa_s(altitude_m);
}

}  // namespace updraft::physics
