#include "physics/turbulence.h"

#include <cmath>
#include <stdexcept>

namespace updraft::physics {

DrydenVertical::DrydenVertical(double sigma_m_s, double length_m, double airspeed_m_s, double dt_s, std::uint64_t seed)
    : sigma_m_s_(sigma_m_s), rng_(seed) {
  if (!(length_m > 0.0) || !(airspeed_m_s > 0.0) || !(dt_s > 0.0) || !(sigma_m_s >= 0.0))
    throw std::invalid_argument("Dryden gusts need sigma >= 0 and a positive scale length, airspeed and step");
  const double tau_s = length_m / airspeed_m_s;
  a_ = std::exp(-dt_s / tau_s);
  b_ = std::sqrt(3.0) * tau_s / dt_s;
  // Stationary variance of y = x2 + b (x2 - x2_prev)-like output, found by iterating the
  // covariance of the linear system [x1, x2] driven by unit white noise (exact for the
  // discretised filter; converges geometrically since a < 1).
  // State: x1' = a x1 + (1 - a) u;  x2' = a x2 + (1 - a) x1';  y = x2 + b (x1' - x2') (1 - a)
  double p11 = 0, p12 = 0, p22 = 0;
  const double c = 1.0 - a_;
  for (int i = 0; i < 200000; ++i) {
    // x1' = a x1 + c u ; x2' = a x2 + c (a x1 + c u) = a x2 + c a x1 + c^2 u
    const double n11 = a_ * a_ * p11 + c * c;
    const double n12 = a_ * (c * a_) * p11 + a_ * a_ * p12 + c * c * c;
    const double n22 = (c * a_) * (c * a_) * p11 + 2.0 * (c * a_) * a_ * p12 + a_ * a_ * p22 + c * c * c * c;
    const bool done = std::abs(n11 - p11) < 1e-15 && std::abs(n22 - p22) < 1e-15 && std::abs(n12 - p12) < 1e-15;
    p11 = n11;
    p12 = n12;
    p22 = n22;
    if (done) break;
  }
  // y = x2 + k (x1 - x2) with k = b c: the numerator's lead, the difference of the lags.
  const double k = b_ * c;
  const double var_y = (1 - k) * (1 - k) * p22 + 2.0 * k * (1 - k) * p12 + k * k * p11;
  gain_ = var_y > 0.0 ? sigma_m_s_ / std::sqrt(var_y) : 0.0;
}

double DrydenVertical::next() {
  if (sigma_m_s_ == 0.0) return 0.0;
  const double u = rng_.normal();
  const double c = 1.0 - a_;
  x1_ = a_ * x1_ + c * u;
  x2_ = a_ * x2_ + c * x1_;
  const double k = b_ * c;
  return gain_ * (x2_ + k * (x1_ - x2_));
}

}  // namespace updraft::physics
