#pragma once
/// ISA troposphere: density, temperature and viscosity against altitude; Reynolds number.

namespace updraft::physics {

/// International Standard Atmosphere below the tropopause (0 ... 11 000 m).
class IsaAtmosphere {
 public:
  static constexpr double kSeaLevelDensity_kg_m3 = 1.225;
  static constexpr double kSeaLevelTemperature_K = 288.15;
  static constexpr double kLapseRate_K_m = 0.0065;
  static constexpr double kMaxAltitude_m = 11000.0;

  /// rho(h) = 1.225 (1 - 2.25577e-5 h)^4.2559 (DESIGN §2).
  static double density_kg_m3(double altitude_m);
  static double temperature_K(double altitude_m);
  /// Sutherland's law for air.
  static double dynamic_viscosity_Pa_s(double altitude_m);
  /// Re = rho V c / mu.
  static double reynolds_number(double airspeed_m_s, double chord_m, double altitude_m);
};

}  // namespace updraft::physics
