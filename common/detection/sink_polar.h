#pragma once
/// The aircraft's speed polar as a detector uses it: still-air sink rate against airspeed,
/// a quadratic sink(V) = a V^2 + b V + c (the usual form of glide computers, e.g. XCSoar's
/// polar from three points), with the sink of a coordinated turn and of thinner air.

#include <array>

#include "physics/glide.h"

namespace updraft::detection {

struct PolarPoint {
  double airspeed_m_s = 0.0;
  double sink_m_s = 0.0;  ///< positive down
};

class SinkPolar {
 public:
  /// "80:0.70,100:0.82,140:1.60": three AIRSPEED_KMH:SINK_M_S points, comma-separated, as
  /// glide computers and pilots give a polar. Throws InputError naming `what` (an option, a
  /// file and line) and what is allowed.
  static SinkPolar parse(const std::string& text, const std::string& what);
  /// Through three points of distinct airspeed. Throws InputError naming `what` unless the
  /// parabola opens upward with its minimum above 0 m/s (a physical speed polar).
  static SinkPolar from_points(const std::array<PolarPoint, 3>& points, const std::string& what = "polar");
  /// Least-squares fit to the aircraft's steady glides at sea level, from the stall (the
  /// polar's last angle of attack) to twice the minimum-sink airspeed.
  static SinkPolar from_aircraft(const physics::Aircraft& aircraft);

  /// Still-air sink (positive down) at sea-level density, wings level.
  double sink_m_s(double airspeed_m_s) const { return (a_ * airspeed_m_s + b_) * airspeed_m_s + c_; }
  /// At true airspeed V, bank phi and density ratio sigma = rho / rho0: a turn at load
  /// factor n = 1 / cos(phi) flies the polar at V / sqrt(n) scaled by n^1.5, thinner air at
  /// V sqrt(sigma) scaled by 1 / sqrt(sigma).
  double sink_m_s(double airspeed_m_s, double bank_rad, double density_ratio) const;

  double min_sink_m_s() const;
  /// The same polar with every sink scaled by `factor` > 0 (a detector's polar that is off
  /// the aircraft's own, say).
  SinkPolar scaled(double factor) const { return SinkPolar(a_ * factor, b_ * factor, c_ * factor); }
  double min_sink_airspeed_m_s() const { return -b_ / (2.0 * a_); }
  std::array<double, 3> coefficients() const { return {a_, b_, c_}; }

 private:
  SinkPolar(double a, double b, double c) : a_(a), b_(b), c_(c) {}
  double a_, b_, c_;
};

}  // namespace updraft::detection
