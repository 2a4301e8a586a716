#pragma once
/// Vertical gusts after the Dryden model (MIL-F-8785C): white noise shaped by
/// H(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) (L/V) s) / (1 + (L/V) s)^2, here as two
/// first-order lags discretised on the simulation step, and scaled so that the stationary
/// RMS of the gust is exactly sigma. L = 533 m (1 750 ft) is the specification's vertical
/// scale length above 2 000 ft; sigma is what the scenario sets.

#include "util/rng.h"

namespace updraft::physics {

class DrydenVertical {
 public:
  /// sigma_m_s = 0 gives no gusts. Throws std::invalid_argument unless length, airspeed
  /// and step are positive.
  DrydenVertical(double sigma_m_s, double length_m, double airspeed_m_s, double dt_s, std::uint64_t seed);

  /// The gust at the next step (m/s, positive up).
  double next();
  double sigma_m_s() const { return sigma_m_s_; }

 private:
  double sigma_m_s_;
  double a_;  ///< per-step decay of each lag
  double b_;  ///< sqrt(3) L / V in steps: the lead of the numerator
  double gain_ = 0.0;
  double x1_ = 0.0, x2_ = 0.0;
  Rng rng_;
};

}  // namespace updraft::physics
